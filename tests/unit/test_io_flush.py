"""Throttled rewrites of history.csv and the .pvd (`tegap.io.atomic.FlushPolicy`): N outputs cost
O(N) instead of O(N²) (QA 8b: 20 000 outputs took 97 s of a 3 s run), and nothing is lost at the
end of a run, at a failure, or before a checkpoint. The clock is faked: no timing in tests."""

from __future__ import annotations

import pytest

import tegap.io.atomic as atomic
from tegap.io.history import HistoryWriter, read_history


class Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def clock(monkeypatch):
    c = Clock()
    monkeypatch.setattr(atomic.time, "monotonic", c)
    return c


def test_policy_eager_then_throttled(clock):
    p = atomic.FlushPolicy(eager=3, min_interval=0.5)
    assert [p.due() for _ in range(3)] == [True, True, True]
    p.flushed(clock.now)
    assert not p.due()  # no time has passed
    clock.now += 0.6
    assert p.due()
    # a slow rewrite stretches the interval to 4× its duration
    started = clock.now
    clock.now += 1.0
    p.flushed(started)
    clock.now += 2.0
    assert not p.due()
    clock.now += 2.1
    assert p.due()


def test_history_rows_reach_the_file_by_flush(tmp_path, clock):
    path = tmp_path / "history.csv"
    w = HistoryWriter(path, ("t", "x"))
    for k in range(150):
        w.append({"t": float(k), "x": 2.0 * k})
    on_disk = read_history(path)["t"]
    assert 100 <= on_disk.size < 150  # the first 100 at once, the rest waits for the clock
    w.flush()
    h = read_history(path)
    assert h["t"].size == 150 and h["x"][-1] == 298.0


def test_observer_finish_and_fail_flush(tmp_path, clock):
    from tegap.config import case_from_dict
    from tegap.io.observers import OutputObserver
    from tegap.results import Final, Frame, RunMeta

    raw = {
        "name": "flush",
        "material": {
            "K": 1.0,
            "eta": 0.1,
            "relaxation": {"law": "constant", "tau": 1.0},
            "meso": {"r_m": 1.0},
        },
        "drive": {"control": "rate", "value": 1.0},
        "time": {"t_end": 1.0},
    }
    case = case_from_dict(raw)
    for ending in ("finish", "fail"):
        out = tmp_path / ending
        obs = OutputObserver(out, case)
        obs.start(RunMeta(case, "uniform", ("t", "sigma")))
        for k in range(300):
            obs.frame(Frame(t=k / 300, scalars={"sigma": float(k)}))
        if ending == "finish":
            obs.finish(Final(final={"t": 1.0}, energy={}, stats={}, extra={}))
        else:
            obs.fail(RuntimeError("diverged"))
        assert read_history(out / "history.csv")["t"].size == 300
