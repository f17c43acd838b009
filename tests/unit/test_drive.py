"""Drive protocols and output times."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tegap.config import case_from_dict
from tegap.drive import DriveSignal, output_times, segments

from .test_config import BASE, _with


def _drive(drive: dict):
    return case_from_dict(_with(BASE, "drive", drive)).drive


def test_piecewise_holds_and_ramp():
    d = DriveSignal.from_config(
        _drive(
            {
                "initial_value": 0.1,
                "protocol": [
                    {"until": 1.0, "value": 0.5},
                    {"until": 3.0, "value": -0.5},
                    {"until": 5.0, "ramp_to": 1.5},
                ],
            }
        )
    )
    assert d.before == 0.1
    assert d.value(-1.0) == 0.1
    assert d.value(0.0) == 0.5 and d.value(0.999) == 0.5
    assert d.value(1.0) == -0.5  # right-continuous at the jump
    assert d.value(4.0) == pytest.approx(0.5)  # halfway along the ramp −0.5 → 1.5
    assert d.value(7.0) == 1.5  # holds after the last piece
    assert d.rate(4.0) == pytest.approx(1.0)
    assert d.breakpoints(10.0) == [1.0, 3.0, 5.0]
    assert d.breakpoints(2.0) == [1.0]


def test_constant_and_scale():
    d = DriveSignal.from_config(_drive({"value": 0.25}), scale=4.0)
    assert d.value(3.0) == 1.0 and d.before == 1.0 and d.breakpoints(10) == []


def test_oscillation_is_cosine():
    d = DriveSignal.from_config(
        _drive({"oscillation": {"amplitude": 2.0, "omega": 3.0, "mean": 1.0}})
    )
    t = np.linspace(0, 2, 7)
    np.testing.assert_allclose(d.value(t), 1.0 + 2.0 * np.cos(3.0 * t))
    assert d.rate(0.3) == pytest.approx(-6.0 * math.sin(0.9))


def test_output_times_include_ends_and_legs_split_at_breaks():
    case = case_from_dict(_with(BASE, "output.times", {"every": 3.0}))
    ts = output_times(case.output.times, 10.0)
    np.testing.assert_allclose(ts, [0, 3, 6, 9, 10])
    legs = segments(ts, [4.0])
    np.testing.assert_allclose(legs[0], [0, 3, 4])
    np.testing.assert_allclose(legs[1], [4, 6, 9, 10])
    log_case = case_from_dict(_with(BASE, "output.times", {"log": {"from": 0.01, "count": 4}}))
    np.testing.assert_allclose(output_times(log_case.output.times, 10.0), [0, 0.01, 0.1, 1, 10])
