"""S6 (MODEL.md §4): manufactured solutions with sources on all four equations.

Exact fields (L = 1, rate control v(L) = V, zero-flux θ walls, co-rotational, hybrid 1/τ, ρ > 0):
    v = Vy + a sin(πy)·s(t),  ε = 0.1 + 0.05 sin(2y)·s(t),  ε_d = 0.02 + 0.03 cos(y)·s(t),
    θ = 0.5 + 0.2 cos(πy)·s(t),
and the sources s_v = ρ∂_tv − ∂_yσ (Eq. (1)), s_ε, s_εd the defects of Eq. (12), s_θ the defect of
Eq. (8). With s(t) = 1 + t (BDF is exact for it) the L2 errors measure the space discretisation:
rate k + 1 for v, θ ∈ P_k, rate k for ε, ε_d ∈ DG P_{k−1}. With s(t) = 1 + ½sin(3t) the time error
falls with rtol.
"""

from __future__ import annotations

import numpy as np
import pytest
import skfem

from tegap.config import case_from_dict
from tegap.gap.problem import build_problem
from tegap.gap.solve import run_problem
from tegap.results import Recorder

K, ETA, RHO, LAM1, T0, RM, D, F, V, A = 1.0, 0.5, 1.0, 2.0, 0.5, 1.0, 0.3, 1.0, 1.0, 0.3
PI = np.pi


def _time(kind):
    if kind == "linear":
        return (lambda t: 1.0 + t), (lambda t: 1.0)
    return (lambda t: 1.0 + 0.5 * np.sin(3 * t)), (lambda t: 1.5 * np.cos(3 * t))


def exact(y, t, kind):
    s, ds = _time(kind)
    st, dst = s(t), ds(t)
    return {
        "v": V * y + A * np.sin(PI * y) * st,
        "v_t": A * np.sin(PI * y) * dst,
        "v_y": V + A * PI * np.cos(PI * y) * st,
        "v_yy": -A * PI * PI * np.sin(PI * y) * st,
        "eps": 0.1 + 0.05 * np.sin(2 * y) * st,
        "eps_t": 0.05 * np.sin(2 * y) * dst,
        "eps_y": 0.1 * np.cos(2 * y) * st,
        "eps_d": 0.02 + 0.03 * np.cos(y) * st,
        "eps_d_t": 0.03 * np.cos(y) * dst,
        "theta": 0.5 + 0.2 * np.cos(PI * y) * st,
        "theta_t": 0.2 * np.cos(PI * y) * dst,
        "theta_yy": -0.2 * PI * PI * np.cos(PI * y) * st,
    }


def sources(kind):
    def src(t, y):
        u = exact(y, t, kind)
        gd = 0.5 * u["v_y"]
        g = LAM1 * u["theta"] / (T0 + np.sqrt(u["theta"]))
        return {
            "v": RHO * u["v_t"] - (K * u["eps_y"] + 0.5 * ETA * u["v_yy"]),
            "eps": u["eps_t"] - (gd * (1 - 2 * u["eps_d"]) - g * u["eps"]),
            "eps_d": u["eps_d_t"] - (2 * gd * u["eps"] - g * u["eps_d"]),
            "theta": u["theta_t"] - D * u["theta_yy"] + RM * (u["theta"] - F * F * gd * gd),
        }

    return src


def _case(elements, order, rtol, t_end):
    return case_from_dict(
        {
            "name": "mms",
            "material": {
                "K": K,
                "eta": ETA,
                "rho": RHO,
                "corotational": True,
                "relaxation": {"law": "hybrid", "lambda1": LAM1, "T0": T0},
                "meso": {"r_m": RM, "D": D, "f": F},
            },
            "gap": {"L": 1.0, "elements": elements, "order": order},
            "drive": {"control": "rate", "value": V},
            "time": {"t_end": t_end, "rtol": rtol, "atol": rtol * 1e-2},
            "output": {"times": {"list": [t_end]}},
        }
    )


def run_mms(elements, order, kind="linear", rtol=1e-10, t_end=0.5):
    """Final state and the problem of one manufactured run started on the exact interpolant."""
    P = build_problem(_case(elements, order, rtol, t_end), sources=sources(kind))
    lay = P.layout
    y0 = np.zeros(lay.n)
    yc = P.cbasis.doflocs[0]
    u = exact(yc, 0.0, kind)
    y0[lay.v] = u["v"]
    y0[lay.theta] = u["theta"]
    # DG strain: the L2 projection (a nodal interpolant's error would persist, ε has no smoothing)
    db = skfem.Basis(P.mesh.mesh, P.dbasis.elem, intorder=10)
    for name in ("eps", "eps_d"):
        y0[getattr(lay, name)] = db.project(lambda x, n=name: exact(x[0], 0.0, kind)[n])
    _, out = run_problem(P, Recorder(), restart=(0.0, y0, np.zeros(lay.n)))
    return P, out


def l2_errors(P, y, t, kind):
    """L2 norms of the errors, with a high-order quadrature."""
    lay = P.layout
    ec, ed = P.cbasis.elem, P.dbasis.elem
    cb = skfem.Basis(P.mesh.mesh, ec, intorder=10)
    db = skfem.Basis(P.mesh.mesh, ed, intorder=10)
    x = np.asarray(cb.global_coordinates()[0])
    u = exact(x, t, kind)
    err = {}
    for name, basis, idx in (
        ("v", cb, lay.v),
        ("theta", cb, lay.theta),
        ("eps", db, lay.eps),
        ("eps_d", db, lay.eps_d),
    ):
        uh = np.asarray(basis.interpolate(y[idx]))
        err[name] = float(np.sqrt(np.sum(np.asarray(basis.dx) * (uh - u[name]) ** 2)))
    return err


@pytest.mark.parametrize("order,meshes", [(1, (8, 16, 32)), (2, (4, 8, 16))])
def test_spatial_convergence_rates(order, meshes):
    errs = []
    for ne in meshes:
        P, out = run_mms(ne, order)
        errs.append(l2_errors(P, out.y, out.t, "linear"))
    h = 1.0 / np.array(meshes)
    rates = {name: np.polyfit(np.log(h), np.log([e[name] for e in errs]), 1)[0] for name in errs[0]}
    expect = {"v": order + 1, "theta": order + 1, "eps": order, "eps_d": order}
    for name, p in expect.items():
        assert rates[name] > p - 0.25, (name, rates, errs)


def test_time_error_falls_with_rtol():
    ref_P, ref = run_mms(16, 2, "sine", rtol=1e-11)
    diffs = []
    for rtol in (1e-4, 1e-6, 1e-8):
        _, out = run_mms(16, 2, "sine", rtol=rtol)
        d = out.y - ref.y
        sel = np.concatenate([ref_P.layout.v, ref_P.layout.theta, ref_P.layout.eps])
        diffs.append(float(np.max(np.abs(d[sel]))))
    assert diffs[0] > diffs[1] > diffs[2], diffs
    assert diffs[2] < 1e-6
