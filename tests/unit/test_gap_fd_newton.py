"""tegap's banded difference-quotient Newton for a mobile ρ₂ (`tegap.gap.fd_newton`, QA 14a MED-3):
the stored band is the Jacobian (against dense central differences, ∂F/∂y and ∂F/∂ẏ apart), the
solve inverts it, J v is its product at any c_j, and the runs that IDA's own quotient stalled finish.
"""

from __future__ import annotations

import numpy as np
import pytest

from tegap.config import case_from_dict
from tegap.gap.fd_newton import BandDifferenceNewton, rate_pattern, state_pattern
from tegap.gap.problem import build_problem
from tegap.gap.residual import Residual
from tegap.gap.solve import run_problem
from tegap.gap.stepper import bandwidth
from tegap.gap.tolerances import atol_vector
from tegap.results import Recorder

from .test_gap_jacobian import _fd, _random_state


def _mobile(order=1, elements=9, **over) -> dict:
    """QA 14a's m_power (cases3/102 trimmed): P2, inertia, K(ρ₂), a tanh ρ₂ front, a pre-strain."""
    raw = {
        "name": "m_power",
        "material": {
            "K": 3.238,
            "eta": 0.002389,
            "rho": 1.208,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 2.445},
            "meso": {"r_m": 3.358},
            "density": {
                "mode": "mobile",
                "M": 1.308,
                "k_rho": 0.1349,
                "profile": {
                    "type": "tanh",
                    "y0": 1.353,
                    "left": 1.2,
                    "right": 0.8,
                    "width": 0.1685,
                },
                "K": {"law": "linear", "slope": 0.4477},
                "w0": {"type": "quadratic", "a": 0.05, "rho_bar": 1.0},
            },
        },
        "gap": {"L": 1.761, "elements": elements, "order": order},
        "drive": {"control": "rate", "value": 1.0},
        "initial": {"T_m": 0.132, "eps_e": 0.1813},
        "time": {"rtol": 1e-5, "atol": 1e-12, "t_end": 0.5, "max_steps": 1500},
        "output": {"times": {"count": 2}, "vtu": False},
    }
    for key, value in over.items():
        node = raw
        *path, last = key.split(".")
        for k in path:
            node = node.setdefault(k, {})
        node[last] = value
    return raw


VARIANTS = {
    "P1": {},
    "P2": {"order": 2},
    "P2-double-well-De-stress": {
        "order": 2,
        "material.density.w0": {"type": "double_well", "b": 0.1, "rho_a": 0.5, "rho_b": 1.5},
        "material.strain_diffusion": 0.09,
        "drive": {"control": "stress", "value": 0.6},
    },
    "P1-aging-wall-T_m": {
        "material.elasticity": {"law": "aging", "Delta": 0.5, "alpha": 2.0, "T1": 0.7},
        "material.meso": {"r_m": 3.358, "D": 0.4, "wall_T_m": {"upper": 0.2}},
    },
}


def _setup(name, rng, cj=13.0, t=0.3):
    over = dict(VARIANTS[name])
    order = over.pop("order", 1)
    P = build_problem(case_from_dict(_mobile(order=order, **over)))
    R = Residual(P)
    y, yp = _random_state(P, rng)
    Q = P.layout.Q
    y[Q] += 0.01 * P.mesh.L * rng.standard_normal(len(Q))  # ρ₂ = ∂_yQ off its profile
    yp[Q] = rng.uniform(-1.0, 1.0, len(Q))
    r = R.evaluate(t, y, yp)[0]
    B = BandDifferenceNewton(R, bandwidth(P), atol_vector(P))
    B.setup(t, y, yp, r, cj)
    return P, B, (t, y, yp, r)


def _dense(B: BandDifferenceNewton, cj: float) -> np.ndarray:
    """The stored band, unscaled, as a dense ∂F/∂y + c_j ∂F/∂ẏ."""
    n, kl, ku = B.n, B.kl, B.ku
    J = np.zeros((n, n))
    band = B.By + cj * B.Bp
    for j in range(n):
        for i in range(max(0, j - ku), min(n, j + kl + 1)):
            J[i, j] = band[ku + i - j, j] / B._row_scale[i]
    return J


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_band_is_the_jacobian_accumulator_rows_too(name, rng):
    """Against dense central differences with y and ẏ perturbed apart (`test_gap_jacobian._fd`), at
    two c_j: every row within 1e-6 of its largest entry — the accumulator rows, bilinear in Q and
    ∂_tQ, included (IDA's joint quotient had them 7.6 off at rtol 1e-5)."""
    P, B, (t, y, yp, r) = _setup(name, rng)
    for cj in (13.0, 400.0):
        Jf = _fd(B.R, t, y, yp, cj)
        Jb = _dense(B, cj)
        scale = np.maximum(np.abs(Jf).max(axis=1, keepdims=True), 1e-300)
        err = np.abs(Jb - Jf) / scale
        assert err.max() < 1e-6, (cj, P.layout.field[np.unravel_index(err.argmax(), err.shape)[0]])
    assert np.any(P.layout.field == "energy") and np.any(P.layout.field == "Q")


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_rate_pattern_covers_every_rate_dependence(name, rng):
    """Every nonzero of ∂F/∂ẏ (dense, one column at a time; F is linear in ẏ) is in `rate_pattern`,
    which the ẏ quotient's column groups rely on — and those groups are fewer than the band's."""
    P, B, (t, y, yp, r) = _setup(name, rng)
    n = P.layout.n
    r0 = B.R.evaluate(t, y, yp)[0]
    dense = np.zeros((n, n))
    for j in range(n):
        u = yp.copy()
        u[j] += 1.0
        dense[:, j] = B.R.evaluate(t, y, u)[0] - r0
    pattern = rate_pattern(B.R).toarray() != 0
    missed = (dense != 0) & ~pattern
    assert not missed.any(), [
        (P.layout.field[i], P.layout.field[j]) for i, j in zip(*missed.nonzero())
    ]
    assert len(B._passes["yp"]) < 0.5 * len(B._passes["y"])


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_state_pattern_covers_every_state_dependence(name, rng):
    """Every nonzero of ∂F/∂y (dense central differences at a random state) is in `state_pattern`,
    which the y quotient's column groups rely on — and those groups are fewer than the band's."""
    P, B, (t, y, yp, r) = _setup(name, rng)
    dense = _fd(B.R, t, y, yp, 0.0)
    pattern = state_pattern(B.R).toarray() != 0
    missed = (dense != 0) & ~pattern
    assert not missed.any(), [
        (P.layout.field[i], P.layout.field[j]) for i, j in zip(*missed.nonzero())
    ]
    assert len(B._passes["y"]) < B.kl + B.ku + 1


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_solve_inverts_the_band_and_jtimes_is_its_product(name, rng):
    P, B, (t, y, yp, r) = _setup(name, rng)
    n = P.layout.n
    for cj in (13.0, 3.0, 250.0):  # 13 is factorised; the others re-factor from the stored partials
        J = _dense(B, cj)
        rv = rng.standard_normal(n)
        zv = np.zeros(n)
        B.solve(t, y, yp, r, rv, zv, cj, 0.0)
        assert np.linalg.norm(J @ zv - rv) <= 1e-9 * np.linalg.norm(rv) * np.linalg.cond(J) ** 0.5
        v = rng.standard_normal(n)
        Jv = np.zeros(n)
        B.jtimes(t, y, yp, r, v, Jv, cj)
        np.testing.assert_allclose(Jv, J @ v, rtol=1e-12, atol=1e-12 * np.abs(J).max())
    assert B.stats.jac_evals == 1 and B.stats.factorizations == 3


@pytest.mark.parametrize("elements", [19, 40])
def test_mobile_p2_with_inertia_runs(elements):
    """QA 14a MED-3: P2 + inertia + mobile ρ₂. IDA's own band quotient hit max_steps = 3000 at
    t = 0.09 (19 elements, 22 s) and at t = 2e-9 (40 elements); now both reach t = 0.5 well inside
    max_steps = 1500, with mass conserved and the energy budget closed to the tolerance's order."""
    P = build_problem(case_from_dict(_mobile(order=2, elements=elements)))
    rec = Recorder()
    final, out = run_problem(P, rec)
    assert final.final["t"] == pytest.approx(0.5)
    assert out.steps < 1500 and out.njev < 200
    m = [f.scalars["mass_rho2"] for f in rec.frames]
    assert abs(m[-1] - m[0]) <= 1e-12 * m[0]
    assert abs(final.energy["residual"]) < 1e-4


def test_a_cold_start_under_a_sublinear_power_law_starts():
    """QA 14a cases3/093 (one sweep point): T_m = 0 with 1/τ ∝ T_m^0.5, a mobile double-well ρ₂.
    IDA's quotient ran it; increments of √u·|θ̇|/c_j ~ 1e-15 at θ = 0 (no atol floor) failed the
    consistent start on the singular slope."""
    raw = {
        "name": "rz093",
        "material": {
            "K": 2.656,
            "eta": 0.2073,
            "corotational": True,
            "relaxation": {"law": "power", "n": 0.5, "lambda": 10.24},
            "meso": {"r_m": 6.855, "f": 1.707},
            "density": {
                "mode": "mobile",
                "M": 4.611,
                "k_rho": 0.0584,
                "profile": {"type": "tanh", "y0": 0.3094, "left": 1.2, "right": 0.8, "width": 0.1},
                "K": {"law": "linear", "slope": 0.7379},
                "w0": {"type": "double_well", "b": 0.1, "rho_a": 0.5, "rho_b": 1.5},
            },
        },
        "drive": {"control": "rate", "value": 0.3433},
        "initial": {"T_m": 0.0},
        "time": {"rtol": 1e-7, "atol": 1e-8, "t_end": 2.088},  # IDA's first step is 1e-6·t_end
        "output": {"times": {"count": 2}, "vtu": False},
        "gap": {"L": 0.5863, "elements": 37, "order": 1},
    }
    final, out = run_problem(build_problem(case_from_dict(raw)), Recorder())
    assert final.final["t"] == pytest.approx(2.088) and out.steps < 3000


def test_column_groups_without_scipys_grouping_still_separate_rows(rng, monkeypatch):
    """The band stand-in for scipy's private `group_columns`: no two columns of a group share a row
    of the pattern (so the ẏ quotient stays exact), with more groups than the CPR grouping."""
    from tegap.gap import fd_newton

    P, B, _ = _setup("P2", rng)
    pattern = fd_newton.rate_pattern(B.R)
    cpr = fd_newton.column_groups(pattern)
    monkeypatch.setattr(fd_newton, "group_columns", None)
    band = fd_newton.column_groups(pattern)
    for colour in (cpr, band):
        for c in np.unique(colour):
            rows = pattern[:, np.flatnonzero(colour == c)].tocsr()
            assert np.all(np.diff(rows.indptr) <= 1)  # each row meets the group at most once
    assert band.max() > cpr.max()
