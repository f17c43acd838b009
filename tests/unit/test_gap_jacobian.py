"""The analytic banded Jacobian of the gap residual against central finite differences (issue 3)."""

from __future__ import annotations

import numpy as np
import pytest

from tegap.config import case_from_dict
from tegap.gap.initial import initial_state
from tegap.gap.jacobian import banded, half_bandwidths, jacobian
from tegap.gap.problem import build_problem
from tegap.gap.residual import Residual
from tegap.gap.stepper import bandwidth


def _case(**over):
    mat = {
        "K": 1.3,
        "eta": 0.05,
        "rho": 0.7,
        "corotational": True,
        "relaxation": {"law": "hybrid", "lambda1": 4.0, "T0": 0.3},
        "meso": {"r_m": 1.5, "D": 0.4, "wall_T_m": {"upper": 0.6}},
    }
    mat.update(over.pop("material", {}))
    raw = {
        "name": "jac",
        "material": mat,
        "gap": {"L": 2.0, "elements": 6, "order": over.pop("order", 1)},
        "drive": over.pop("drive", {"control": "rate", "value": 0.8}),
        "time": {"t_end": 1.0},
    }
    raw.update(over)
    return case_from_dict(raw)


def _random_state(P, rng):
    y = initial_state(P)
    lay = P.layout
    y[lay.v] = rng.uniform(-0.5, 1.0, len(lay.v))
    y[lay.theta] = rng.uniform(0.05, 0.6, len(lay.theta))
    y[lay.eps] = rng.uniform(-0.2, 0.3, len(lay.eps))
    if len(lay.eps_d):
        y[lay.eps_d] = rng.uniform(-0.1, 0.2, len(lay.eps_d))
    yp = rng.uniform(-1.0, 1.0, lay.n)
    return y, yp


def _fd(R, t, y, yp, cj, h=1e-7):
    n = len(y)
    J = np.zeros((n, n))
    for j in range(n):
        dy = np.zeros(n)
        dy[j] = h * max(1.0, abs(y[j]))
        a = R.evaluate(t, y + dy, yp)[0] - R.evaluate(t, y - dy, yp)[0]
        b = R.evaluate(t, y, yp + dy)[0] - R.evaluate(t, y, yp - dy)[0]
        J[:, j] = (a + cj * b) / (2 * dy[j])
    return J


CASES = {
    "rate-P1-corot": {},
    "rate-P2-corot": {"order": 2},
    "stress-P2-mass": {"order": 2, "drive": {"control": "stress", "value": 0.4, "wall_mass": 0.3}},
    "quartic-aging-T1-De": {
        "material": {
            "elasticity": {"law": "aging", "Delta": 0.5, "alpha": 2.0, "T1": 0.7},
            "meso": {"r_m": 1.5, "D": 0.4, "T1": 0.5, "wall_T_m": {"lower": 0.2}},
            "strain_diffusion": 0.1,
        },
        "order": 2,
    },
    "P2-discontinuous-theta-aging": {  # a DG P2 θ (`GapProblem.tbasis`), Simpson-lumped
        "material": {
            "elasticity": {"law": "aging", "Delta": 0.5, "alpha": 2.0, "T1": 0.7},
            "meso": {"r_m": 1.5, "D": 0.0, "T1": 0.5},
        },
        "gap": {"L": 2.0, "elements": 6, "order": 2, "theta_space": "discontinuous"},
    },
    "P1-discontinuous-theta": {
        "material": {"meso": {"r_m": 1.5, "D": 0.0, "T1": 0.5}},
        "gap": {"L": 2.0, "elements": 6, "order": 1, "theta_space": "discontinuous"},
    },
    "power-law-frozen-density-stress": {
        "material": {
            "relaxation": {"law": "power", "n": 1.0, "lambda": 4.0},
            "density": {
                "mode": "frozen",
                "profile": {"type": "step", "y0": 1.1, "left": 1.0, "right": 0.5},
                "K": {"law": "linear", "slope": 0.8},
                "lambda1": {"law": "table", "values": {0.5: 6.0, 1.0: 4.0}},
            },
        },
        "drive": {"control": "stress", "value": 0.3},
    },
    "tanh-frozen-density-weighted-strain-rows": {  # K varies inside elements: k-weighted ε rows
        "material": {
            "strain_diffusion": 0.1,
            "density": {
                "mode": "frozen",
                "profile": {"type": "tanh", "y0": 1.1, "left": 1.4, "right": 0.6, "width": 0.5},
                "K": {"law": "exponential", "slope": 0.8},
            },
        },
        "order": 2,
    },
    "herschel-bulkley-small-strain": {
        "material": {
            "corotational": False,
            "relaxation": {"law": "herschel_bulkley", "lambda1": 3.0, "T0": 0.4, "n": 0.5},
        },
    },
    "quartic-small-strain-rho0": {
        "material": {
            "rho": 0.0,
            "corotational": False,
            "elasticity": {"law": "quartic", "K2": 2.0},
            "strain_diffusion": 0.2,
        }
    },
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_analytic_jacobian_matches_finite_differences(name, rng):
    P = build_problem(_case(**CASES[name]))
    R = Residual(P)
    y, yp = _random_state(P, rng)
    cj = 13.0
    t = 0.3
    Ja = jacobian(R, t, y, yp, cj).toarray()
    Jf = _fd(R, t, y, yp, cj)
    scale = np.maximum(np.abs(Jf).max(axis=1, keepdims=True), 1.0)
    err = np.abs(Ja - Jf) / scale
    assert err.max() < 1e-6, np.unravel_index(err.argmax(), err.shape)
    # banded: within the half-bandwidth IDA is given
    lo, up = half_bandwidths(Ja)
    band = bandwidth(P)
    assert lo <= band[0] and up <= band[1]
    ab = banded(jacobian(R, t, y, yp, cj), *band)
    assert ab.shape == (band[0] + band[1] + 1, P.layout.n)


@pytest.mark.parametrize("order", [1, 2])
def test_mean_element_rate_is_the_quadrature_mean(order, rng):
    """The band-edge events' per-element γ̇ from the vertex values equals ∫_e ½∂_yv dy / h_e by the
    quadrature, on a graded and refined mesh."""
    from tegap.gap.stepper import mean_element_rate

    refine = [{"y": 0.5, "width": 0.6, "factor": 3}]
    gap = {"L": 2.0, "elements": 7, "order": order, "grading": 1.7, "refine": refine}
    P = build_problem(_case(gap=gap))
    assert P.mesh.n_elements > 7 and np.ptp(P.mesh.h) > 0.1 * P.mesh.h.max()
    y, _ = _random_state(P, rng)
    quad = P.quad.per_element(0.5 * (P.quad.dV @ y)) / P.mesh.h
    np.testing.assert_allclose(mean_element_rate(P, y), quad, rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize("order", [1, 2])
def test_uniform_product_triplets_equal_the_general_ones(order, rng):
    """The broadcasting path of `product_triplets` (equal nonzero counts at every point) gives the
    general path's triplets in the same order; uneven counts take the general path, which is checked
    against the dense product."""
    import scipy.sparse as sp

    from tegap.gap import jacobian as jac

    P = build_problem(_case(order=order))
    q = P.quad
    uniform = 0
    for L, Rm in [(q.dV_T, q.E), (q.dV_T, q.T), (q.E_T, 0.5 * q.dV), (q.T_T, q.T), (q.E_T, q.E)]:
        Lc, Rr = sp.csc_matrix(L), sp.csr_matrix(Rm)
        cl, cr = np.diff(Lc.indptr), np.diff(Rr.indptr)
        if not (cl.min() == cl.max() and cr.min() == cr.max()):
            continue
        uniform += 1
        fast = jac._uniform_product_triplets(Lc, Rr, int(cl[0]), int(cr[0]))
        general = jac._general_product_triplets(Lc, Rr, cl, cr)
        for a, b in zip(fast, general):
            np.testing.assert_array_equal(a, b)
    assert uniform >= 2
    L = sp.random(7, 9, density=0.4, random_state=1, format="csr")
    Rm = sp.random(9, 5, density=0.4, random_state=2, format="csr")
    rows, cols, coef, point = jac.product_triplets(L, Rm)
    d = rng.standard_normal(9)
    M = np.zeros((7, 5))
    np.add.at(M, (rows, cols), coef * d[point])
    np.testing.assert_allclose(M, L.toarray() @ np.diag(d) @ Rm.toarray(), atol=1e-14)
