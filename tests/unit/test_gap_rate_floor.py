"""A stress-controlled gap says when its rate sinks to the error γ̇ = (Σ − σ^e)/η inherits from σ^e's
relative tolerance (`tegap.gap.solve.RateFloorWatch`, QA 13a LOW-1). Expected: the floor rtol·|Σ|/η
itself, and the ODE core (which eliminates ε through the constraint) as the independent reference."""

from __future__ import annotations

import numpy as np
import pytest

from tegap import gap, uniform
from tegap.config import case_from_dict
from tegap.results import Recorder


def _bifurcation(sigma: float, solver: str) -> dict:
    """MODEL.md U8: K = 50, η = 0.02, 1/τ = 4T_m, from the steady state of 14 to Σ; rest for Σ < 12.5."""
    return {
        "name": "rest",
        "solver": solver,
        "material": {
            "K": 50.0,
            "eta": 0.02,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 4.0},
            "meso": {"r_m": 0.2},
        },
        "drive": {"control": "stress", "value": sigma, "initial_value": 14.0},
        "initial": {"critical": True},
        "time": {"t_end": 2300.0, "rtol": 1e-9, "atol": 1e-14},
        "output": {"times": {"log": {"from": 1.0, "count": 40}}},
    }


def test_a_decay_to_rest_is_flagged_where_the_gap_leaves_the_ode_core():
    ref, rec = Recorder(), Recorder()
    uniform.solve(case_from_dict(_bifurcation(12.0, "uniform")), ref)
    fin = gap.solve(case_from_dict(_bifurcation(12.0, "gap")), rec)
    floor = 1e-9 * 12.0 / 0.02
    found = fin.extra["rate_unresolved"]
    assert found["floor"] == pytest.approx(floor, rel=1e-12)
    assert found["gamma_dot_max"] < 100.0 * floor
    t = np.array([f.t for f in rec.frames])
    gd_gap = np.array([f.scalars["apparent_rate"] / 2.0 for f in rec.frames])
    gd_ref = np.array([f.scalars["gamma_dot"] for f in ref.frames])
    before = t < found["t"]
    assert np.max(np.abs(gd_gap[before] / gd_ref[before] - 1.0)) < 1e-5
    assert abs(gd_gap[-1] / gd_ref[-1] - 1.0) > 1e-2  # what the warning is for: 45 % at t = 2300


def test_a_flowing_creep_is_not_flagged():
    fin = gap.solve(case_from_dict(_bifurcation(13.0, "gap")), Recorder())
    assert "rate_unresolved" not in fin.extra
    assert fin.final["apparent_rate"] / 2.0 == pytest.approx((13.0 - 50.0 / 4.0) / 0.02, rel=1e-6)


def test_a_steady_creep_fifty_floors_above_is_resolved_and_not_flagged():
    """QA 13b MED-3: a creep just above the threshold, steady at γ̇ = (Σ − K/λ)/η = 2.5e-5, i.e.
    50 floors (rtol·Σ/η = 5e-7), was flagged at t = 0 while it matched the ODE core to 4e-9: a steady
    state carries no such error; only a decay is flagged now."""
    raw = {
        "name": "near-threshold",
        "solver": "gap",
        "material": {
            "K": 1.0,
            "eta": 0.02,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 10.0},
            "meso": {"r_m": 1.0},
        },
        "drive": {"control": "stress", "value": 0.1000005},
        "initial": {"eps_e": 0.1, "T_m": 2.5e-5},
        "time": {"t_end": 20.0, "rtol": 1e-7, "atol": 1e-14},
        "output": {"times": {"count": 20}},
    }
    fin = gap.solve(case_from_dict(raw), Recorder())
    assert "rate_unresolved" not in fin.extra
    expected = (0.1000005 - 0.1) / 0.02
    assert fin.final["apparent_rate"] / 2.0 == pytest.approx(expected, rel=1e-5)
