"""An interrupted run's summary.json keeps the counters so far (QA 9b: steps, rhs_evals and
jac_evals were null after SIGTERM; failed runs had them)."""

from __future__ import annotations

import json

import pytest

from tegap import interrupt
from tegap.config import case_from_dict
from tegap.run import run_case

MATERIAL = {
    "K": 1.0,
    "eta": 0.1,
    "relaxation": {"law": "power", "n": 1.0, "lambda": 3.0},
    "meso": {"r_m": 2.0},
}


@pytest.mark.parametrize("solver", ["uniform", "gap"])
def test_interrupted_summary_has_the_step_counts(tmp_path, solver):
    raw = {
        "name": "stop",
        "solver": solver,
        "material": MATERIAL,
        "drive": {"control": "rate", "value": 1.0},
        "initial": {"eps_e": 0.0, "T_m": 0.1},
        "time": {"t_end": 5.0, "rtol": 1e-6},
        "output": {"times": {"count": 10}, "plots": False},
    }
    interrupt.request()
    try:
        with pytest.raises(interrupt.Interrupted):
            run_case(case_from_dict(raw), tmp_path / solver, quiet=True)
    finally:
        interrupt.clear()
    summary = json.loads((tmp_path / solver / "summary.json").read_text())
    assert summary["failure"]["kind"] == "interrupted"
    stats = summary["stats"]
    # the flag is up from the start: the run stops at its first frame, after 0 steps (a count, not null)
    for key in ("steps", "rhs_evals"):
        assert isinstance(stats[key], int) and stats[key] >= 0, key


def test_a_stop_far_from_the_next_output_stops_the_gap_at_its_next_step(monkeypatch):
    """QA 13a LOW-2: a SIGTERM waited for the next output time (and its checkpoint), 13 minutes on a
    slow run. After the grace period the gap stepper stops at its next step instead, reporting the
    latest output time, where the last checkpoint is (`--resume` continues from there)."""
    from tegap import gap
    from tegap.results import Recorder

    class AskAfterFirstFrame(Recorder):
        def frame(self, frame):
            super().frame(frame)
            interrupt.request()  # right after the frame at t = 0: the next output is t_end

    monkeypatch.setenv(interrupt.GRACE_ENV, "0")
    raw = {
        "name": "stop",
        "solver": "gap",
        "material": MATERIAL,
        "gap": {"L": 1.0, "elements": 8},
        "drive": {"control": "rate", "value": 1.0},
        "initial": {"eps_e": 0.0, "T_m": 0.1},
        "time": {"t_end": 5.0, "rtol": 1e-6},
        "output": {"times": {"count": 2}},
    }
    try:
        with pytest.raises(interrupt.Interrupted) as stop:
            gap.solve(case_from_dict(raw), AskAfterFirstFrame())
    finally:
        interrupt.clear()
    assert stop.value.t == 0.0
    assert stop.value.stats["steps"] == 1


def test_the_stop_grace_comes_from_the_environment(monkeypatch, caplog):
    monkeypatch.setenv(interrupt.GRACE_ENV, "2.5")
    assert interrupt.grace_s() == 2.5
    for bad in ("soon", "-1", "nan"):
        monkeypatch.setenv(interrupt.GRACE_ENV, bad)
        caplog.clear()
        assert interrupt.grace_s() == interrupt.GRACE_S
        assert interrupt.grace_s() == interrupt.GRACE_S
        said = [r for r in caplog.records if interrupt.GRACE_ENV in r.getMessage()]
        assert len(said) == 1 and repr(bad) in said[0].getMessage()  # said once (QA 13b LOW-4)
