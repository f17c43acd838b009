"""A run that runs out of steps on a lightly damped co-rotational rotation says so (QA 14a MED-4 and
LOW-1: 37 591 core steps, ~75 000 on the gap, at any rtol, with only 'raise time.max_steps')."""

from __future__ import annotations

import numpy as np
import pytest

from tegap.config import case_from_dict
from tegap.errors import RunFailure
from tegap.model.strain import rotation_note
from tegap.run import run_case


def test_rotation_note_names_the_largest_gamma_dot_tau_and_only_above_ten():
    assert rotation_note(np.array([1.0, 5.0]), np.array([1.0, 1.0])) == ""  # γ̇τ ≤ 10
    text = rotation_note(np.array([30.0, 1738.0, 5.0]), np.array([1.0, 23.0, 1.0]))
    assert "2γ̇ = 3476 /s" in text and "γ̇τ = 75.6" in text
    assert "γ̇τ = ∞" in rotation_note(2.0, 0.0)  # an elastic solid's rotation does not relax
    assert rotation_note(0.0, 0.0) == ""


def _raw(solver: str, corotational: bool = True) -> dict:
    raw = {
        "name": "q_rot",
        "solver": solver,
        "material": {
            "K": 2.189,
            "eta": 0.001074,
            "corotational": corotational,
            "relaxation": {"law": "power", "n": 0.3, "lambda": 2.447},
            "meso": {"r_m": 2.438},
        },
        "drive": {"control": "stress", "value": 1.874, "initial_value": 2.627},
        "initial": {"T_m": 0.0, "eps_d": 0.03483 if corotational else 0.0},
        "time": {"rtol": 1e-5, "atol": 1e-10, "t_end": 5.0, "max_steps": 1500},
        "output": {"times": {"count": 2}, "vtu": False, "plots": False},
    }
    if solver == "gap":
        raw["gap"] = {"L": 1.0, "elements": 4}
    return raw


@pytest.mark.parametrize("solver", ["uniform", "gap"])
def test_running_out_of_steps_on_the_rotation_names_it(solver, tmp_path):
    with pytest.raises(RunFailure) as exc:
        run_case(case_from_dict(_raw(solver)), tmp_path / "out")
    msg = str(exc.value)
    assert "ε and ε_d rotate at 2γ̇" in msg and "whatever rtol" in msg, msg
    assert exc.value.kind == "too_many_steps"
    assert "loosen rtol" not in msg  # it would not help


def test_small_strain_runs_do_not_blame_a_rotation(tmp_path):
    raw = _raw("uniform", corotational=False)
    raw["time"]["max_steps"] = 20  # runs out of steps in the start-up, with no rotation in Eq. (3a)
    with pytest.raises(RunFailure) as exc:
        run_case(case_from_dict(raw), tmp_path / "out")
    assert "rotate" not in str(exc.value) and "loosen rtol" in str(exc.value)
