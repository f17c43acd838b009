"""Sweeps give the same sweep.csv serially, in local processes and on a Dask LocalCluster; a failing
point is recorded without stopping the others; --resume computes only the missing points."""

from __future__ import annotations

import copy
import csv
import os

import pytest

from tegap.config import case_from_dict
from tegap.sweep import parse_param, run_sweep, sweep_points

RAW = {
    "name": "sweep-polymer",
    "material": {
        "K": 1.0,
        "eta": 0.01,
        "relaxation": {"law": "constant", "tau": 1.0},
        "meso": {"r_m": 1.0},
    },
    "drive": {"control": "rate", "value": 0.1},
    "time": {"t_end": 2.0},
    "output": {"times": {"count": 4}, "plots": False},
    "sweep": {"drive.value": [0.1, 0.2, 0.4], "material.relaxation.tau": [0.5, 1.0]},
}


def _points(raw=RAW, params=()):
    case = case_from_dict(raw)
    return sweep_points(case, raw, (), params)


def _read(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_points_product_and_zip():
    pts = _points()
    assert len(pts) == 6
    assert pts[1].values == (("drive.value", 0.1), ("material.relaxation.tau", 1.0))
    raw = copy.deepcopy(RAW)
    raw["sweep"]["zip"] = True
    raw["sweep"]["material.relaxation.tau"] = [0.5, 1.0, 2.0]
    zipped = _points(raw)
    assert [p.values[1][1] for p in zipped] == [0.5, 1.0, 2.0]
    assert parse_param("gap.L=1,2.5") == ("gap.L", (1, 2.5))


def test_serial_processes_and_dask_agree(tmp_path):
    pytest.importorskip("distributed")
    pts = _points()
    serial = run_sweep(pts, tmp_path / "serial", workers=1, quiet=True, plots=False)
    procs = run_sweep(pts, tmp_path / "procs", workers=2, quiet=True, plots=False)
    dask = run_sweep(pts, tmp_path / "dask", workers=2, scheduler="local", quiet=True, plots=False)
    assert serial.all_ok and procs.all_ok and dask.all_ok
    a = (tmp_path / "serial" / "sweep.csv").read_text()
    assert a == (tmp_path / "procs" / "sweep.csv").read_text()
    assert a == (tmp_path / "dask" / "sweep.csv").read_text()
    rows = _read(tmp_path / "serial" / "sweep.csv")
    assert len(rows) == 6
    # each point's own summary: stress after 2 s of a polymer start-up from rest, Eq. (13)
    import math

    for r in rows:
        gd, tau = float(r["drive.value"]), float(r["material.relaxation.tau"])
        eps = gd * tau * (1 - math.exp(-2.0 / tau))
        assert float(r["final.eps_e"]) == pytest.approx(eps, rel=1e-6)


def test_failing_point_is_recorded_and_others_finish(tmp_path):
    raw = copy.deepcopy(RAW)
    raw["sweep"] = {"time.max_steps": [100000, 1, 100000]}
    pts = _points(raw)
    res = run_sweep(pts, tmp_path, workers=1, quiet=True, plots=False)
    status = [r["status"] for r in res.rows]
    assert status == ["ok", "failed", "ok"]
    rows = _read(tmp_path / "sweep.csv")
    assert rows[1]["status"] == "failed" and rows[1]["reason"]
    assert (tmp_path / "point_002" / "summary.json").exists()


def test_resume_computes_only_missing_points(tmp_path):
    pts = _points()
    run_sweep(pts, tmp_path, workers=1, quiet=True, plots=False)
    before = (tmp_path / "sweep.csv").read_text()
    stamps = {p.folder: os.stat(tmp_path / p.folder / "summary.json").st_mtime_ns for p in pts}
    # an interrupted sweep: point 3 never finished
    (tmp_path / "point_003" / "summary.json").unlink()
    run_sweep(pts, tmp_path, workers=1, resume=True, quiet=True, plots=False)
    for p in pts:
        now = os.stat(tmp_path / p.folder / "summary.json").st_mtime_ns
        if p.folder != "point_003":
            assert now == stamps[p.folder], f"{p.folder} was recomputed"
    assert (tmp_path / "point_003" / "summary.json").exists()
    assert (tmp_path / "sweep.csv").read_text() == before


def test_swept_parameters_read_back_from_a_real_sweep_csv(tmp_path):
    """Every result section sweep.csv carries (theta_min.* since the sixth session) is a result, not
    a swept key: the sweep figures took theta_min.t/value/y for swept parameters and drew each point
    as its own curve with a legend of them (QA 6's constrained-layout warning)."""
    from tegap.plots.sweep import read_sweep, swept_params

    raw = {
        "name": "sweep-gap",
        "solver": "gap",
        "material": {
            "K": 1.0,
            "eta": 0.05,
            "relaxation": {"law": "constant", "tau": 1.0},
            "meso": {"r_m": 1.0, "D": 1.0},
        },
        "gap": {"L": 1.0, "elements": 8},
        "drive": {"control": "rate", "value": 0.1},
        "time": {"t_end": 0.5},
        "output": {"times": {"count": 2}, "vtu": False, "plots": False},
        "sweep": {"drive.value": [0.1, 0.2], "gap.elements": [8, 10], "zip": True},
    }
    res = run_sweep(_points(raw), tmp_path, workers=1, quiet=True, plots=True)
    assert res.all_ok
    header, rows = read_sweep(tmp_path / "sweep.csv")
    assert any(c.startswith("theta_min.") for c in header)
    assert swept_params(header) == ["drive.value", "gap.elements"]
    assert (tmp_path / "figures" / "sweep_final.png").exists()


def test_resume_of_another_case_is_refused_before_anything_runs(tmp_path):
    """QA 17 F3: a --resume with other --set values (or a value list that moved the points) made each
    mismatched point a 'failed' row, exited 3 and overwrote the good sweep.csv; `run --resume` refuses
    the same thing as bad input."""
    import copy

    from tegap.errors import CaseError

    small = copy.deepcopy(RAW)
    small["sweep"] = {"drive.value": [0.1, 0.4]}
    run_sweep(_points(small), tmp_path, workers=1, quiet=True, plots=False)
    before = (tmp_path / "sweep.csv").read_text()
    (tmp_path / "point_001" / "summary.json").unlink()  # interrupted: point 1 left to run
    other = copy.deepcopy(small)
    other["material"]["eta"] = 0.02
    with pytest.raises(
        CaseError, match=r"point_000/ holds a run of a different case.*material\.eta"
    ):
        run_sweep(_points(other), tmp_path, workers=1, resume=True, quiet=True, plots=False)
    moved = copy.deepcopy(small)
    moved["sweep"] = {"drive.value": [0.1, 0.2, 0.4]}  # point_001 was 0.4, is now 0.2
    with pytest.raises(CaseError, match=r"point_001/ holds a run of a different case"):
        run_sweep(_points(moved), tmp_path, workers=1, resume=True, quiet=True, plots=False)
    assert (tmp_path / "sweep.csv").read_text() == before
    assert not (tmp_path / "point_001" / "summary.json").exists()
    longer = copy.deepcopy(small)
    longer["sweep"] = {"drive.value": [0.1, 0.4, 0.8]}  # a value added at the end: runs
    res = run_sweep(_points(longer), tmp_path, workers=1, resume=True, quiet=True, plots=False)
    assert [r["status"] for r in res.rows] == ["ok", "ok", "ok"]


def test_a_cancelled_future_of_a_finished_point_keeps_its_result(tmp_path, monkeypatch):
    """QA 17 F5: a Dask sweep stopped by SIGTERM cancels its futures; a point that had written its ok
    summary was listed 'failed … cancelled' in sweep.csv. Emulated: every point runs, then its future
    reports a cancellation."""
    import concurrent.futures as cf

    from tegap import sweep

    def submit(fn, *args):
        fn(*args)
        fut = cf.Future()
        fut.set_exception(cf.CancelledError("cancelled for reason: unknown"))
        return fut

    monkeypatch.setattr(sweep, "_executor", lambda *a, **k: (submit, lambda: None, "local"))
    pts = _points()[:2]
    res = run_sweep(pts, tmp_path, workers=2, quiet=True, plots=False)
    assert [r["status"] for r in res.rows] == ["ok", "ok"]
    assert [r["status"] for r in _read(tmp_path / "sweep.csv")] == ["ok", "ok"]


@pytest.mark.parametrize("text", ["drive.value=1,", "drive.value=1,,2", "drive.value=,1"])
def test_param_with_an_empty_value_is_refused(text):
    """`--param drive.value=1,` ran one point (the empty value dropped silently)."""
    from tegap.errors import CaseError
    from tegap.sweep import parse_param

    with pytest.raises(CaseError, match="empty value"):
        parse_param(text)
    assert parse_param("drive.value=1, 2") == ("drive.value", (1, 2))


def test_param_values_may_be_lists_and_mappings():
    """QA 17 F2: the values were split at every comma, so a list or a protocol item was an internal
    error (ParserError, exit 1); a value YAML cannot read is bad input naming the key."""
    from tegap.errors import CaseError
    from tegap.sweep import parse_param

    assert parse_param("output.times.list=[0, 1],[0, 2, 4]") == (
        "output.times.list",
        ([0, 1], [0, 2, 4]),
    )
    key, items = parse_param("drive.protocol[0]={until: 5.0, value: 1.0},{until: 5.0, value: 2}")
    assert key == "drive.protocol[0]" and [g["value"] for g in items] == [1.0, 2]
    assert parse_param("name='a,b',c") == ("name", ("a,b", "c"))
    with pytest.raises(CaseError, match=r"--param material\.eta: cannot parse the value"):
        parse_param("material.eta=[0.02, 0.03")


def test_a_key_given_twice_to_param_is_refused():
    """QA 17 F4: `--param material.eta=0.02,0.04 --param material.eta=0.03` ran 2 points, both at 0.03."""
    from tegap.errors import CaseError

    with pytest.raises(CaseError, match=r"--param material\.eta: --param gives this key more"):
        _points(params=["material.eta=0.02,0.04", "material.eta=0.03"])


def test_points_land_in_the_out_dir_whatever_the_workers_working_directory(tmp_path, monkeypatch):
    """A Dask worker started elsewhere (`dask worker tcp://…` run from another directory) wrote the
    point folders under its own cwd when the out dir was relative; sweep.csv stayed where the user
    asked. Emulated: every point runs with the working directory changed."""
    import concurrent.futures as cf

    from tegap import sweep

    monkeypatch.chdir(tmp_path)
    elsewhere = tmp_path / "worker-cwd"
    elsewhere.mkdir()

    def executor(workers, scheduler, quiet=False):
        def submit(fn, *args):
            fut: cf.Future = cf.Future()
            here = os.getcwd()
            os.chdir(elsewhere)
            try:
                fut.set_result(fn(*args))
            finally:
                os.chdir(here)
            return fut

        return submit, lambda: None, "processes"

    monkeypatch.setattr(sweep, "_executor", executor)
    res = run_sweep(_points()[:2], "out", workers=2, quiet=True, plots=False)
    assert res.all_ok
    for k in range(2):
        assert (tmp_path / "out" / f"point_{k:03d}" / "summary.json").exists()
    assert not (elsewhere / "out").exists()
