"""Smoke test of the benchmark (scripts/bench.py, tegap.bench): JSON keys and peer accuracy, no timings."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np

from tegap.bench import limit, runner
from tegap.bench.cases import bench_case
from tegap.bench.peer import solve_peer

ROOT = Path(__file__).resolve().parents[2]


def _bench_module():
    spec = importlib.util.spec_from_file_location("bench_script", ROOT / "scripts" / "bench.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_peer_probe_agrees_with_tighter_peer():
    case = bench_case("transient", 40)
    loose = solve_peer(case, 1e-6, 1e-9)
    tight = solve_peer(case, 1e-9, 1e-12)
    for k in ("wall_stress", "T_m_wall"):
        assert abs(loose.probe[k] - tight.probe[k]) <= 1e-4 * abs(tight.probe[k])
    assert loose.steps > 0 and loose.newton_iters > 0 and loose.jac_evals > 0


def test_dgbsv_limit_runs():
    assert limit.time_dgbsv(200, 3, 3, repeats=2) > 0.0


def test_benchmark_json_keys_tiny(monkeypatch):
    monkeypatch.setattr(runner, "RTOL_LADDER", (1e-5, 1e-7))
    summary = runner.benchmark(
        sizes=(20, 40),
        problems=("transient",),
        orders=(1,),
        repeats=1,
        n_cal=20,
        ref_max_n=20,
        ref_rtol=1e-8,
        uniform=False,
        with_tegap=False,  # tegap at N = 20, 40 (h = 5ℓ) is under-resolved; see the tegap test below
    )
    text = json.dumps(_bench_module()._clean(summary))
    out = json.loads(text)
    for key in ("ratio_vs_peer", "ratio_vs_limit", "scaling_exponent", "rows"):
        assert key in out
    peer_rows = [r for r in out["rows"] if r["solver"] == "peer"]
    assert [r["N"] for r in peer_rows] == [20, 40]
    assert peer_rows[0]["probe_err"] <= 1e-4
    assert isinstance(_bench_module().format_table(summary), str)


def test_tegap_run_and_limit_row_when_gap_present():
    assert runner.gap_available()
    run = runner.run_tegap("transient", 100, 1, 1e-5)
    assert run.steps > 0 and run.newton > 0 and run.n_dof > 0 and run.band[0] > 0
    assert set(run.probe) == {"wall_stress", "T_m_wall"}
    # the limit is sized on the block tegap factors (v, θ, ε of 101 nodes / 100 elements)
    assert run.extra["newton_n"] == 3 * 100 + 2 < run.n_dof


def test_quick_bench_script_smoke(tmp_path):
    """`scripts/bench.py --quick` as CI runs it: completes, writes the JSON object with every row and
    ratio, and each solver met the probe-accuracy target where a reference was run. No timing is
    asserted (issue 6: the bench must not fail on noise)."""
    import subprocess
    import sys

    out = tmp_path / "bench.json"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "bench.py"), "--quick", "--save", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "ratio_vs_peer" in proc.stdout  # the printed table
    summary = json.loads(out.read_text())
    rows = summary["rows"]
    solvers = {(r["problem"], r["N"], r["order"], r["solver"]) for r in rows}
    for N in (100, 1000):
        assert ("transient", N, 1, "peer") in solvers
        for order in (1, 2):
            assert ("transient", N, order, "tegap") in solvers
            assert ("transient", N, order, "limit") in solvers
            assert f"transient/N{N}/P{order}" in summary["ratio_vs_peer"]
            assert f"transient/N{N}/P{order}" in summary["ratio_vs_limit"]
    for r in rows:
        if r["probe_err"] is not None:
            assert r["probe_err"] <= summary["target_rel_probe_err"], r
        if r["solver"] == "tegap":
            assert r["newton"] > 0 and r["jac_evals"] > 0 and r["steps"] > 0
    assert summary["uniform"]["max_rel_sigma_diff"] < 1e-5


def test_timed_repeats_within_the_budget():
    """`timed` always makes one call, more only while they fit in the budget; the median is of the
    calls made (counts, not times: the walls are fed in)."""
    from types import SimpleNamespace

    from tegap.bench.runner import timed

    def feed(walls):
        it = iter(walls)
        return lambda: SimpleNamespace(wall_time_s=next(it))

    assert timed(feed([10.0, 30.0, 20.0]), 3, budget_s=90.0)[::2] == (20.0, 3)
    assert timed(feed([50.0, 1.0]), 3, budget_s=90.0)[::2] == (50.0, 1)  # 50 + 50 > 90
    assert timed(feed([40.0, 45.0, 1.0]), 3, budget_s=90.0)[::2] == (42.5, 2)  # 85 + 45 > 90
    assert timed(feed([1.0]), 0, budget_s=90.0)[::2] == (1.0, 1)


def test_ida_floor_solves_its_diagonal_dae():
    """scripts/ida_floor.py: IDA with tegap's options on ẏ = −k y, checked against exp(−k t)."""
    spec = importlib.util.spec_from_file_location("ida_floor", ROOT / "scripts" / "ida_floor.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.ida_run(50, rtol=1e-8, atol=1e-12, t_end=2.0)
    k = np.geomspace(1e-2, 1.0, 50)
    assert np.allclose(out["y"], np.exp(-2.0 * k), rtol=1e-5, atol=0)  # 1.7e-6 measured
    assert out["steps"] > 0 and out["newton"] >= out["steps"]
