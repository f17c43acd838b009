"""What a user meets at the edges of the contract (found by black-box QA): the meaning of drive.value
under `solver: auto`, --resume of a finished run, ranges the schema alone cannot see, and a failed or
repeated run's outputs."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest

from tegap.config import case_from_dict
from tegap.errors import CaseError
from tegap.run import choose_solver, run_case

from .test_cli import _case, _tegap
from .test_config import BASE, GAP

# constant τ, small strain: ε(t) = γ̇τ(1 − e^{−t/τ}), σ = Kε + ηγ̇ (Eq. (3a), (1))
K, ETA, TAU, L, V = 2.0, 0.1, 0.5, 5.0, 1.5
LINEAR = {
    "name": "linear",
    "material": {
        "K": K,
        "eta": ETA,
        "corotational": False,
        "relaxation": {"law": "constant", "tau": TAU},
        "meso": {"r_m": 1.0},
    },
    "gap": {"L": L, "elements": 8},
    "drive": {"control": "rate", "value": V},
    "time": {"t_end": 1.0, "rtol": 1e-9, "atol": 1e-12},
    "output": {"times": {"every": 0.5}, "plots": False},
}


def _sigma_exact(t: float) -> float:
    gd = V / (2 * L)  # γ̇ = ½∂v/∂y of homogeneous shear (MODEL.md §1)
    return K * gd * TAU * (1 - math.exp(-t / TAU)) + ETA * gd


def test_auto_runs_a_case_with_a_gap_section_on_the_gap():
    """drive.value of a case with a gap: section is the wall velocity, whichever solver auto picks."""
    assert choose_solver(case_from_dict(GAP)) == "gap"
    assert choose_solver(case_from_dict(BASE)) == "uniform"
    assert choose_solver(case_from_dict({**GAP, "solver": "uniform"})) == "uniform"


@pytest.mark.parametrize("solver", ["auto", "uniform", "gap"])
def test_drive_value_means_the_wall_velocity_with_a_gap_section(tmp_path, solver):
    summary = run_case(case_from_dict({**LINEAR, "solver": solver}), tmp_path / solver, quiet=True)
    sigma = summary["final"].get("wall_stress", summary["final"].get("sigma"))
    assert sigma == pytest.approx(_sigma_exact(1.0), rel=1e-6)


def test_resume_of_a_finished_run_changes_nothing(tmp_path):
    path = _case(tmp_path, BASE)
    out = tmp_path / "out"
    assert _tegap("run", str(path), "--out", str(out), "--quiet").returncode == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    r = _tegap("run", str(path), "--out", str(out), "--resume")
    assert r.returncode == 0, r.stderr
    assert "already finished" in r.stdout
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before
    # another case into that folder is not "finished": it runs (and replaces the outputs)
    r = _tegap("run", str(path), "--out", str(out), "--resume", "--set", "time.t_end=5")
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "summary.json").read_text())["t_end"] == 5.0


def _dens(profile: dict, **laws) -> dict:
    raw = copy.deepcopy(GAP)
    raw["material"]["density"] = {"profile": profile, **laws}
    return raw


@pytest.mark.parametrize(
    ("raw", "path"),
    [
        (
            _dens({"type": "step", "y0": 50.0, "left": 1.0, "right": -0.5}),
            "material.density.profile.right",
        ),
        (
            _dens(
                {"type": "step", "y0": 50.0, "left": 1.0, "right": 0.0},
                K={"law": "linear", "slope": 2.0},  # K(0) = K(1 − 2) < 0
            ),
            "material.density.K.slope",
        ),
        (
            _dens(
                {"type": "step", "y0": 50.0, "left": 1.0, "right": 0.0},
                lambda1={"law": "table", "values": {0.0: 0.0, 1.0: 8.0}},
            ),
            "material.density.lambda1.values.0.0",
        ),
        ({**BASE, "initial": {"T_m": -1.0}}, "initial.T_m"),
        (
            {**GAP, "initial": {"T_m": {"type": "table", "y": [0, 100], "value": [1.0, -1.0]}}},
            "initial.T_m.value[1]",
        ),
        ({**BASE, "name": "../elsewhere"}, "name"),
        ({**BASE, "name": ""}, "name"),
        ({**GAP, "gap": {"L": 1.0, "elements": 10**12}}, "gap.elements"),
    ],
)
def test_values_out_of_the_physical_range_are_bad_input(raw, path):
    with pytest.raises(CaseError) as err:
        case_from_dict(raw)
    assert err.value.path == path
    assert "allowed" in str(err.value)


def test_density_within_range_is_accepted():
    raw = _dens(
        {"type": "step", "y0": 50.0, "left": 1.0, "right": 0.0}, K={"law": "linear", "slope": 0.9}
    )
    assert case_from_dict(raw).material.density.K.slope == 0.9


def test_a_key_given_twice_is_bad_input(tmp_path):
    p = tmp_path / "dup.yaml"
    p.write_text(
        "name: d\nmaterial:\n  K: 1.0\n  eta: 0.02\n  eta: 5.0\n"
        "  relaxation: {law: constant, tau: 1.0}\n  meso: {r_m: 1.0}\n"
        "drive: {control: rate, value: 1.0}\ntime: {t_end: 1.0}\n"
    )
    r = _tegap("check", str(p))
    assert r.returncode == 2
    assert "'eta' given twice" in r.stderr and "line 5" in r.stderr


def test_bad_sweep_arguments_exit_2_and_name_the_file(tmp_path):
    path = _case(tmp_path, BASE, name="mine.yaml")
    r = _tegap("sweep", str(path), "--param", "drive.value", "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "mine.yaml: --param" in r.stderr
    r = _tegap("sweep", str(path), "--param", "drive.value=1,2", "--workers", "0")
    assert r.returncode == 2 and "--workers" in r.stderr
    assert not (tmp_path / "o").exists()


def test_overflow_is_a_failed_run_with_a_summary(tmp_path):
    out = tmp_path / "out"
    raw = {**BASE, "drive": {"control": "stress", "value": 1e300}}
    r = _tegap("run", str(_case(tmp_path, raw)), "--out", str(out), "--quiet")
    assert r.returncode == 3, r.stderr
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "numerical failure" in summary["reason"]
    assert summary["stats"]["wall_time_s"] > 0


def test_a_fresh_run_replaces_an_earlier_runs_outputs(tmp_path):
    out = tmp_path / "out"
    raw = copy.deepcopy(LINEAR)
    raw["solver"] = "gap"
    raw["output"] = {"times": {"every": 0.25}, "plots": False}
    run_case(case_from_dict(raw), out, quiet=True)
    assert (out / "profiles_0004.vtu").exists()
    (out / "notes.txt").write_text("mine")
    raw["output"] = {"times": {"every": 0.5}, "plots": False}
    run_case(case_from_dict(raw), out, quiet=True)
    assert sorted(p.name for p in out.glob("profiles_*.vtu")) == [
        "profiles_0000.vtu",
        "profiles_0001.vtu",
        "profiles_0002.vtu",
    ]
    assert (out / "notes.txt").read_text() == "mine"  # not tegap's: left alone


def test_p1_without_diffusion_keeps_theta_nonnegative(tmp_path):
    """D = 0 (the default) in a banding P1 gap: a consistent θ mass spreads the jump of f²γ̇² at the
    band edge with alternating signs (θ < 0, the run stopped); `theta_mass: auto` lumps it there."""
    from tegap import gap
    from tegap.gap.problem import lumped_theta_p1
    from tegap.results import Recorder

    raw = {
        "name": "local-band",
        "material": {
            "K": 1.0,
            "eta": 0.02,
            "corotational": False,
            "relaxation": {"law": "hybrid", "lambda1": 10.0, "T0": 0.05},
            "meso": {"r_m": 1.0},
        },
        "gap": {"L": 50.0, "elements": 100},
        "drive": {"control": "rate", "value": 20.0},
        "initial": {"T_m": {"type": "tanh", "y0": 45.0, "left": 0.0, "right": 1.0, "width": 1.0}},
        "time": {"t_end": 40.0, "rtol": 1e-6, "atol": 1e-9},
        "output": {"times": {"every": 10.0}, "vtu": False, "plots": False},
    }
    case = case_from_dict(raw)
    h = np.full(100, 0.5)
    assert lumped_theta_p1(case, h)
    resolved = case_from_dict({**raw, "material": {**raw["material"], "meso": {"r_m": 1, "D": 1}}})
    assert not lumped_theta_p1(resolved, h)  # ℓ = 1 ≥ h: consistent
    assert lumped_theta_p1(resolved, np.full(41, 100 / 41))  # h = 2.44ℓ: θ < 0 was measured there
    rec = Recorder()
    final = gap.solve(case, rec)
    assert final.final["t"] == 40.0
    assert min(float(np.min(f.point_data["theta"])) for f in rec.frames) >= -1e-8
    assert final.extra["theta_min"]["value"] >= -1e-8  # at every step, not only at the outputs
    assert abs(final.energy["residual"]) < 1e-5
    gd = rec.frames[-1].cell_data["gamma_dot"]
    assert gd.max() > 10 * np.median(np.abs(gd))  # it did band


def test_set_below_sweep_takes_the_rest_as_one_key_path():
    from tegap.config.overrides import apply_override

    raw = copy.deepcopy(BASE)
    apply_override(raw, "sweep.drive.value", [1, 2])
    assert raw["sweep"] == {"drive.value": [1, 2]}
    assert case_from_dict(raw).sweep.params == (("drive.value", (1, 2)),)


def test_every_profile_field_is_point_and_cell_data(tmp_path):
    """INTERFACE.md: point/cell data v, gamma_dot, eps_e, eps_d, T_m, theta, sigma, sigma_e, rho2,
    dissipation. The cell value of a P1 nodal field is its element mean (v linear: the nodes' mean)."""
    import meshio

    raw = copy.deepcopy(LINEAR)
    raw["solver"] = "gap"
    raw["initial"] = {"T_m": 0.5}
    run_case(case_from_dict(raw), tmp_path / "o", quiet=True)
    mesh = meshio.read(tmp_path / "o" / "profiles_0002.vtu")
    names = [
        "v",
        "gamma_dot",
        "eps_e",
        "eps_d",
        "T_m",
        "theta",
        "sigma",
        "sigma_e",
        "rho2",
        "dissipation",
    ]
    for name in names:
        assert name in mesh.point_data, name
        assert name in mesh.cell_data, name
    v = np.asarray(mesh.point_data["v"])
    order = np.argsort(mesh.points[:, 0])
    vn = v[order]
    np.testing.assert_allclose(
        np.ravel(mesh.cell_data["v"][0]), 0.5 * (vn[1:] + vn[:-1]), rtol=1e-12
    )


def test_param_replaces_the_cases_own_sweep_of_that_key():
    from tegap.sweep import sweep_points

    raw = {**copy.deepcopy(BASE), "sweep": {"drive.value": [1, 2, 3], "material.K": [1.0, 2.0]}}
    case = case_from_dict(raw)
    points = sweep_points(case, raw, params=["drive.value=5,6"])
    combos = sorted(tuple(sorted(p.values)) for p in points)
    assert len(points) == 4  # 2 values of K × the 2 given values, not × the case's 3
    assert {dict(c)["drive.value"] for c in combos} == {5, 6}
