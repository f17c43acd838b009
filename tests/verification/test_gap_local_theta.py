"""A local θ (D = 0) across a material contrast: `gap.theta_space` (MODEL.md §2.4, §2.6).

Stress control without inertia: Σ(t) is the stress at every point, and with D = 0 every point evolves on
its own, ε' = γ̇ − ε/τ(θ), θ' = −r_m(θ − f²γ̇²), γ̇ = (Σ − Kε)/η (Eq. (3a), (8), (9a)). A frozen λ band
makes two uniform materials, so the wall velocity is V = 2(γ̇_out L_out + γ̇_in L_in), from two scalar
ODEs (scipy Radau here, independent of tegap), on any mesh with nodes at the band edges. A continuous θ
carried the band's heating into the solid next to it (QA 11a: +8.5 / 4.3 / 2.1 % at 40 / 80 / 160
elements); the discontinuous θ is exact up to the time integration.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tegap import gap
from tegap.config import case_from_dict
from tegap.results import Recorder

K, ETA, N_POW, LAM, LAM_BAND, SIGMA, TM0, L = 2.0, 0.02, 1.5, 12.0, 24.0, 0.12, 0.5, 10.0
Y1, Y2, T_END = 2.5, 5.0, 20.0


def _raw(elements: int, theta_space: str = "auto", order: int = 1) -> dict:
    return {
        "name": "local-theta",
        "material": {
            "K": K,
            "eta": ETA,
            "relaxation": {"law": "power", "n": N_POW, "lambda": LAM},
            "meso": {"r_m": 1.0, "D": 0.0, "f": 1.0},
            "density": {
                "mode": "frozen",
                "profile": {"type": "band", "y1": Y1, "y2": Y2, "inside": 0.0, "outside": 1.0},
                "lambda1": {"law": "table", "values": {0.0: LAM_BAND, 1.0: LAM}},
            },
        },
        "gap": {"L": L, "elements": elements, "order": order, "theta_space": theta_space},
        "drive": {"control": "stress", "value": SIGMA},
        "initial": {"T_m": TM0},
        "time": {"t_end": T_END, "rtol": 1e-9, "atol": 1e-12},
        "output": {"times": {"list": [0.0, 5.0, 10.0, T_END]}, "plots": False},
    }


def _uniform_rate(lam: float, times: np.ndarray) -> np.ndarray:
    def rhs(t, u):
        eps, theta = u
        gd = (SIGMA - K * eps) / ETA
        inv_tau = lam * max(theta, 0.0) ** (0.5 * N_POW)
        return [gd - eps * inv_tau, -(theta - gd * gd)]

    sol = solve_ivp(
        rhs, (0.0, times[-1]), [0.0, TM0**2], "Radau", t_eval=times, rtol=1e-12, atol=1e-14
    )
    return (SIGMA - K * sol.y[0]) / ETA


def _reference_velocity(times: np.ndarray) -> np.ndarray:
    inside = Y2 - Y1
    return 2.0 * (
        _uniform_rate(LAM, times) * (L - inside) + _uniform_rate(LAM_BAND, times) * inside
    )


@pytest.mark.parametrize(("elements", "order"), [(20, 1), (40, 1), (10, 2)])
def test_a_local_theta_keeps_a_lambda_band_exact_on_any_mesh(elements, order):
    rec = Recorder()
    gap.solve(case_from_dict(_raw(elements, "auto", order)), rec)  # auto: a DG θ at D = 0
    t = rec.column("t")
    ref = _reference_velocity(t)
    np.testing.assert_allclose(rec.column("wall_velocity"), ref, rtol=2e-7)


def test_the_continuous_theta_leaks_across_the_band_edge():
    """The same case with `theta_space: continuous`: first order in h (what the DG θ removes)."""
    errs = []
    for n in (40, 80):
        rec = Recorder()
        gap.solve(case_from_dict(_raw(n, "continuous")), rec)
        errs.append(
            rec.column("wall_velocity")[-1] / _reference_velocity(np.array([0.0, T_END]))[-1] - 1
        )
    assert errs[0] > 0.05 and 1.7 < errs[0] / errs[1] < 2.3  # measured +8.5 %, +4.3 %
