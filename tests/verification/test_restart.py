"""A gap run killed mid-way (SIGINT, then SIGTERM) resumes with `--resume` to the same final state as an
uninterrupted run, and no partially written output file is ever visible while it runs."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pytest
import yaml

CASE = {
    "name": "restart-band",
    "material": {
        "K": 1.0,
        "eta": 0.02,
        "relaxation": {"law": "hybrid", "lambda1": 10.0, "T0": 0.05},
        "meso": {"r_m": 1.0, "D": 1.0},
    },
    "gap": {"L": 100.0, "elements": 50},
    "drive": {"control": "rate", "value": 40.0},
    "initial": {"T_m": {"type": "tanh", "y0": 95.0, "left": 0.0, "right": 0.8, "width": 2.0}},
    "time": {"t_end": 120.0, "rtol": 1.0e-6, "atol": 1.0e-9},
    "output": {"times": {"count": 40}, "plots": False},
}
RTOL = CASE["time"]["rtol"]


def _start(case_path: Path, out: Path, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.Popen(
        [sys.executable, "-m", "tegap", "run", str(case_path), "--out", str(out), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def _rows(path: Path) -> list[dict]:
    with open(path) as fh:
        return list(csv.DictReader(fh))


def _check_visible_files(out: Path) -> None:
    """Every visible output parses completely (atomic writes)."""
    for name in os.listdir(out):
        p = out / name
        if name.startswith("."):
            continue  # temporary names of files being written
        if name == "summary.json":
            json.loads(p.read_text())
        elif name == "history.csv":
            lines = p.read_text().splitlines()
            head = lines[0].split(",")
            assert all(len(line.split(",")) == len(head) for line in lines[1:]), name
        elif name == "profiles.pvd":
            root = ET.fromstring(p.read_text())
            for ds in root.iter("DataSet"):
                mesh = meshio.read(out / ds.get("file"))
                assert len(mesh.points) == 51
        elif name.endswith(".vtu"):
            meshio.read(p)
        elif name == "case.yaml":
            yaml.safe_load(p.read_text())


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("ref")
    case = d / "case.yaml"
    case.write_text(yaml.safe_dump(CASE))
    r = subprocess.run(
        [sys.executable, "-m", "tegap", "run", str(case), "--out", str(d / "out"), "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    return d / "out"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_run_resumes_to_same_state(tmp_path, reference, sig):
    case = tmp_path / "case.yaml"
    case.write_text(yaml.safe_dump(CASE))
    out = tmp_path / "out"
    proc = _start(case, out)
    deadline = time.time() + 240
    seen_rows = 0
    while time.time() < deadline and proc.poll() is None:
        if out.exists():
            _check_visible_files(out)
            if (out / "history.csv").exists():
                seen_rows = len(_rows(out / "history.csv"))
            if seen_rows >= 10 and (out / "checkpoint.npz").exists():
                break
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "interrupted" in summary["reason"]
    cut = len(_rows(out / "history.csv"))
    assert 10 <= cut < 41
    _check_visible_files(out)

    resumed = _start(case, out, "--resume", "--quiet")
    _, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    summary = json.loads((out / "summary.json").read_text())
    ref = json.loads((reference / "summary.json").read_text())
    assert summary["status"] == "ok"
    rows, ref_rows = _rows(out / "history.csv"), _rows(reference / "history.csv")
    assert [float(r["t"]) for r in rows] == [float(r["t"]) for r in ref_rows]
    for col in ("wall_stress", "T_m_mean", "eps_e_mean"):
        a = np.array([float(r[col]) for r in rows])
        b = np.array([float(r[col]) for r in ref_rows])
        np.testing.assert_allclose(a, b, rtol=100 * RTOL, atol=100 * RTOL * np.max(np.abs(b)))
    assert summary["final"]["wall_stress"] == pytest.approx(ref["final"]["wall_stress"], rel=1e-5)
    # the counts and θ's lowest value cover the whole run, not the resumed part only (QA round 5: a
    # resumed P2 run reported 331 of 2350 steps and θ_min of its second half)
    assert summary["stats"]["steps"] >= 0.9 * ref["stats"]["steps"]
    # … and so do the Newton counters (QA 17 F6: residual_calls, factorizations, jtimes, linear_iters
    # covered the resumed part only)
    for key in ("residual_calls", "factorizations", "linear_iters", "jtimes"):
        assert summary["stats"][key] >= 0.8 * ref["stats"][key], key
    assert summary["theta_min"]["value"] == pytest.approx(
        ref["theta_min"]["value"], rel=1e-3, abs=1e-12
    )
    pvd = ET.fromstring((out / "profiles.pvd").read_text())
    assert len(list(pvd.iter("DataSet"))) == 41


def test_resume_refuses_another_case(tmp_path, reference):
    import shutil

    out = tmp_path / "out"
    shutil.copytree(reference, out)
    case = tmp_path / "case.yaml"
    case.write_text(yaml.safe_dump(CASE))
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "tegap",
            "run",
            str(case),
            "--out",
            str(out),
            "--resume",
            "--set",
            "material.eta=0.03",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "different case" in r.stderr
    assert "it differs in material.eta: 0.02 → 0.03" in r.stderr  # (QA 11c: no key was named)


def test_resume_refuses_a_checkpoint_with_another_layout(tmp_path, reference):
    """A state of the right length but another unknown layout (e.g. written by an older tegap, whose
    energy accumulators sat inside the element blocks) is refused, not read as garbage."""
    import shutil

    import numpy as np

    from tegap.io.checkpoint import read_checkpoint, write_checkpoint

    out = tmp_path / "out"
    shutil.copytree(reference, out)
    summary = json.loads((out / "summary.json").read_text())
    summary["status"] = "failed"  # as an interrupted run leaves it (a finished one is not resumed)
    (out / "summary.json").write_text(json.dumps(summary))
    ck = read_checkpoint(out / "checkpoint.npz")
    assert len(ck.meta["layout"]) == 16  # the solver records it
    meta = {k: v for k, v in ck.meta.items() if k != "layout"}  # as an older version wrote it
    write_checkpoint(out / "checkpoint.npz", ck.t, np.roll(ck.y, 1), ck.yp, meta)
    case = tmp_path / "case.yaml"
    case.write_text(yaml.safe_dump(CASE))
    r = subprocess.run(
        [sys.executable, "-m", "tegap", "run", str(case), "--out", str(out), "--resume"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "laid out differently" in r.stderr, r.stderr[-500:]
