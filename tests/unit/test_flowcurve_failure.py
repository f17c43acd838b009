"""A transient flow curve's failure reports the elapsed time and the rate of its dwell."""

from __future__ import annotations

import pytest

from tegap.config import case_from_dict
from tegap.errors import RunFailure
from tegap.results import Recorder
from tegap.uniform import flowcurve


def test_a_failure_in_the_second_dwell_reports_the_elapsed_time(monkeypatch):
    """Each dwell integrates from its own t = 0, and a failure in one carried that local time: QA 10b's
    summary said failure.t = 2.30 beside t_reached = 10.0. A failure 0.3 into the second dwell of 5
    now reads t = 5.3 and names γ̇ = 1."""
    raw = {
        "name": "fc",
        "material": {
            "K": 2.0,
            "eta": 0.01,
            "relaxation": {"law": "constant", "tau": 1.0},
            "meso": {"r_m": 1.0},
        },
        "drive": {"control": "rate", "value": 1.0},
        "time": {"t_end": 1.0},
        "flow_curve": {"method": "transient", "rates": {"list": [0.1, 1.0]}, "dwell": 5.0},
    }
    real = flowcurve.integrate_leg
    calls = {"n": 0}

    def leg(*args, **kw):
        calls["n"] += 1
        if calls["n"] == 2:
            raise RunFailure("CVODE: too much work", t=0.3, kind="too_many_steps")
        return real(*args, **kw)

    monkeypatch.setattr(flowcurve, "integrate_leg", leg)
    with pytest.raises(RunFailure) as err:
        flowcurve.flow_curve(case_from_dict(raw), Recorder())
    assert err.value.t == pytest.approx(5.3)
    assert "γ̇ = 1 from t = 5" in str(err.value) and "at t = 5.3" in str(err.value)
