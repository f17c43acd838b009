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
import scipy.sparse as sp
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


# A smooth contrast (tanh λ(ρ₂)) that flows everywhere: no jumps, so P2's local θ should keep P2's
# accuracy. QA 12b's creep case; each point is its own uniform ODE under Σ (reference: scipy Radau
# on a fine set of points, the wall velocity by Simpson's rule).
S_K, S_ETA, S_LAM, S_SIG, S_L, S_T = 1.0, 0.05, 4.0, 0.2, 4.0, 6.0


def _smooth_raw(elements: int, order: int) -> dict:
    return {
        "name": "smooth-local-theta",
        "material": {
            "K": S_K,
            "eta": S_ETA,
            "relaxation": {"law": "power", "n": 1.0, "lambda": S_LAM},
            "meso": {"r_m": 1.0, "D": 0.0, "f": 1.0},
            "density": {
                "mode": "frozen",
                "profile": {"type": "tanh", "y0": 2.0, "left": 0.0, "right": 1.0, "width": 0.5},
                "lambda1": {"law": "table", "values": {0.0: 8.0, 1.0: 4.0}},
            },
        },
        "gap": {"L": S_L, "elements": elements, "order": order},
        "drive": {"control": "stress", "value": S_SIG},
        "initial": {"T_m": {"type": "tanh", "y0": 3.0, "left": 0.3, "right": 1.2, "width": 0.4}},
        "time": {"t_end": S_T, "rtol": 1e-9, "atol": 1e-12},
        "output": {"times": {"count": 7}, "plots": False},
    }


def _smooth_reference(times: np.ndarray, points: int = 201) -> np.ndarray:
    y = np.linspace(0.0, S_L, points)
    lam = np.interp(0.5 * (1.0 + np.tanh((y - 2.0) / 0.5)), [0.0, 1.0], [8.0, 4.0])
    tm0 = 0.3 + 0.9 * 0.5 * (1.0 + np.tanh((y - 3.0) / 0.4))
    n = points

    def rhs(t, u):
        eps, theta = u[:n], u[n:]
        rate = (S_SIG - S_K * eps) / S_ETA
        return np.concatenate([rate - eps * lam * np.sqrt(theta), rate * rate - theta])

    def jac(t, u):
        eps, theta = u[:n], np.maximum(u[n:], 1e-300)
        rate = (S_SIG - S_K * eps) / S_ETA
        a = -S_K / S_ETA - lam * np.sqrt(theta)
        b = -eps * lam / (2.0 * np.sqrt(theta))
        c = -2.0 * rate * S_K / S_ETA
        d = -np.ones(n)
        return sp.bmat([[sp.diags(a), sp.diags(b)], [sp.diags(c), sp.diags(d)]], format="csc")

    u0 = np.concatenate([np.zeros(n), tm0**2])
    sol = solve_ivp(
        rhs, (0.0, times[-1]), u0, "Radau", t_eval=times, jac=jac, rtol=1e-11, atol=1e-14
    )
    gd = (S_SIG - S_K * sol.y[:n]) / S_ETA
    h = y[1] - y[0]
    w = np.full(points, 2.0)
    w[1::2] = 4.0
    w[0] = w[-1] = 1.0
    return 2.0 * (h / 3.0) * (w @ gd)  # V = 2∫γ̇ dy


def test_p2s_local_theta_keeps_p2s_accuracy_on_a_smooth_contrast():
    """QA 12b: a DG P1 θ with a trapezoid mass (fd29d93) was at 5.8e-5 here with 20 P2 elements,
    second order, no better than P1 (5.5e-5); the DG P2 θ, P2's default at D = 0, is at the
    continuous θ's accuracy."""
    rec = Recorder()
    gap.solve(case_from_dict(_smooth_raw(20, 2)), rec)
    t = rec.column("t")
    ref = _smooth_reference(t)
    err = np.max(np.abs(rec.column("wall_velocity") - ref)) / np.max(np.abs(ref))
    assert err < 3e-6, err  # measured 1.7e-7 (continuous θ 2.2e-7, P1 5.5e-5; 401 points: same)
