"""summary.json: strict JSON, numpy converted, non-finite → null with a note, contract shape."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tegap.io.summary import make_summary, read_summary, write_summary


def test_round_trip_with_numpy_and_nonfinite(tmp_path):
    p = tmp_path / "summary.json"
    s = make_summary(
        case="c",
        solver="uniform",
        status="ok",
        t_end=np.float64(5.0),
        final={"t": np.float64(5.0), "sigma": np.float32(0.5)},
        analysis={"moduli": {"G1": math.nan, "G2": np.inf}, "n": np.int64(3)},
        energy={"residual": 1e-9},
        stats={"steps": np.int32(10), "rhs_evals": 20, "jac_evals": 2, "wall_time_s": 0.1},
        version="0.1.0",
        arr=np.arange(3.0),
    )
    write_summary(p, s)
    text = p.read_text()
    json.loads(text)  # strict JSON (no NaN tokens)
    assert "NaN" not in text and "Infinity" not in text
    back = read_summary(p)
    assert back["analysis"]["moduli"] == {"G1": None, "G2": None}
    assert back["non_finite"] == {"analysis.moduli.G1": "nan", "analysis.moduli.G2": "inf"}
    assert back["stats"]["steps"] == 10 and isinstance(back["stats"]["steps"], int)
    assert back["final"]["sigma"] == 0.5
    assert back["arr"] == [0.0, 1.0, 2.0]
    assert back["tegap_version"] == "0.1.0"
    assert list(back)[:8] == [
        "case",
        "solver",
        "status",
        "t_end",
        "final",
        "analysis",
        "energy",
        "stats",
    ]


def test_failed_needs_reason():
    s = make_summary(case="c", solver="gap", status="failed", t_end=1.0, reason="diverged")
    assert s["reason"] == "diverged"
    assert set(s["stats"]) == {"steps", "rhs_evals", "jac_evals", "wall_time_s"}
    with pytest.raises(ValueError):
        make_summary(case="c", solver="gap", status="weird", t_end=1.0)


def test_finite_summary_has_no_note(tmp_path):
    p = tmp_path / "s.json"
    write_summary(p, {"a": 1.0})
    assert read_summary(p) == {"a": 1.0}


def test_a_run_that_failed_before_its_first_frame_still_has_energy_residual():
    """INTERFACE.md promises energy.residual: null when no budget exists yet (QA 10a: a failed
    consistent initial state wrote "energy": {})."""
    s = make_summary(case="c", solver="gap", status="failed", t_end=1.0, reason="no start")
    assert s["energy"] == {"residual": None}
    s = make_summary(
        case="c", solver="gap", status="ok", t_end=1.0, energy={"residual": 2e-9, "t": 1}
    )
    assert s["energy"] == {"residual": 2e-9, "t": 1}
