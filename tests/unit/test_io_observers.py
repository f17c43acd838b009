"""OutputObserver: the output folder of INTERFACE.md, written as frames arrive."""

from __future__ import annotations

import numpy as np
import yaml

from tegap.config import case_from_dict
from tegap.errors import RunFailure
from tegap.io import OutputObserver, load_run, read_history, read_pvd, read_summary
from tegap.results import GAP_COLUMNS, UNIFORM_COLUMNS, VTU_FIELDS, Final, Frame, RunMeta

MATERIAL = {
    "K": 1.0,
    "eta": 0.02,
    "relaxation": {"law": "constant", "tau": 1.0},
    "meso": {"r_m": 1.0},
}


def uniform_case(**extra):
    return case_from_dict(
        {"name": "u1", "material": MATERIAL, "drive": {"value": 1.0}, "time": {"t_end": 2.0}}
        | extra
    )


def gap_case(vtu=True):
    return case_from_dict(
        {
            "name": "g1",
            "material": MATERIAL,
            "gap": {"L": 1.0, "elements": 4},
            "drive": {"value": 1.0},
            "time": {"t_end": 2.0},
            "output": {"vtu": vtu},
        }
    )


def uniform_frame(t):
    s = {"t": t, "gamma_dot": 1.0, "sigma": 1 - np.exp(-t), "eps_e": 0.5, "eps_d": 0.0}
    return Frame(t=t, scalars=s | {"T_m": t, "theta": t * t, "N1": 0.1})


def gap_frame(t, n=5):
    y = np.linspace(0, 1, n)
    s = dict.fromkeys(GAP_COLUMNS, 0.5) | {"t": t, "wall_stress": t}
    pd = {k: y * (1 + t) for k in VTU_FIELDS}
    cd = {"gamma_dot": np.full(n - 1, t)}
    return Frame(t=t, scalars=s, y_nodes=y, point_data=pd, cell_data=cd)


def test_uniform_run(tmp_path):
    case = uniform_case()
    obs = OutputObserver(tmp_path / "run", case, "0.1.0")
    obs.start(RunMeta(case, "uniform", UNIFORM_COLUMNS))
    assert (tmp_path / "run/case.yaml").exists()
    dumped = yaml.safe_load((tmp_path / "run/case.yaml").read_text())
    assert dumped["tegap_version"] == "0.1.0" and dumped["name"] == "u1"
    for t in (0.0, 1.0, 2.0):
        obs.frame(uniform_frame(t))
    obs.summary_extra["analysis"] = {"moduli": {"G1": 1.0}}
    final = {"t": 2.0, "sigma": 0.8, "gamma_dot": 1.0, "eps_e": 0.5, "eps_d": 0.0, "T_m": 2.0}
    obs.finish(
        Final(
            final=final,
            energy={"residual": 1e-10, "work_in": 3.0},
            stats={"steps": 5, "rhs_evals": 9, "jac_evals": 1, "wall_time_s": 0.01},
            extra={"note": "x"},
        )
    )
    h = read_history(tmp_path / "run/history.csv")
    assert list(h)[:6] == list(UNIFORM_COLUMNS)
    assert {"theta", "N1"} <= set(h)
    np.testing.assert_array_equal(h["t"], [0.0, 1.0, 2.0])
    s = read_summary(tmp_path / "run/summary.json")
    assert s["status"] == "ok" and s["case"] == "u1" and s["solver"] == "uniform"
    assert s["t_end"] == 2.0 and s["final"] == final
    assert s["energy"]["residual"] == 1e-10 and s["stats"]["steps"] == 5
    assert s["analysis"] == {"moduli": {"G1": 1.0}}
    assert s["note"] == "x" and s["tegap_version"] == "0.1.0" and "reason" not in s
    assert not list((tmp_path / "run").glob("*.vtu"))
    assert len(obs.frames) == 3 and obs.recorder.final is not None


def test_gap_run_writes_vtu_series(tmp_path):
    case = gap_case()
    obs = OutputObserver(tmp_path, case, "0.1.0")
    obs.start(RunMeta(case, "gap", GAP_COLUMNS))
    for t in (0.0, 0.5, 1.0):
        obs.frame(gap_frame(t))
    obs.finish(Final(final={"t": 1.0}, energy={"residual": 0.0}, stats={}))
    assert [t for t, _ in read_pvd(tmp_path / "profiles.pvd")] == [0.0, 0.5, 1.0]
    assert len(list(tmp_path.glob("profiles_*.vtu"))) == 3
    run = load_run(tmp_path)
    assert run.is_gap and len(run.frames) == 3 and run.name == "g1"
    np.testing.assert_allclose(run.frames[1].point_data["T_m"], np.linspace(0, 1, 5) * 1.5)
    assert run.frames[2].scalars["wall_stress"] == 1.0
    assert read_summary(tmp_path / "summary.json")["stats"]["steps"] is None


def test_vtu_off(tmp_path):
    case = gap_case(vtu=False)
    obs = OutputObserver(tmp_path, case)
    obs.start(RunMeta(case, "gap", GAP_COLUMNS))
    obs.frame(gap_frame(0.0))
    assert not (tmp_path / "profiles.pvd").exists()
    assert read_history(tmp_path / "history.csv")["t"].size == 1


def test_failed_run(tmp_path):
    case = gap_case()
    obs = OutputObserver(tmp_path, case, "0.1.0")
    obs.start(RunMeta(case, "gap", GAP_COLUMNS))
    assert read_history(tmp_path / "history.csv")["t"].size == 0  # header at start
    obs.frame(gap_frame(0.0))
    obs.frame(gap_frame(0.5))
    exc = RunFailure("step size underflow", t=0.7, y=0.25, field="T_m", kind="underflow")
    obs.fail(exc)
    s = read_summary(tmp_path / "summary.json")
    assert s["status"] == "failed"
    assert s["reason"] == "step size underflow, at t = 0.7, y = 0.25, field T_m"
    assert s["failure"]["kind"] == "underflow" and s["failure"]["y"] == 0.25
    assert s["final"]["t"] == 0.5 and s["t_reached"] == 0.5
    assert obs.recorder.failure is exc


def test_fail_before_start_still_writes(tmp_path):
    case = uniform_case()
    obs = OutputObserver(tmp_path / "r", case)
    obs.fail(ValueError("boom"))
    s = read_summary(tmp_path / "r/summary.json")
    assert s["status"] == "failed" and s["reason"] == "ValueError: boom"
    assert (tmp_path / "r/case.yaml").exists()


def test_resume_continues_history(tmp_path):
    case = gap_case()
    obs = OutputObserver(tmp_path, case)
    obs.start(RunMeta(case, "gap", GAP_COLUMNS))
    for t in (0.0, 0.5, 1.0):
        obs.frame(gap_frame(t))
    obs2 = OutputObserver(tmp_path, case, resume=True)
    obs2.start(RunMeta(case, "gap", GAP_COLUMNS))
    for t in (1.0, 1.5):
        obs2.frame(gap_frame(t))
    np.testing.assert_array_equal(read_history(tmp_path / "history.csv")["t"], [0.0, 0.5, 1.0, 1.5])
    assert [t for t, _ in read_pvd(tmp_path / "profiles.pvd")] == [0.0, 0.5, 1.0, 1.5]
