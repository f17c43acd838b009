"""Uniform core vs scipy Radau: a 100-rate transient flow curve (dwell at each rate, state carried over).

Small strain, the benchmark material (K = 1, η = 0.02, hybrid λ₁ = 10, T₀ = 0.05, r_m = 1), rates
log-spaced 0.01 … 10, dwell `DWELL` at each. Both integrate the same ODE ∂_tε = γ̇ − ε/τ,
∂_tθ = −r_m(θ − f²γ̇²) (Eq. (3a), (8)) at rtol 1e-8; the reference is `solve_ivp(method="Radau")` with the
analytic 2×2 Jacobian and the laws from `MaterialModel`.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from tegap.bench.cases import BASE
from tegap.config import case_from_dict
from tegap.model.material import MaterialModel
from tegap.results import Recorder

DWELL = 30.0
RTOL, ATOL = 1e-8, 1e-11


def _raw(n_rates: int) -> dict:
    return {
        "name": "bench-flow-curve",
        "material": {k: v for k, v in BASE["material"].items()},
        "drive": {"control": "rate", "value": 0.01},
        "time": {"t_end": DWELL, "rtol": RTOL, "atol": ATOL},
        "initial": {"eps_e": 0.0, "T_m": 0.01},
        "flow_curve": {
            "rates": {"log": {"from": 0.01, "count": n_rates}},
            "to": 10.0,
            "method": "transient",
            "dwell": DWELL,
        },
        "output": {"vtu": False, "plots": False},
    }


def rates(n_rates: int) -> np.ndarray:
    return np.geomspace(0.01, 10.0, n_rates)


def flow_curve_tegap(uni, n_rates: int = 100) -> tuple[float, np.ndarray]:
    """(wall time, σ per rate) of `tegap.uniform.flow_curve`."""
    case = case_from_dict(_raw(n_rates))
    rec = Recorder()
    t0 = time.perf_counter()
    uni.flow_curve(case, rec)
    return time.perf_counter() - t0, rec.column("sigma")


def flow_curve_radau(n_rates: int = 100) -> tuple[float, np.ndarray]:
    """(wall time, σ per rate) of the scipy Radau reference."""
    case = case_from_dict(_raw(n_rates))
    mm = MaterialModel(case.material)
    m = case.material.meso
    out = []
    y = np.array([0.0, 0.01**2])
    t0 = time.perf_counter()
    for gd in rates(n_rates):

        def f(t, u, gd=gd):
            g, _ = mm.inv_tau(u[1])
            return np.array([gd - g * u[0], -m.r_m * (u[1] - m.f**2 * gd * gd)])

        def jac(t, u, gd=gd):
            g, dg = mm.inv_tau(u[1])
            return np.array([[-g, -dg * u[0]], [0.0, -m.r_m]])

        sol = solve_ivp(f, (0.0, DWELL), y, method="Radau", rtol=RTOL, atol=ATOL, jac=jac)
        y = sol.y[:, -1]
        out.append(mm.K * y[0] + mm.eta * gd)
    return time.perf_counter() - t0, np.array(out)
