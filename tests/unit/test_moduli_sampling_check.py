"""`check` and a run refuse an `analysis.moduli` whose lock-in window holds too few output times, and
note a sparse one (QA 14a MED-1: 6 output times over 4 periods ran, then left `need at least 4
samples in the lock-in window` in summary.json)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tegap.analysis._common import AnalysisError
from tegap.analysis.moduli import moduli_from_rate
from tegap.config import case_from_dict
from tegap.config.solver_rules import case_notes, moduli_window_samples
from tegap.drive import output_times
from tegap.errors import CaseError


def _raw(times: dict, periods: float | None = None) -> dict:
    analysis = {"moduli": {} if periods is None else {"periods": periods}}
    return {
        "name": "an2",
        "material": {
            "K": 1.0,
            "eta": 0.02,
            "relaxation": {"law": "constant", "tau": 1.0},
            "meso": {"r_m": 1.0},
        },
        "drive": {"control": "rate", "oscillation": {"amplitude": 0.1, "omega": 1.0, "periods": 4}},
        "output": {"times": times},
        "analysis": analysis,
    }


def test_too_few_output_times_in_the_window_is_bad_input():
    """QA 14a's case: count 6 over 4 periods puts 3 output times in the last 2 periods."""
    with pytest.raises(CaseError) as exc:
        case_from_dict(_raw({"count": 6}))
    err = exc.value
    assert err.path == "output.times"
    assert "only 3 fall there" in str(err) and "at least 4" in str(err)
    with pytest.raises(CaseError, match="same two phases"):  # every half period: 0 and π only
        case_from_dict(_raw({"count": 8}))


def test_sparse_sampling_is_noted_and_dense_is_not():
    sparse = case_notes(case_from_dict(_raw({"count": 20})))  # 5 per period
    assert any("5 output times per period" in n and "alias" in n for n in sparse)
    dense = case_notes(case_from_dict(_raw({"count": 200})))
    assert not any("analysis.moduli" in n for n in dense)


@pytest.mark.parametrize(
    "times, periods",
    [({"count": k}, None) for k in range(4, 12)]
    + [({"every": 1.7}, None), ({"every": 2.2}, 3.0), ({"list": [0.0, 20.0, 22.0, 23.0]}, 1.0)]
    + [({"log": {"from": 0.01, "count": 9}}, 2.0), ({"count": 9}, 0.6)],
)
def test_the_check_counts_the_samples_the_analysis_takes(times, periods):
    """The check's rule is the analysis's own boundary: on the output times a case asks for, the
    first-harmonic projection of `moduli_from_rate` (a linear-viscoelastic response) works exactly
    when the check lets the case through."""
    raw = _raw(times, periods)
    omega, t_end = 1.0, 4 * 2.0 * math.pi
    plain = {k: v for k, v in raw.items() if k != "analysis"}  # the same output times, unchecked
    t = output_times(case_from_dict(plain).output.times, t_end)
    rate = 0.1 * np.cos(omega * t)
    stress = 0.5 * rate + 0.3 * 0.1 * np.sin(omega * t)
    try:
        res = moduli_from_rate(t, rate, stress, omega, periods=2.0 if periods is None else periods)
        analysis_ok = res["G1"] is not None
    except AnalysisError:
        analysis_ok = False
    try:
        case = case_from_dict(raw)
        check_ok = True
    except CaseError as exc:
        assert exc.path == "output.times"
        check_ok = False
    assert check_ok == analysis_ok, (times, periods)
    if check_ok:
        inside, used, per_period, resolved = moduli_window_samples(case)
        assert inside >= 4 and resolved and per_period == pytest.approx(inside / used)
