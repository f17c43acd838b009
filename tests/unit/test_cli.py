"""The command line as users meet it: exit codes, one-line messages, no tracebacks."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
import yaml

from .test_config import BASE


def _tegap(*args, cwd=None):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    env.pop("TEGAP_DEBUG", None)
    return subprocess.run(
        [sys.executable, "-m", "tegap", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=120,
    )


def _case(tmp_path, raw, name="c.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(raw))
    return p


def test_check_prints_resolved_case(tmp_path):
    r = _tegap("check", str(_case(tmp_path, BASE)))
    assert r.returncode == 0, r.stderr
    resolved = yaml.safe_load(r.stdout)
    assert resolved["material"]["meso"]["f"] == 1.0
    assert "solver chosen: uniform" in r.stdout


@pytest.mark.parametrize(
    ("override", "fragment"),
    [
        ("material.K=-3", "material.K: out of range"),
        ("material.relaxation.lamda1=1", "did you mean 'lambda1'"),
        ("time.t_end=abc", "time.t_end: must be a finite number"),
    ],
)
def test_bad_input_exits_2_with_key_path(tmp_path, override, fragment):
    out = tmp_path / "out"
    r = _tegap("run", str(_case(tmp_path, BASE)), "--set", override, "--out", str(out))
    assert r.returncode == 2
    assert fragment in r.stderr
    assert "Traceback" not in r.stderr + r.stdout
    assert not out.exists(), "nothing may be written for bad input"


def test_missing_file_and_yaml_error(tmp_path):
    r = _tegap("run", str(tmp_path / "nope.yaml"))
    assert r.returncode == 2 and "no such file" in r.stderr and "Traceback" not in r.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    r = _tegap("check", str(bad))
    assert r.returncode == 2 and "YAML syntax error at line" in r.stderr


def test_usage_error_exits_2():
    r = _tegap("frobnicate")
    assert r.returncode == 2 and "Traceback" not in r.stderr


def test_list_shows_shipped_cases(repo_root):
    r = _tegap("list", cwd=repo_root)
    assert r.returncode == 0
    lines = r.stdout.splitlines()
    assert any(line.startswith("uniform/") for line in lines)
    for line in r.stdout.splitlines():
        assert line.split()[0].endswith(".yaml")


def test_failing_gap_run_exits_3_and_keeps_outputs(tmp_path):
    from tests.verification.test_restart import CASE

    case = _case(tmp_path, CASE)
    out = tmp_path / "out"
    r = _tegap("run", str(case), "--out", str(out), "--set", "time.max_steps=3", "--quiet")
    assert r.returncode == 3, r.stderr
    assert "Traceback" not in r.stderr
    line = next(ln for ln in r.stderr.splitlines() if ln.startswith("tegap: run failed"))
    assert "at t = " in line and "y = " in line and "field " in line
    import json

    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["reason"] in line
    assert summary["failure"]["t"] is not None and summary["failure"]["field"]
    assert (out / "history.csv").read_text().startswith("t,")  # the t = 0 row was kept
    assert (out / "profiles.pvd").exists() and (out / "case.yaml").exists()
