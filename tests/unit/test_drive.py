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


def test_output_times_have_no_round_off_twin_of_t_end():
    """every = 0.1745 to t_end = 1.745: 10·0.1745 = 1.7449999999999999 and t_end made two rows 2e-16
    apart (QA 10b); one row at exactly t_end now, and evenly spaced ones are kept."""
    case = case_from_dict(_with(BASE, "output.times", {"every": 0.1745}))
    ts = output_times(case.output.times, 1.745)
    assert len(ts) == 11 and ts[-1] == 1.745
    assert np.min(np.diff(ts)) > 0.17


def _reference_value(segs, before, t):
    """The protocol read directly from its segments (independent of DriveSignal's tables)."""
    if t < 0:
        return before
    t0, prev = 0.0, before
    for until, kind, x in segs:
        end = x
        if t0 <= t < until:
            return prev + (end - prev) * (t - t0) / (until - t0) if kind == "ramp" else end
        prev, t0 = end, until
    return prev


def test_long_protocols_match_a_direct_reading_scalar_and_vectorised(rng):
    """value/rate bisect the pieces (a scan over all pieces per call made 1000-segment protocols
    quadratic: > 2 min, QA 7b); every time of a random 300-piece protocol of holds and ramps, at
    the breakpoints, inside, before 0 and after the end, matches the segments read directly."""
    untils = np.cumsum(rng.uniform(0.1, 1.0, 300))
    segs, protocol = [], []
    for u in untils:
        x = float(rng.normal())
        if rng.random() < 0.4:
            segs.append((float(u), "ramp", x))
            protocol.append({"until": float(u), "ramp_to": x})
        else:
            segs.append((float(u), "hold", x))
            protocol.append({"until": float(u), "value": x})
    d = DriveSignal.from_config(_drive({"initial_value": 0.3, "protocol": protocol}))
    ts = np.concatenate(
        [[-1.0, 0.0, untils[-1] + 5.0], untils, untils - 1e-9, rng.uniform(0, untils[-1], 500)]
    )
    expect = np.array([_reference_value(segs, 0.3, t) for t in ts])
    assert np.allclose([d.value(float(t)) for t in ts], expect, rtol=1e-12, atol=1e-12)
    assert np.allclose(d.value(ts), expect, rtol=1e-12, atol=1e-12)
    h = 1e-7
    inside = rng.uniform(0, untils[-1], 200)
    for t in inside:
        i = int(np.searchsorted(untils, t, side="right"))
        lo = 0.0 if i == 0 else untils[i - 1]
        if t - lo > h and untils[i] - t > h:  # away from the breakpoints: a central difference
            fd = (_reference_value(segs, 0.3, t + h) - _reference_value(segs, 0.3, t - h)) / (2 * h)
            assert d.rate(float(t)) == pytest.approx(fd, rel=1e-5, abs=1e-6)


def test_output_times_within_round_off_of_a_jump_are_the_jump():
    """12·0.3415 = 4.098000000000001 next to a protocol jump at 4.098 (QA 10c): the gap's IDA leg
    then started 1 ulp before its first target and failed with an internal error (KeyError: -60),
    and the uniform core wrote two rows. Snapped onto the jump, one row, the state after it."""
    from tegap.drive import snap_to_breaks

    ts = snap_to_breaks(np.array([0.0, 1.0, 4.098000000000001, 5.0]), [4.098])
    np.testing.assert_array_equal(ts, [0.0, 1.0, 4.098, 5.0])
    legs = segments(ts, [4.098])
    assert [float(leg[0]) for leg in legs] == [0.0, 4.098]
    assert all(np.all(np.diff(leg) > 1e-9) for leg in legs)
