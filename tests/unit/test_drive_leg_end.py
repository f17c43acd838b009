"""`DriveSignal.until`: an integrator leg sees the left limit of the drive at its end, and a uniform
run that ends exactly at a protocol boundary reports the state of the leg it integrated."""

from __future__ import annotations

import numpy as np
import pytest

from tegap import uniform
from tegap.config import case_from_dict
from tegap.config.schema import Drive, Segment
from tegap.drive import DriveSignal
from tegap.results import Recorder


def _signal() -> DriveSignal:
    drive = Drive(
        control="rate",
        protocol=(
            Segment(until=1.0, value=2.0),
            Segment(until=3.0, ramp_to=6.0),
            Segment(until=4.0, value=-1.0),
        ),
    )
    return DriveSignal.from_config(drive)


def test_value_is_right_continuous_and_until_gives_the_left_limit():
    sig = _signal()
    assert sig.value(1.0) == 2.0  # start of the ramp (right-continuous)
    assert sig.value(3.0) == -1.0  # the hold after the ramp
    assert sig.until(1.0).value(1.0) == 2.0
    assert sig.until(3.0).value(3.0) == pytest.approx(6.0)  # the ramp's end value
    assert sig.until(3.0).rate(3.0) == pytest.approx(2.0)  # the ramp's slope, not the hold's 0
    assert sig.rate(3.0) == 0.0
    assert sig.until(4.0).value(4.0) == -1.0
    # inside the leg nothing changes
    for t in (0.0, 0.5, 1.0, 2.0, 2.999):
        assert sig.until(3.0).value(t) == sig.value(t)
        assert sig.until(3.0).rate(t) == sig.rate(t)
    # the vectorised path agrees with the scalar one
    ts = np.array([0.5, 1.0, 2.0, 3.0, 3.5])
    np.testing.assert_array_equal(sig.until(3.0).value(ts), [2.0, 2.0, 4.0, 6.0, 6.0])


def _raw(control: str) -> dict:
    return {
        "name": "leg-end",
        "solver": "uniform",
        "material": {
            "K": 1.0,
            "eta": 0.1,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 3.0},
            "meso": {"r_m": 2.0},
        },
        "drive": {
            "control": control,
            "protocol": [{"until": 1.0, "value": 0.5}, {"until": 2.0, "value": -0.3}],
        },
        "initial": {"eps_e": 0.0, "T_m": 0.1},
        "time": {"t_end": 1.0, "rtol": 1e-8},
        "output": {"times": {"every": 0.5}},
    }


@pytest.mark.parametrize("control", ["rate", "stress"])
def test_run_ending_at_a_protocol_boundary_reports_the_pre_jump_drive(control):
    """t_end = 1 is where the protocol jumps 0.5 → −0.3: the run never integrated past it, so its last
    frame and final state carry the drive 0.5 (before, they reported γ̇ = −0.3 or σ = −0.3 next to a
    state integrated with 0.5)."""
    rec = Recorder()
    fin = uniform.solve(case_from_dict(_raw(control)), rec)
    last = rec.frames[-1].scalars
    assert last["t"] == 1.0
    key = "gamma_dot" if control == "rate" else "sigma"
    assert last[key] == 0.5
    assert fin.final[key] == 0.5
    # the reported σ is the state's: σ^e + ηγ̇
    assert last["sigma"] == pytest.approx(last["sigma_e"] + 0.1 * last["gamma_dot"], rel=1e-12)


@pytest.mark.parametrize("control", ["rate", "stress"])
def test_gap_residual_never_sees_the_next_legs_drive(control, monkeypatch):
    """Every residual IDA evaluates up to the jump at t = 1 uses the drive 0.5, after it −0.3: IDA
    steps to tstop = 1 exactly, and before `DriveSignal.until` its last step there saw −0.3 (the
    error test then cut that step: 475 → 404 steps on a four-leg rate protocol)."""
    from tegap import gap
    from tegap.gap.residual import Residual

    seen: list[tuple[float, float]] = []
    original = Residual.evaluate

    def spy(self, t, y, yp, *args, **kwargs):
        drive = getattr(self, "drive", self.P.drive)  # (before: the problem's right-continuous one)
        seen.append((float(t), float(drive.value(t))))
        return original(self, t, y, yp, *args, **kwargs)

    monkeypatch.setattr(Residual, "evaluate", spy)
    raw = _raw(control)
    raw.update(solver="gap", gap={"L": 1.0, "elements": 8})
    raw["time"] = {"t_end": 1.5, "rtol": 1e-6}
    value = 0.5  # with a gap section the rate drive is V itself
    gap.solve(case_from_dict(raw), Recorder())
    at_jump = [d for t, d in seen if t == 1.0]
    before = [d for t, d in seen if t < 1.0]
    after = [d for t, d in seen if t > 1.0]
    assert before and after and at_jump
    assert set(before) == {value}
    assert set(after) == {-0.3}
    # at t = 1 itself: the last step of the first leg (0.5) and the frame / start of the next (−0.3)
    assert value in at_jump
