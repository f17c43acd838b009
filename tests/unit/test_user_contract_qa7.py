"""Black-box QA round 7 (a randomized gap-vs-uniform differential test): the unstable θ = 0 fixed
point of the aging meso law, Eq. (41); ρ in uniform shear; a failure message that must say where θ
first went negative."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from .test_cli import _case, _tegap

# A polymer-like material (constant τ): the plain uniform case several tests build on.
POLYMER = {
    "K": 1.0,
    "eta": 0.1,
    "relaxation": {"law": "constant", "tau": 1.0},
    "meso": {"r_m": 1.0},
}

# An aging material (Eq. (40), K = K0(1 + Δ) while T_m = 0) with the aging meso law Eq. (41) under a
# constant stress, from ε = 0, T_m = 0.
AGING_STRESS = {
    "name": "seed",
    "material": {
        "K": 1.0,
        "eta": 0.1,
        "relaxation": {"law": "constant", "tau": 1.0},
        "elasticity": {"law": "aging", "Delta": 1.0, "alpha": 1.0, "T1": 0.5},
        "meso": {"r_m": 1.0, "f": 1.0, "T1": 0.1},
    },
    "drive": {"control": "stress", "value": 1.0},
    "initial": {"eps_e": 0.0, "T_m": 0.0},
    "time": {"t_end": 10.0, "rtol": 1e-8, "atol": 1e-12},
    "output": {"times": {"count": 5}, "plots": False},
}


def _base_yaml(tmp_path, extra: str = "") -> str:
    path = tmp_path / "c.yaml"
    path.write_text(
        "name: x\nmaterial: {K: 1.0, eta: 0.1, relaxation: {law: constant, tau: 1.0}, "
        "meso: {r_m: 1.0}}\ndrive: {value: 1.0}\ntime: {t_end: 1.0}\n" + extra
    )
    return str(path)


def test_ode_core_refuses_to_seed_the_unstable_theta_zero_fixed_point(tmp_path):
    """The ODE core solves for ln θ under stress control and started T_m = 0 at 1e-8·f·|γ̇₀|: with
    Eq. (41) that seed alone fluidized the material (γ̇ = 0.871 at t = 10 where the exact solution,
    T_m ≡ 0, flows at 0.476). Now exit 2, naming initial.T_m and what to give instead."""
    path = _case(tmp_path, AGING_STRESS)
    r = _tegap("run", str(path), "--out", str(tmp_path / "out"), "--quiet")
    assert r.returncode == 2, r.stderr
    assert "initial.T_m" in r.stderr and "meso.T1" in r.stderr and "allowed" in r.stderr
    assert not (tmp_path / "out" / "summary.json").exists()
    # T_m > 0 runs on the ODE core
    raw = copy.deepcopy(AGING_STRESS)
    raw["initial"]["T_m"] = 1e-6
    assert _tegap("check", str(_case(tmp_path, raw, "ok.yaml"))).returncode == 0


def test_gap_keeps_theta_zero_and_meets_the_closed_form(tmp_path):
    """On the gap θ stays exactly 0: K = K0(1 + Δ) = 2, τ = 1, so the steady state of
    ε' = γ̇ − ε/τ with 2ε + ηγ̇ = Σ is γ̇ = ε = Σ/(2 + η/τ) = 1/2.1 (closed form; the transient decays at
    rate (2 + η/τ)/η = 21, gone by t = 10). The run says why θ = 0 is fragile (a note)."""
    raw = copy.deepcopy(AGING_STRESS) | {"solver": "gap", "gap": {"L": 1.0, "elements": 2}}
    raw["output"]["vtu"] = False
    path = _case(tmp_path, raw)
    check = _tegap("check", str(path))
    assert check.returncode == 0 and "# note: initial.T_m = 0 with material.meso.T1" in check.stdout
    r = _tegap("run", str(path), "--out", str(tmp_path / "out"), "--quiet")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    gamma_dot = s["final"]["wall_velocity"] / (2 * 1.0)  # γ̇ = ½∂v/∂y = V/(2L), MODEL.md
    assert gamma_dot == pytest.approx(1.0 / 2.1, rel=1e-6)
    assert any("Eq. (41)" in n for n in s["notes"])


def test_density_in_uniform_shear_is_noted():
    """A uniform-form case with ρ > 0 runs on the ODE core, where inertia has no effect: said by
    `check` (it was silent; with solver: gap the same file's 16-element gap gives σ(1) = 3.33, not
    0.416)."""
    from tegap.config import case_from_dict
    from tegap.config.solver_rules import case_notes

    raw = {
        "name": "rho",
        "material": copy.deepcopy(POLYMER) | {"rho": 1.0},
        "drive": {"control": "rate", "value": 0.5},
        "time": {"t_end": 1.0},
    }
    notes = case_notes(case_from_dict(raw))
    assert len(notes) == 1 and "material.rho = 1 has no effect in uniform shear" in notes[0]
    raw["material"]["rho"] = 0.0
    assert case_notes(case_from_dict(raw)) == []


def test_check_shows_the_mesh_of_a_uniform_form_case_on_the_gap(tmp_path):
    """`solver: gap` on a uniform-form case runs on a mesh `check` did not show (case.yaml says
    gap: null); V = 2γ̇L needs that L."""
    raw = copy.deepcopy(AGING_STRESS) | {"solver": "gap"}
    raw["initial"]["T_m"] = 0.1
    r = _tegap("check", str(_case(tmp_path, raw)))
    assert r.returncode == 0
    assert (
        "# gap: none given: the gap solver runs the uniform limit on L = 1 with 16 P1" in r.stdout
    )


# ---------------------------------------------------------------- QA 7b: input fuzzing
BIG_INT = 10**400  # YAML reads 1 followed by 400 zeros as an int of any size


@pytest.mark.parametrize("key", ["material.K", "time.t_end", "gap.elements"])
def test_an_integer_beyond_float_range_is_bad_input(tmp_path, key):
    """float(10**400) raises OverflowError: check said 'internal error', exit 1. Now exit 2 with the
    key and the magnitude (not 401 digits) in the message."""
    path = _base_yaml(tmp_path, "gap: {L: 1.0, elements: 4}\n")
    r = _tegap("check", path, "--set", f"{key}={BIG_INT}")
    assert r.returncode == 2, r.stderr
    assert key in r.stderr and "~1e400 (an integer of 401 digits)" in r.stderr
    assert "internal error" not in r.stderr


@pytest.mark.parametrize(
    ("times", "key"),
    [
        ("{every: 1e-300}", "output.times.every"),
        ("{count: 100000000000}", "output.times.count"),
        ("{log: {from: 0.1, count: 10000000}}", "output.times.log.count"),
    ],
)
def test_more_output_times_than_a_run_can_hold_are_refused_by_check(tmp_path, times, key):
    """`check` accepted them and the run failed with 'Maximum allowed size exceeded' or a 745 GiB
    allocation."""
    path = _base_yaml(tmp_path)
    r = _tegap("check", path, "--set", "time.t_end=3.0", "--set", f"output.times={times}")
    assert r.returncode == 2, r.stderr
    assert key in r.stderr and "at most 1e+06 output times" in r.stderr


def test_check_validates_every_sweep_point(tmp_path):
    """`check` validated the base case only, so a sweep with an out-of-range or mistyped value passed
    it and `run` then refused it (QA 7b: 17 sweep variants per shipped case)."""
    raw = {
        "name": "x",
        "material": copy.deepcopy(POLYMER),
        "drive": {"value": 1.0},
        "time": {"t_end": 1.0},
        "sweep": {"material.K": [1.0, -1.0]},
    }
    r = _tegap("check", str(_case(tmp_path, raw)))
    assert r.returncode == 2
    assert "material.K: sweep point 1 (material.K=-1.0): out of range" in r.stderr
    raw["sweep"] = {"material.K": [1.0, 2.0, 4.0]}
    r = _tegap("check", str(_case(tmp_path, raw)))
    assert r.returncode == 0 and "# sweep: 3 points, each one validated" in r.stdout


@pytest.mark.parametrize(
    ("text", "said"),
    [
        ("zz: &a [*a]\n", "a YAML alias refers to itself"),
        ("zz: " + "[" * 100 + "]" * 100 + "\n", "nested deeper than 64 levels"),
        # libyaml's own limit says "exceeded maximum nesting depth"
        ("zz: " + "[" * 3000 + "]" * 3000 + "\n", "nest"),
    ],
)
def test_recursive_or_deep_yaml_is_bad_input(tmp_path, text, said):
    """Both raised RecursionError: 'internal error', exit 1."""
    r = _tegap("check", _base_yaml(tmp_path, text))
    assert r.returncode == 2 and said in r.stderr and "internal error" not in r.stderr


@pytest.mark.parametrize(
    ("out", "said"),
    [
        ("", "an empty folder name"),
        ("afile", "names an existing file"),
        ("afile/sub", "cannot write the output folder"),
        ("n" * 300, "cannot write the output folder"),
    ],
)
def test_an_unusable_out_folder_is_bad_input_before_anything_runs(tmp_path, out, said):
    """An existing file, a path under a file or a name too long were 'internal error' (exit 1);
    `--out ""` wrote the outputs into the current folder."""
    (tmp_path / "afile").write_text("keep me")
    case = _base_yaml(tmp_path)
    r = _tegap("run", case, "--out", out, "--quiet", "--no-plots", cwd=tmp_path)
    assert r.returncode == 2 and said in r.stderr, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "c.yaml"]
    assert (tmp_path / "afile").read_text() == "keep me"


def test_a_name_too_long_for_a_folder_is_refused_by_check(tmp_path):
    """A 300-character name passed check, and run (default --out runs/<name>) failed with exit 1."""
    r = _tegap("check", _base_yaml(tmp_path), "--set", "name=" + "n" * 300)
    assert r.returncode == 2 and "at most 200 bytes" in r.stderr


@pytest.mark.parametrize(
    ("files", "said"),
    [({"summary.json": "{x"}, "JSONDecodeError"), ({"history.csv": "t,x\n0,1\n"}, "KeyError")],
)
def test_plot_on_a_damaged_run_folder_is_bad_input(tmp_path, files, said):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    r = _tegap("plot", str(tmp_path))
    assert r.returncode == 2 and "cannot read the run folder's outputs" in r.stderr
    assert said in r.stderr


@pytest.mark.parametrize(
    ("sets", "key", "said"),
    [
        (["initial.critical=true", "initial.T_m=0.3"], "initial.T_m", "would be ignored"),
        (["gap={LL: 3}"], "gap.LL", "did you mean 'L'?"),
        (["material.k=3"], "material.k", "did you mean 'K'?"),
        (["time.max_steps=9223372036854775808"], "time.max_steps", "out of range"),
    ],
)
def test_values_that_were_silently_ignored_or_badly_explained(tmp_path, sets, key, said):
    """QA 7b: critical: true ignored the explicit T_m; a typo for gap.L got 'needs the gap width
    L' without naming it; one-letter keys that differ by case got no 'did you mean'; max_steps 2**63
    passed check and overflowed in the run (exit 3)."""
    args = [a for kv in sets for a in ("--set", kv)]
    r = _tegap("check", _base_yaml(tmp_path), *args)
    assert r.returncode == 2 and key in r.stderr and said in r.stderr, r.stderr


def test_mobile_density_keys_on_a_frozen_density_are_refused(tmp_path):
    """Deleting `mode: mobile` froze the density silently, keeping M, k_rho and the double well in
    the resolved case unused; w0 keys of the other type likewise. A resolved case (every default
    written) still loads."""
    base = "gap: {L: 1.0, elements: 4}\nsolver: gap\ninitial: {T_m: 0.1}\n"
    path = _base_yaml(tmp_path, base)
    case = tmp_path / "c.yaml"
    case.write_text(
        case.read_text().replace("meso: {r_m: 1.0}}", "meso: {r_m: 1.0}, density: {M: 5.0}}")
    )
    r = _tegap("check", path)
    assert r.returncode == 2 and "material.density.M: not used by 'mode: frozen'" in r.stderr
    r = _tegap("check", path, "--set", "material.density={mode: mobile, M: 1.0, w0: {b: 0.1}}")
    assert r.returncode == 2 and "material.density.w0.b: not used by 'quadratic'" in r.stderr
    # the same case with the default M = 0 written out loads, and so does its resolved case.yaml
    r = _tegap("check", path, "--set", "material.density={M: 0.0}")
    assert r.returncode == 0, r.stderr
    resolved = tmp_path / "resolved.yaml"
    resolved.write_text(r.stdout)
    assert _tegap("check", str(resolved)).returncode == 0


def test_wave_analysis_without_inertia_is_bad_input(tmp_path):
    """QA 7c: shear-wave.yaml with rho = 0 reported decay_length 11.7 and phase_speed 1.5e15 (r²
    0.99): the log fit of the linear profile v = V(t)·y/L. Without inertia nothing travels."""
    import shutil
    from pathlib import Path

    case = Path(__file__).parents[2] / "cases" / "gap" / "shear-wave.yaml"
    shutil.copy(case, tmp_path / "w.yaml")
    r = _tegap(
        "check", str(tmp_path / "w.yaml"), "--set", "material.rho=0", "--set", "material.eta=0.1"
    )
    assert r.returncode == 2 and "analysis.wave" in r.stderr and "rho = 0" in r.stderr


def test_a_uniform_form_case_sent_to_the_gap_by_auto_is_noted(tmp_path):
    """QA 7c: a uniform-form case with a profile analysis ran on L = 1, 16 elements and reported
    band_width.d = 1.0 in those units; only `check`'s 'solver chosen: gap' hinted at it."""
    path = _base_yaml(tmp_path, "analysis: {band_width: {}}\n")
    r = _tegap("check", path)
    assert r.returncode == 0 and "# solver chosen: gap" in r.stdout
    assert "runs on the gap solver on L = 1 with 16 P1 elements" in r.stdout
    assert "analysis.band_width (a profile analysis)" in r.stdout


def test_an_analysis_that_failed_is_said_on_stderr(tmp_path, caplog):
    """An analysis entry {"error": …} was in summary.json only, the run printing 'ok'."""
    import logging

    from tegap.run import _report_analyses

    with caplog.at_level(logging.WARNING, logger="tegap.run"):
        _report_analyses("c", {"decay_length": {"error": "need at least 3 points"}, "x": 1.0})
    assert "c: analysis.decay_length: need at least 3 points" in caplog.text


def test_history_band_width_is_zero_at_rest(tmp_path):
    """A gap creeping to rest under Σ = 0.04 (below every Kε^c: λ(y) = 10…20, K = 1): max|γ̇| ends at
    ~1e-14 against Σ/η = 2, and history.csv's band_width was the length of the elements where that
    round-off peaked (15.0 of L = 100); the analysis gives d = null with a reason."""
    raw = {
        "name": "rest",
        "solver": "gap",
        "material": {
            "K": 1.0,
            "eta": 0.02,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 10.0},
            "meso": {"r_m": 1.0, "D": 1.0, "f": 1.0},
            "density": {
                "mode": "frozen",
                "profile": {"type": "table", "y": [0.0, 100.0], "value": [1.0, 0.0]},
                "lambda1": {"law": "table", "values": {0.0: 20.0, 1.0: 10.0}},
            },
        },
        "gap": {"L": 100.0, "elements": 20},
        "drive": {"control": "stress", "value": 0.04},
        "initial": {"eps_e": 0.0, "T_m": 0.5},
        "time": {"t_end": 300.0, "rtol": 1e-7, "atol": 1e-12},
        "output": {"times": {"count": 3}, "vtu": False, "plots": False},
        "analysis": {"band_width": {}},
    }
    r = _tegap("run", str(_case(tmp_path, raw)), "--out", str(tmp_path / "out"), "--quiet")
    assert r.returncode == 0, r.stderr
    last = (tmp_path / "out" / "history.csv").read_text().strip().splitlines()[-1].split(",")
    header = (tmp_path / "out" / "history.csv").read_text().splitlines()[0].split(",")
    assert float(last[header.index("band_width")]) == 0.0
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert (
        s["analysis"]["band_width"]["d"] is None
        and "no flow" in s["analysis"]["band_width"]["reason"]
    )
    assert "analysis.band_width: no flow" in r.stderr


def test_yaml_merge_keys_load_and_duplicates_are_still_refused(tmp_path):
    """`<<:` is valid YAML and was refused ('could not determine a constructor for the tag
    merge'); an explicit key overrides the merged one, a key given twice is still an error."""
    path = tmp_path / "m.yaml"
    path.write_text(
        "name: x\nmaterial:\n  <<: {K: 1.0, eta: 0.1, relaxation: {law: constant, tau: 1.0}, "
        "meso: {r_m: 1.0}}\n  eta: 0.2\ndrive: {value: 1.0}\ntime: {t_end: 1.0}\n"
    )
    r = _tegap("check", str(path))
    assert r.returncode == 0, r.stderr
    assert "  eta: 0.2\n" in r.stdout
    path.write_text(path.read_text().replace("  eta: 0.2\n", "  eta: 0.2\n  eta: 0.3\n"))
    r = _tegap("check", str(path))
    assert r.returncode == 2 and "given twice" in r.stderr


@pytest.mark.parametrize(("key", "value"), [("gap.grading", "1e300"), ("time.rtol", "1e-300")])
def test_tolerance_and_grading_outside_what_a_double_can_do_are_refused(tmp_path, key, value):
    """grading 1e300 passed check and failed with a misleading 'a larger atol' hint; rtol 1e-300
    was accepted and the run 'succeeded' at whatever accuracy round-off allowed."""
    r = _tegap(
        "check", _base_yaml(tmp_path, "gap: {L: 1.0, elements: 4}\n"), "--set", f"{key}={value}"
    )
    assert r.returncode == 2 and key in r.stderr and "out of range" in r.stderr


# ---------------------------------------------------------------- QA 7d: the re-run's leftovers
def test_a_huge_integer_omega_without_t_end_is_bad_input(tmp_path):
    """t_end = periods·2π/ω is derived before the schema checks ω: float(10**400) raised
    OverflowError there ('internal error', exit 1)."""
    path = _base_yaml(tmp_path)
    text = (
        (tmp_path / "c.yaml").read_text().replace("drive: {value: 1.0}\ntime: {t_end: 1.0}\n", "")
    )
    (tmp_path / "c.yaml").write_text(
        text + f"drive: {{oscillation: {{amplitude: 0.1, omega: {BIG_INT}, periods: 2}}}}\n"
    )
    r = _tegap("check", path)
    assert r.returncode == 2 and "drive.oscillation.omega" in r.stderr, r.stderr


def test_notes_for_inertia_on_the_default_mesh_and_scheduler_without_sweep(tmp_path):
    """solver: gap on a uniform-form case with rho > 0: inertia acts across the default L = 1 (QA 7a:
    2.9 relative in T_m against the uniform core), now a note; --scheduler on a case without a
    sweep was silently ignored, now a warning."""
    path = _base_yaml(tmp_path)
    r = _tegap("check", path, "--set", "solver=gap", "--set", "material.rho=1.0")
    assert r.returncode == 0 and "inertia acts across the uniform limit's L = 1" in r.stdout
    r = _tegap("run", path, "--out", str(tmp_path / "o"), "--no-plots", "--scheduler", "tcp://x:1")
    assert r.returncode == 0 and "--scheduler tcp://x:1 is used by sweeps only" in r.stderr


def test_analysis_warnings_are_printed_once(tmp_path):
    """decay_length finds band edges with band_width, which logged its 'homogeneous' warning a
    second time; the driver now prints each analysis's warning once."""
    path = _base_yaml(tmp_path, "analysis: {band_width: {}, decay_length: {}}\n")
    r = _tegap("run", path, "--out", str(tmp_path / "o"), "--no-plots", "--quiet")
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("the flow is homogeneous") == 1


def test_an_interrupt_stops_the_uniform_core_at_once():
    """SIGTERM was honoured at output times only on the ODE core, which has no checkpoint to reach
    (a 10 000-leg protocol ran on for 5 min): it now stops at the next step."""
    from tegap import interrupt
    from tegap.config import case_from_dict
    from tegap.uniform import solve

    raw = {
        "name": "x",
        "material": copy.deepcopy(POLYMER),
        "drive": {"value": 1.0},
        "time": {"t_end": 100.0},
        "output": {"times": {"list": [100.0]}, "plots": False},
    }

    class StopAfterFirstFrame:
        def start(self, meta):
            pass

        def frame(self, frame):
            interrupt.request()  # the signal arrives just after the t = 0 frame

    try:
        with pytest.raises(interrupt.Interrupted) as err:
            solve(case_from_dict(raw), StopAfterFirstFrame())
        assert 0.0 < err.value.t < 100.0
    finally:
        interrupt.clear()


def test_the_frame_at_t_end_completes_a_run_even_after_an_interrupt():
    """The frame at t_end turned a run that had reached its end into 'interrupted' (QA 7d)."""
    from types import SimpleNamespace

    from tegap import interrupt
    from tegap.run import Progress

    p = Progress(quiet=True)
    p.start(SimpleNamespace(case=SimpleNamespace(time=SimpleNamespace(t_end=2.0), name="x")))
    interrupt.request()
    try:
        p.frame(SimpleNamespace(t=2.0))  # the last frame: no raise
        with pytest.raises(interrupt.Interrupted):
            p.frame(SimpleNamespace(t=1.0))
    finally:
        interrupt.clear()


def test_corotational_solid_at_theta_zero_is_noted_on_the_gap_and_softens_as_sin_2gamma():
    """With T_m ≡ 0 (Eq. (41)'s fixed point) and 1/τ ∝ T_m the material is a co-rotational elastic
    solid: ε' = γ̇(1 − 2ε_d), ε_d' = 2γ̇ε give ε = ½ sin 2γ, σ = (K/2) sin 2γ, softening past γ = π/4.
    On the gap that localizes on the mesh and the run failed after 82 s at IDA's step limit with a
    message about θ round-off (QA 10a): `check` now says so, for the gap only."""
    from tegap import uniform
    from tegap.config import case_from_dict
    from tegap.config.solver_rules import case_notes
    from tegap.results import Recorder

    raw = {
        "name": "corot-solid",
        "solver": "uniform",
        "material": {
            "K": 2.0,
            "eta": 0.0,
            "corotational": True,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 1.5},
            "meso": {"r_m": 0.25, "T1": 0.2},
        },
        "drive": {"control": "rate", "value": 1.0},
        "initial": {"T_m": 0.0},
        "time": {"t_end": 1.5, "rtol": 1e-10, "atol": 1e-14},
        "output": {"times": {"count": 6}},
    }
    rec = Recorder()
    uniform.solve(case_from_dict(raw), rec)
    t = rec.column("t")
    np.testing.assert_allclose(rec.column("sigma"), np.sin(2 * t), rtol=1e-8, atol=1e-12)
    assert not any("co-rotational elastic solid" in n for n in case_notes(case_from_dict(raw)))
    gap_raw = raw | {"solver": "gap", "gap": {"L": 1.0, "elements": 8}}
    gap_raw["material"] = raw["material"] | {"eta": 0.02}
    assert any("softens past γ = π/4" in n for n in case_notes(case_from_dict(gap_raw)))
    gap_raw["material"]["relaxation"] = {"law": "constant", "tau": 1.0}  # relaxes at T_m = 0
    assert not any("co-rotational elastic solid" in n for n in case_notes(case_from_dict(gap_raw)))


def test_a_transient_flow_curve_from_theta_zero_with_t1_is_noted():
    """A transient flow curve starts from the case's initial state, so T_m = 0 with meso.T1 sits at
    Eq. (41)'s fixed point there too (QA 10b: 136 s, then the step limit, no note); a steady flow
    curve solves for the steady states and is not noted."""
    from tegap.config import case_from_dict
    from tegap.config.solver_rules import case_notes

    raw = {
        "name": "fc",
        "material": {
            "K": 2.0,
            "eta": 0.01,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 2.0},
            "meso": {"r_m": 1.0, "T1": 0.5},
        },
        "drive": {"control": "rate", "value": 1.0},
        "initial": {"T_m": 0.0},
        "time": {"t_end": 1.0},
        "flow_curve": {"method": "transient", "rates": {"list": [0.1, 1.0]}, "dwell": 5.0},
    }
    assert any("fixed point of Eq. (41)" in n for n in case_notes(case_from_dict(raw)))
    raw["flow_curve"] = {"method": "steady", "rates": {"list": [0.1, 1.0]}}
    assert not any("fixed point of Eq. (41)" in n for n in case_notes(case_from_dict(raw)))


def _above_static_yield(tmp_path):
    """A critical start under Σ = 0.5 above the quartic static yield stress (K₁ = 1, K₂ = 2: σ_Y =
    0.27) with no flowing steady state (constant τ, η = 0.01)."""
    path = tmp_path / "above.yaml"
    path.write_text(
        "name: above\nsolver: uniform\n"
        "material: {K: 1.0, eta: 0.01, relaxation: {law: constant, tau: 1.0}, meso: {r_m: 1.0},\n"
        "  elasticity: {law: quartic, K2: 2.0}}\n"
        "drive: {control: stress, value: 0.5, initial_value: 0.5}\n"
        "initial: {critical: true}\ntime: {t_end: 1.0}\noutput: {plots: false}\n"
    )
    return path


@pytest.mark.parametrize("solver", ["uniform", "gap"])
def test_check_refuses_a_critical_start_no_steady_state_exists_for(tmp_path, solver):
    """`run` refused it (exit 2) and `check` passed it (QA 10c); now check refuses it too, naming the
    file and the key, before printing anything."""
    path = _above_static_yield(tmp_path)
    r = _tegap("check", str(path), "--set", f"solver={solver}")
    assert r.returncode == 2 and str(path) in r.stderr and "initial.critical" in r.stderr
    assert r.stdout == ""


def test_a_case_refused_by_the_solver_names_its_file_and_leaves_no_run_folder(tmp_path):
    """`initial.critical` under a stress above static yield with no flowing steady state is refused
    inside the solver (check cannot see it). The message said '<case>' and the run folder kept a
    case.yaml and an empty history.csv (QA 10c); now it names the file and nothing is left."""
    from tegap.config import load_case
    from tegap.errors import CaseError
    from tegap.run import run_case

    path = _above_static_yield(tmp_path)
    out = tmp_path / "out"
    with pytest.raises(CaseError) as err:
        run_case(load_case(path), out, quiet=True)
    assert str(path) in str(err.value) and "initial.critical" in str(err.value)
    assert not out.exists()


@pytest.mark.parametrize(
    ("slope", "zero"), [(2.0, "0.5, below"), (-0.5, "3, above"), (1.0, "0, below"), (0.5, None)]
)
def test_a_linear_density_law_whose_zero_a_mobile_density_can_reach_gets_a_note(slope, zero):
    """K(ρ₂) = K(1 + slope(ρ₂ − 1)) is checked > 0 on the initial profile's levels only; a mobile ρ₂
    moves (the shipped density-band case demixes from [0.7, 1.3]), so a zero at ρ₂* = 1 − 1/slope > 0
    outside the levels is named; slope 1's zero is ρ₂ = 0 itself, which a demixing ρ₂ dips to and
    the run stops at (QA 18 LOW-3: it had no note); slope 0.5's zero, ρ₂ = −1, is never reached."""
    from tegap.config import load_case
    from tegap.config.solver_rules import case_notes

    case = load_case(
        "cases/gap/density-band.yaml", [f"material.density.K.slope={slope}", "sweep=null"]
    )
    found = [n for n in case_notes(case) if n.startswith("material.density.K:")]
    if zero is None:
        assert found == []
    else:
        assert len(found) == 1 and f"is 0 at ρ₂ = {zero} the initial levels [0.7, 1.3]" in found[0]


BAND = {"type": "band", "y1": 2.5, "y2": 5.0, "inside": 0.0, "outside": 1.0}


@pytest.mark.parametrize(
    ("D", "profile", "gap_keys", "noted"),
    [
        (0.0, BAND, {"theta_space": "continuous"}, True),
        (0.0, {"type": "step", "y0": 5.0, "left": 0.0, "right": 1.0}, {"order": 2}, False),
        (
            0.0,
            {"type": "step", "y0": 5.0, "left": 0.0, "right": 1.0},
            {"order": 2, "theta_space": "continuous"},
            True,
        ),
        (0.0, BAND, {"theta_mass": "lumped"}, True),
        (0.0, BAND, {}, False),  # D = 0: θ is discontinuous by default (P1 and P2)
        (1.0, BAND, {"theta_space": "continuous"}, False),
        (0.0, {"type": "tanh", "y0": 5.0, "left": 0.0, "right": 1.0, "width": 1.0}, {}, False),
    ],
)
def test_local_theta_across_a_material_contrast_gets_a_note(D, profile, gap_keys, noted):
    """QA 11a: with D = 0 a continuous θ carries the heating across a λ band's edge and the wall
    velocity converges at O(h) (+8.5 / 4.3 / 2.1 % at 40 / 80 / 160 elements); `check` says so where
    θ is continuous (P2, or chosen)."""
    from tegap.config import case_from_dict
    from tegap.config.solver_rules import case_notes

    raw = {
        "name": "contrast",
        "material": {
            "K": 2.0,
            "eta": 0.02,
            "relaxation": {"law": "power", "n": 1.5, "lambda": 12.0},
            "meso": {"r_m": 1.0, "D": D, "f": 1.0},
            "density": {
                "mode": "frozen",
                "profile": profile,
                "lambda1": {"law": "table", "values": {0.0: 24.0, 1.0: 12.0}},
            },
        },
        "gap": {"L": 10.0, "elements": 40, **gap_keys},
        "drive": {"control": "stress", "value": 0.12},
        "initial": {"T_m": 0.5},
        "time": {"t_end": 1.0},
    }
    notes = [n for n in case_notes(case_from_dict(raw)) if "first-order mesh error" in n]
    assert len(notes) == (1 if noted else 0)


def test_a_critical_start_at_rest_with_the_aging_meso_law_is_refused_as_t_m_0_is(tmp_path):
    """QA 11b: `initial.T_m: 0` with meso.T1 under stress is refused on the uniform core (the seed
    would decide); a critical start that lands at rest (Σ below the flow threshold) ran from the seed
    instead (γ̇(20) = 3.3e-3, the gap 3.5e-10). Now both are refused, by check and run alike."""
    raw = {
        "name": "t1-rest",
        "material": {
            "K": 1.0,
            "eta": 0.1,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 1.0},
            "meso": {"r_m": 1.0, "T1": 0.5},
        },
        "drive": {
            "control": "stress",
            "initial_value": 0.5,
            "protocol": [{"until": 20.0, "value": 1.5}],
        },
        "initial": {"critical": True},
        "time": {"t_end": 20.0},
        "output": {"plots": False},
    }
    path = _case(tmp_path, raw)
    for command in (["check", str(path)], ["run", str(path), "--out", str(tmp_path / "o")]):
        r = _tegap(*command)
        assert r.returncode == 2 and "initial.critical" in r.stderr and "meso.T1" in r.stderr
    assert not (tmp_path / "o").exists()


def test_a_critical_start_under_a_protocol_without_initial_value_gets_a_note():
    from tegap.config import case_from_dict
    from tegap.config.solver_rules import case_notes

    raw = {
        "name": "crit-protocol",
        "material": {
            "K": 1.0,
            "eta": 0.1,
            "relaxation": {"law": "constant", "tau": 1.0},
            "meso": {"r_m": 1.0},
        },
        "drive": {"control": "stress", "protocol": [{"until": 5.0, "value": 0.5}]},
        "initial": {"critical": True},
        "time": {"t_end": 5.0},
    }
    assert any("no drive.initial_value" in n for n in case_notes(case_from_dict(raw)))
    raw["drive"]["initial_value"] = 0.5
    assert not any("no drive.initial_value" in n for n in case_notes(case_from_dict(raw)))


@pytest.mark.parametrize(("eps_d", "noted"), [(0.6, True), (0.5, True), (0.4, False)])
def test_a_corotational_start_with_eps_d_beyond_a_half_gets_a_note(eps_d, noted):
    """ε_d ≥ ½ was accepted silently (an item since QA 6): shear then lowers ε, Eq. (12)."""
    from tegap.config import case_from_dict
    from tegap.config.solver_rules import case_notes

    raw = {
        "name": "eps-d",
        "material": {
            "K": 1.0,
            "eta": 0.1,
            "corotational": True,
            "relaxation": {"law": "constant", "tau": 1.0},
            "meso": {"r_m": 1.0},
        },
        "drive": {"control": "rate", "value": 1.0},
        "initial": {"eps_d": eps_d},
        "time": {"t_end": 1.0},
    }
    found = [n for n in case_notes(case_from_dict(raw)) if n.startswith("initial.eps_d")]
    assert len(found) == (1 if noted else 0)


def _d0_band_case(**gap_keys) -> dict:
    return {
        "name": "d0",
        "material": {
            "K": 1.0,
            "eta": 0.02,
            "relaxation": {"law": "hybrid", "lambda1": 10.0, "T0": 0.05},
            "meso": {"r_m": 1.0, "D": 0.0},
            "density": {
                "profile": BAND,
                "lambda1": {"law": "table", "values": {0.0: 20.0, 1.0: 10.0}},
            },
        },
        "gap": {"L": 10.0, "elements": 40, **gap_keys},
        "drive": {"control": "rate", "value": 4.0},
        "initial": {"T_m": 0.5},
        "time": {"t_end": 1.0},
    }


@pytest.mark.parametrize(
    ("gap_keys", "remedy"),
    [
        ({"theta_mass": "lumped"}, "drop gap.theta_mass"),
        ({"order": 2, "theta_space": "continuous"}, "gap.theta_space: auto gives the local θ"),
        ({"theta_space": "continuous"}, "gap.theta_space: auto gives the local θ"),
    ],
)
def test_the_d0_contrast_note_names_a_remedy_check_accepts(gap_keys, remedy):
    """QA 11c: the note advised theta_space: discontinuous, which check then refused with theta_mass
    (or a wall T_m)."""
    from tegap.config import case_from_dict
    from tegap.config.solver_rules import case_notes

    notes = [n for n in case_notes(case_from_dict(_d0_band_case(**gap_keys))) if "mesh error" in n]
    assert (
        len(notes) == 1
        and remedy in notes[0]
        and "theta_space: discontinuous makes" not in notes[0]
    )


def test_a_d0_decay_length_gets_a_note_and_a_p2_local_theta_none():
    """A P2 DG θ had a note that it does not keep θ ≥ 0 (QA 11c); its mass is now lumped (diagonal)."""
    from tegap.config import case_from_dict
    from tegap.config.solver_rules import case_notes

    raw = _d0_band_case(order=2, theta_space="discontinuous")
    raw["analysis"] = {"decay_length": {}}
    notes = case_notes(case_from_dict(raw))
    assert not any("θ ≥ 0" in n for n in notes)
    assert any(n.startswith("analysis.decay_length") for n in notes)


def test_the_s1_band_at_d0_runs_at_p2_with_its_local_theta(tmp_path):
    """QA 11c: the shipped S1 band with D = 0 at P2 and a DG θ failed with θ = −0.9 at t = 19.5 (a
    consistent mass); the default continuous θ ran but spread the band (σ = 0.1278, d = 16.8). The
    local θ at P2 (DG P2, Simpson-lumped: the default at D = 0) runs with θ ≥ 0 to the band P1's
    local θ gives at twice the elements (σ = 0.155208, d = 7.5)."""
    import json
    from pathlib import Path

    import yaml

    shipped = Path(__file__).resolve().parents[2] / "cases" / "gap" / "shear-band-width.yaml"
    raw = yaml.safe_load(shipped.read_text())
    raw.pop("sweep", None)
    raw["material"]["meso"]["D"] = 0.0
    raw["output"] = {"times": {"count": 5}, "vtu": False, "plots": False}
    out = {}
    for order, elements in ((2, 200), (1, 400)):
        raw["gap"].update(order=order, elements=elements)
        d = tmp_path / f"P{order}"
        r = _tegap("run", str(_case(tmp_path, raw)), "--out", str(d), "--quiet")
        assert r.returncode == 0, r.stderr
        out[order] = json.loads((d / "summary.json").read_text())
    p2, p1 = out[2], out[1]
    assert p2["theta_min"]["value"] > -1e-15  # round-off of θ ≡ 0 in the solid (−5e-18)
    assert p2["final"]["wall_stress"] == pytest.approx(p1["final"]["wall_stress"], rel=1e-4)
    assert p2["analysis"]["band_width"]["d"] == pytest.approx(
        p1["analysis"]["band_width"]["d"], abs=0.5
    )
