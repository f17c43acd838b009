"""The benchmark problems as tegap cases (MODEL.md S1: a shear band in a homogeneous hybrid-τ material).

Both problems start from rest (ε = 0) with a meso-temperature bump seeded at the moving wall, so the band
nucleates there (MODEL.md S1: "seed T_m at the moving wall"); V = 40 < 2γ̇_min L = 100 localises. With
K = 1, η = 0.02, λ₁ = 10, T₀ = 0.05 the selected stress is σ* ≈ 0.1206 and γ̇_F ≈ 0.640, so the
stationary band is d = V/(2γ̇_F) ≈ 31 wide.

* `transient`: the banding transient, t_end = `T_TRANSIENT` (band forming and spreading).
* `stationary`: the same run continued to `T_STATIONARY` (a stationary band: the integrator's steps grow).
"""

from __future__ import annotations

import copy
from typing import Any

from tegap.config import Case, case_from_dict

T_TRANSIENT = 20.0
T_STATIONARY = 400.0

PROBLEMS = ("transient", "stationary")

BASE: dict[str, Any] = {
    "name": "bench",
    "material": {
        "K": 1.0,
        "eta": 0.02,
        "rho": 0.0,
        "corotational": False,
        "relaxation": {"law": "hybrid", "lambda1": 10.0, "T0": 0.05},
        "meso": {"r_m": 1.0, "D": 1.0, "f": 1.0},
    },
    "drive": {"control": "rate", "value": 40.0},
    "gap": {"L": 100.0, "elements": 100, "order": 1},
    # T_m: background 0.05, a bump of 0.5 in the last ~5 units of the gap (tanh, width 2).
    "initial": {
        "eps_e": 0.0,
        "T_m": {"type": "tanh", "y0": 95.0, "left": 0.05, "right": 0.5, "width": 2.0},
    },
    "time": {"t_end": T_TRANSIENT, "rtol": 1e-6, "atol": 1e-9},
    "output": {
        "times": {"list": [0.0, T_TRANSIENT]},
        "vtu": False,
        "plots": False,
        "checkpoint": False,
    },
    "solver": "gap",
}


def bench_raw(
    problem: str = "transient",
    elements: int = 100,
    order: int = 1,
    rtol: float = 1e-6,
    atol: float = 1e-9,
) -> dict[str, Any]:
    """The raw case dict of one benchmark problem (see module docstring)."""
    if problem not in PROBLEMS:
        raise ValueError(f"problem must be one of {PROBLEMS}, got {problem!r}")
    raw = copy.deepcopy(BASE)
    t_end = T_TRANSIENT if problem == "transient" else T_STATIONARY
    raw["name"] = f"bench-{problem}-N{elements}-P{order}"
    raw["gap"].update({"elements": int(elements), "order": int(order)})
    raw["time"].update({"t_end": t_end, "rtol": float(rtol), "atol": float(atol)})
    raw["output"]["times"] = {"list": [0.0, t_end]}
    return raw


def bench_case(
    problem: str = "transient",
    elements: int = 100,
    order: int = 1,
    rtol: float = 1e-6,
    atol: float = 1e-9,
) -> Case:
    """One benchmark problem as a validated tegap case."""
    return case_from_dict(bench_raw(problem, elements, order, rtol, atol))
