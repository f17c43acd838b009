"""θ that starts with a jump — a wall T_m unlike the initial T_m at its wall, or a step / band initial
T_m — lumps P1's θ mass under `gap.theta_mass: auto` and gets a note (QA 14a MED-2)."""

from __future__ import annotations

import math

import pytest

from tegap import gap
from tegap.config import case_from_dict
from tegap.config.solver_rules import case_notes, initial_theta_jumps, wall_theta_jumps
from tegap.gap.problem import build_problem
from tegap.results import Recorder


def _wall(theta_mass: str = "auto", elements: int = 20) -> dict:
    """QA 14a's wt_p1: T_m held at 1 at the upper wall, T_m(0) = 0, D = 0.1 (ℓ = 0.32, h = 0.05)."""
    return {
        "name": "wall-jump",
        "solver": "gap",
        "material": {
            "K": 1.0,
            "eta": 0.02,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 10.0},
            "meso": {"r_m": 1.0, "D": 0.1, "wall_T_m": {"upper": 1.0}},
        },
        "gap": {"L": 1.0, "elements": elements, "order": 1, "theta_mass": theta_mass},
        "drive": {"control": "rate", "value": 0.1},
        "initial": {"T_m": 0.0},
        "time": {"t_end": 1.0, "max_steps": 50000},
        "output": {"times": {"count": 4}},
    }


def test_a_wall_jump_is_found_noted_and_lumped():
    case = case_from_dict(_wall())
    assert wall_theta_jumps(case) == [("upper", 1.0, 0.0)] and initial_theta_jumps(case)
    assert any("wall_T_m.upper = 1 but initial.T_m there is 0" in n for n in case_notes(case))
    P = build_problem(case)
    assert P.nodal is not P.quad  # lumped: θ's mass at the Gauss–Lobatto nodes
    C = build_problem(case_from_dict(_wall("consistent")))
    assert C.nodal is C.quad
    matched = _wall()  # a tanh that reaches the wall value 1 at y = L = 1: right·½(1 + tanh 4) = 1
    right = 2.0 / (1.0 + math.tanh(4.0))
    matched["initial"]["T_m"] = {
        "type": "tanh",
        "y0": 0.8,
        "left": 0.0,
        "right": right,
        "width": 0.05,
    }
    assert not wall_theta_jumps(case_from_dict(matched))


def test_a_wall_jump_runs_in_a_tenth_of_the_steps_within_the_mesh_error():
    """Consistent mass: 12 167 steps at 20 elements; lumped (now auto): 1 293. Both converge as h²
    to σ = 0.0130918 (320 elements): 1.6e-3 / 3.7e-3 off at 20, 9e-5 / 2.2e-4 at 80."""
    auto = gap.solve(case_from_dict(_wall()), Recorder())
    cons = gap.solve(case_from_dict(_wall("consistent")), Recorder())
    fine = gap.solve(case_from_dict(_wall("consistent", elements=160)), Recorder())
    assert auto.stats["steps"] * 5 < cons.stats["steps"]
    ref = fine.final["wall_stress"]
    assert abs(auto.final["wall_stress"] / ref - 1) < 5e-3
    assert abs(cons.final["wall_stress"] / ref - 1) < 5e-3


def test_a_band_initial_t_m_lumps_and_runs():
    """QA 14a fz031: a band initial T_m (0.048 in a band, 0.887 outside) at h = 0.8ℓ failed with θ < 0
    under the consistent mass; auto now lumps it."""
    raw = {
        "name": "fz031",
        "solver": "gap",
        "material": {
            "K": 0.3707,
            "eta": 0.2464,
            "corotational": True,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 4.304},
            "meso": {"r_m": 0.8715, "D": 0.03101},
            "elasticity": {"law": "aging", "Delta": 1.788, "alpha": 1.789, "T1": 0.1133},
        },
        "gap": {"L": 4.504, "elements": 29, "refine": [{"y": 1.797, "width": 0.6283, "factor": 3}]},
        "drive": {
            "control": "rate",
            "protocol": [
                {"until": 0.1018, "value": 3.842},
                {"until": 0.3028, "value": 2.41},
                {"until": 0.4618, "value": -0.7737},
            ],
        },
        "initial": {
            "T_m": {"type": "band", "y1": 1.054, "y2": 1.664, "inside": 0.04828, "outside": 0.8867},
            "perturbation": {"amplitude": 0.0008806, "seed": 58, "field": "eps_e"},
        },
        "time": {"rtol": 1e-4, "atol": 1e-12, "t_end": 0.4618},
        "output": {"times": {"count": 15}},
    }
    assert initial_theta_jumps(case_from_dict(raw))
    fin = gap.solve(
        case_from_dict(raw), Recorder()
    )  # the consistent mass: θ < 0 after 23 304 steps
    assert fin.final["t"] == pytest.approx(0.4618)
