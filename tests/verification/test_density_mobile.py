"""Mobile structure density ρ₂ (MODEL.md §2.6, `tegap.gap.density`): acceptance tests of issue 8.

(1) mass ∫ρ₂dy conserved to 1e-12 relative over a long sheared, demixing run (cumulative-mass Q);
(2) a stationary state has uniform μ₂ (Eq. (26a)) to the solver tolerance, and the energy budget
    (MODEL.md §2.7 with E_ρ and ∫M(∂μ₂)²) closes;
(3) with T_m and ε frozen (no shear, θ = ε = 0) the ρ₂ equation alone reproduces a manufactured
    solution: L2 rate k for ρ₂ = ∂_yQ ∈ DG P_{k−1} (fit over 3 meshes), ≥ 2 for Q;
(4) the residual's coupling stays inside the declared band (the banded difference quotients rely
    on it) and the analytic Jacobian refuses a mobile ρ₂ rather than returning a wrong matrix.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tegap.config import case_from_dict, load_case
from tegap.errors import CaseError
from tegap.gap.initial import initial_state
from tegap.gap.jacobian import jacobian
from tegap.gap.problem import build_problem
from tegap.gap.residual import Residual
from tegap.gap.solve import run_problem
from tegap.gap.stepper import bandwidth
from tegap.results import Recorder

CASE = Path(__file__).resolve().parents[2] / "cases" / "gap" / "density-band.yaml"


def _rest_case(**dens) -> dict:
    d = {
        "mode": "mobile",
        "M": 1.0,
        "k_rho": 0.05,
        "profile": {"type": "tanh", "y0": 0.5, "left": 0.9, "right": 1.1, "width": 0.1},
        "w0": {"type": "double_well", "b": 1.0, "rho_a": 0.5, "rho_b": 1.5},
    }
    d.update(dens)
    return {
        "name": "rest",
        "material": {
            "K": 1.0,
            "eta": 0.1,
            "relaxation": {"law": "hybrid", "lambda1": 10.0, "T0": 0.05},
            "meso": {"r_m": 1.0, "D": 1.0},
            "density": d,
        },
        "gap": {"L": 1.0, "elements": 40, "order": 1},
        "drive": {"control": "rate", "value": 0.0},
        "initial": {"eps_e": 0.0, "T_m": 0.0},
        "time": {"t_end": 50.0, "rtol": 1e-8, "atol": 1e-11},
        "output": {"times": {"count": 6}},
    }


def _run(case, **kw):
    P = build_problem(case, **kw)
    rec = Recorder()
    final, out = run_problem(P, rec)
    return P, rec.frames, final, out


def test_mass_conserved_long_sheared_run():
    """(1) 40 elements, t = 4000 (~20 ρ₂ diffusion times over L), band + demixing: |Δm|/m ≤ 1e-12."""
    case = load_case(
        CASE,
        ["gap.elements=40", "time.t_end=4000", "output.times.count=21", "output.vtu=false"],
    )
    P, frames, final, out = _run(case)
    m = np.array([f.scalars["mass_rho2"] for f in frames])
    drift = np.max(np.abs(m - m[0])) / m[0]
    assert drift < 1e-12, drift
    rho = frames[-1].point_data["rho2"]
    assert rho.max() - rho.min() > 0.8  # it did demix
    assert frames[-1].scalars["band_width"] < 0.5 * P.L  # and shear localised
    assert abs(final.energy["residual"]) < 1e-4


def test_stationary_state_has_uniform_mu2():
    """(2) demixing at rest to equilibrium: max μ₂ − min μ₂ at the solver tolerance, budget closes."""
    P, frames, final, _ = _run(case_from_dict(_rest_case()))
    f0, f1 = frames[0], frames[-1]
    spread0 = np.ptp(f0.cell_data["mu2"])
    spread = np.ptp(f1.cell_data["mu2"])
    assert spread < 1e-9 * max(spread0, 1.0), (spread0, spread)
    assert np.ptp(f1.point_data["rho2"]) > 0.7  # phase separated (interface ~ sqrt(k_ρ/b))
    assert abs(final.energy["residual"]) < 1e-5
    assert final.energy["dissipated_density"] > 0
    assert f1.scalars["E_rho"] < f0.scalars["E_rho"]


def test_A_slope_rejected():
    raw = _rest_case(A_slope=0.5)
    with pytest.raises(CaseError, match="A_slope"):
        build_problem(case_from_dict(raw))


# ------------------------------------------------------------------ (3) manufactured solution
RB, AMP, MOB, KR, B, RA, RBB = 1.6, 0.1, 1.0, 0.01, 1.0, 0.5, 1.5
PI = np.pi


def _exact(y, t):
    """ρ₂ = ρ̄ + a cos(πy)(1 + t) on L = 1 (∫ρ₂ constant, ∂ρ₂ = ∂³ρ₂ = 0 at the walls)."""
    s = 1.0 + t
    rho = RB + AMP * np.cos(PI * y) * s
    Q = RB * y + AMP / PI * np.sin(PI * y) * s
    return rho, Q


def _sources(t, y):
    rho, _ = _exact(y, t)
    s = 1.0 + t
    r1 = -AMP * PI * np.sin(PI * y) * s
    r3 = AMP * PI**3 * np.sin(PI * y) * s
    da, db = rho - RA, rho - RBB
    w2 = 2 * B * (db * (da + db) + da * (da + db) + 2 * da * db)  # w₀″
    dmu = w2 * r1 - KR * r3
    Qt = AMP / PI * np.sin(PI * y)
    return {"Q": Qt - MOB * dmu}


def _mms_errors(elements, order):
    raw = _rest_case(
        M=MOB,
        k_rho=KR,
        profile={"type": "uniform", "value": RB},  # sets the mass; Q itself starts exact
        w0={"type": "double_well", "b": B, "rho_a": RA, "rho_b": RBB},
    )
    raw["gap"] = {"L": 1.0, "elements": elements, "order": order}
    raw["time"] = {"t_end": 0.5, "rtol": 1e-9, "atol": 1e-12}
    raw["output"] = {"times": {"count": 2}}
    P = build_problem(case_from_dict(raw), sources=_sources)
    # start from the exact Q (interpolant at the dofs)
    y0 = initial_state(P)
    _, Qd = _exact(P.cbasis.doflocs[0], 0.0)
    y0[P.layout.Q] = Qd
    rec = Recorder()
    _, out = run_problem(P, rec, restart=(0.0, y0, np.zeros_like(y0)))
    y = out.y
    q = P.quad
    rho_ex, Q_ex = _exact(q.y, out.t)
    e_rho = np.sqrt(np.sum(q.w * (q.dQ @ y - rho_ex) ** 2))
    e_Q = np.sqrt(np.sum(q.w * (q.Q @ y - Q_ex) ** 2))
    return e_rho, e_Q


@pytest.mark.parametrize("order,meshes", [(1, (8, 16, 32)), (2, (4, 8, 16))])
def test_manufactured_density_rates(order, meshes):
    """(3) L2 rates (least-squares fit over 3 meshes): ρ₂ ∈ DG P_{k−1} → k (measured 1.00, 2.00).

    Q = ∫ρ₂ inherits the smooth O(h^k) ρ₂ error: rate 2 for P1 (= k + 1) and for P2 only ~2.2–2.5
    (→ 2), not k + 1 = 3 — the interior-penalty μ₂ of the fourth-order term is O(h²) accurate."""
    errs = np.array([_mms_errors(n, order) for n in meshes])
    h = 1.0 / np.array(meshes)
    rate_rho = np.polyfit(np.log(h), np.log(errs[:, 0]), 1)[0]
    rate_Q = np.polyfit(np.log(h), np.log(errs[:, 1]), 1)[0]
    assert rate_rho > order - 0.15, (rate_rho, errs)
    assert rate_Q > 1.85, (rate_Q, errs)


# ------------------------------------------------------------------ (4) band structure
def _fd_jacobian(R, y, yp, cj=3.0, h=1e-7):
    n = len(y)
    J = np.zeros((n, n))
    for j in range(n):
        d = np.zeros(n)
        d[j] = h * max(1.0, abs(y[j]))
        a = R.evaluate(0.3, y + d, yp)[0] - R.evaluate(0.3, y - d, yp)[0]
        b = R.evaluate(0.3, y, yp + d)[0] - R.evaluate(0.3, y, yp - d)[0]
        J[:, j] = (a + cj * b) / (2 * d[j])
    return J


@pytest.mark.parametrize("order", [1, 2])
def test_coupling_inside_declared_band(order):
    raw = _rest_case(
        K={"law": "linear", "slope": 0.7}, lambda1={"law": "exponential", "slope": 0.4}
    )
    raw["gap"] = {"L": 1.0, "elements": 7, "order": order}
    raw["drive"] = {"control": "rate", "value": 0.5}
    raw["material"]["corotational"] = True
    P = build_problem(case_from_dict(raw))
    rng = np.random.default_rng(3)
    y = initial_state(P)
    lay = P.layout
    y[lay.theta] = rng.uniform(0.05, 0.6, len(lay.theta))
    y[lay.eps] = rng.uniform(-0.2, 0.3, len(lay.eps))
    y[lay.eps_d] = rng.uniform(-0.1, 0.2, len(lay.eps_d))
    y[lay.Q] += 0.05 * rng.uniform(-1, 1, len(lay.Q))
    yp = rng.uniform(-1, 1, lay.n)
    R = Residual(P)
    J = _fd_jacobian(R, y, yp)
    lo, up = bandwidth(P)
    i, j = np.nonzero(np.abs(J) > 1e-9)
    assert np.all(i - j <= lo) and np.all(j - i <= up), (np.max(i - j), np.max(j - i), lo)
    with pytest.raises(ValueError, match="mobile"):
        jacobian(R, 0.3, y, yp, 3.0)
