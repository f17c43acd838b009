"""Black-box QA round 4 (gap cases nobody shipped): what `tegap check` must already refuse, what the
refusal must say, and what a failed or VTU-less run must still tell the user."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from tegap.config import case_from_dict
from tegap.errors import CaseError
from tegap.run import run_case

from .test_cli import _case, _tegap
from .test_config import BASE, GAP


def _mobile(**density):
    raw = copy.deepcopy(GAP)
    raw["material"]["density"] = {
        "mode": "mobile",
        "M": 1.0,
        "profile": {"type": "uniform", "value": 1.0},
        **density,
    }
    return raw


def test_check_refuses_a_mobile_density_with_a_varying_capacity(tmp_path):
    """`check` validates what `run` validates, and the message names the file (was `<case>:`)."""
    path = _case(tmp_path, _mobile(A_slope=0.3))
    r = _tegap("check", str(path))
    assert r.returncode == 2
    assert str(path) in r.stderr and "material.density.A_slope" in r.stderr
    assert "allowed" in r.stderr


def test_solver_uniform_refusal_names_what_varies():
    raw = {**copy.deepcopy(GAP), "solver": "uniform", "analysis": {"band_width": {}}}
    with pytest.raises(CaseError) as err:
        case_from_dict(raw)
    assert "analysis.band_width" in str(err.value)
    assert "perturbation" not in str(err.value)  # none of the other reasons applies
    raw["initial"] = {"perturbation": {"amplitude": 1e-6, "seed": 1}}
    with pytest.raises(CaseError, match=r"initial\.perturbation"):
        case_from_dict(raw)


@pytest.mark.parametrize("name", ["wave", "moduli"])
def test_frequency_analyses_need_an_oscillating_drive(name):
    raw = {**copy.deepcopy(GAP if name == "wave" else BASE), "analysis": {name: {}}}
    if name == "wave":
        raw["material"]["rho"] = 1.0  # a wave needs inertia too
    with pytest.raises(CaseError) as err:
        case_from_dict(raw)
    assert err.value.path == f"analysis.{name}" and "oscillation" in str(err.value)
    osc = {"control": "rate", "oscillation": {"amplitude": 0.1, "omega": 1.0, "periods": 4}}
    case_from_dict({**raw, "drive": osc})  # accepted with one


def _step_case(window, side="upper"):
    raw = copy.deepcopy(GAP)  # L = 100
    raw["material"]["density"] = {
        "mode": "frozen",
        "profile": {"type": "step", "y0": 60.0, "left": 1.0, "right": 0.0},
    }
    raw["analysis"] = {"decay_length": {"field": "T_m", "side": side, "window": window}}
    return raw


def test_decay_window_past_the_wall_is_bad_input():
    """Interface at 60 of L = 100: the upper side is 40 long; a window to 80 was fitted into the wall
    layer (+1 % on ℓ_θ) and reported as asked."""
    with pytest.raises(CaseError) as err:
        case_from_dict(_step_case([5.0, 80.0]))
    assert err.value.path == "analysis.decay_length.window" and "40" in str(err.value)
    case_from_dict(_step_case([5.0, 40.0]))
    case_from_dict(_step_case([5.0, 55.0], side="lower"))
    with pytest.raises(CaseError):
        case_from_dict(_step_case([5.0, 61.0], side="auto"))


def test_decay_fit_clips_a_window_past_the_wall_and_says_so():
    """The analysis itself (an interface found in the solution is not known to `check`)."""
    import numpy as np

    from tegap.analysis import decay_length
    from tegap.results import Frame

    y = np.linspace(0.0, 10.0, 101)
    f = Frame(t=1.0, scalars={}, y_nodes=y, point_data={"T_m": np.exp(-np.abs(y - 6.0) / 0.7)})
    out = decay_length(f, "T_m", side="upper", window=(0.5, 8.0), interface=6.0)
    assert out["fit_window"] == [0.5, 4.0] and out["window_requested"] == [0.5, 8.0]
    assert "wall" in out["warning"]
    assert out["length"] == pytest.approx(0.7, rel=1e-9)


def test_plot_of_a_run_without_vtu_says_what_it_cannot_redraw(tmp_path):
    raw = copy.deepcopy(GAP)
    raw["gap"] = {"L": 10.0, "elements": 8}
    raw["time"] = {"t_end": 1.0}
    raw["output"] = {"times": {"count": 2}, "vtu": False}
    out = tmp_path / "run"
    run_case(case_from_dict(raw), out, quiet=True)
    r = _tegap("plot", str(out))
    assert r.returncode == 0, r.stderr
    assert "wall.png" in r.stdout and "no VTU frames" in r.stderr


def test_a_theta_failure_says_when_theta_first_went_negative(tmp_path):
    """D = 0 with a consistent P1 θ mass at a band edge: θ < 0 is caught at an output time, long after
    the step where it began; the message and the failed summary carry that step."""
    raw = copy.deepcopy(GAP)
    raw["material"]["meso"] = {"r_m": 1.0, "D": 0.0}
    raw["gap"] = {"L": 100.0, "elements": 64, "theta_mass": "consistent"}
    raw["drive"] = {"control": "rate", "value": 40.0}
    raw["initial"] = {"T_m": {"type": "tanh", "y0": 90.0, "left": 0.0, "right": 1.0, "width": 1.0}}
    raw["time"] = {"t_end": 40.0, "rtol": 1e-6, "atol": 1e-9}
    raw["output"] = {"times": {"list": [0.0, 40.0]}, "plots": False, "vtu": False}
    out = tmp_path / "run"
    r = _tegap("run", str(_case(tmp_path, raw)), "--out", str(out), "--quiet")
    assert r.returncode == 3, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and s["failure"]["kind"] == "theta_negative"
    first = s["theta_first_negative"]
    assert first["t"] < 40.0 and first["value"] < 0
    assert s["theta_min"]["value"] <= first["value"]
    assert "first below 0" in r.stderr


def _power_flow_curve(**over):
    raw = {
        "name": "fc-power",
        "material": {
            "K": 50.0,
            "eta": 0.02,
            "corotational": True,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 6.0},
            "meso": {"r_m": 1.0},
        },
        "drive": {"control": "rate", "value": 1.0},
        "flow_curve": {"rates": {"log": {"from": 1e-10, "count": 9}}, "to": 1e-2},
        "time": {"t_end": 1.0},
    }
    raw.update(over)
    return raw


def test_theta_reg_default_depends_on_the_solver():
    assert case_from_dict(_power_flow_curve()).material.relaxation.theta_reg == 1e-60
    gap = {**copy.deepcopy(GAP), "material": {**GAP["material"]}}
    gap["material"]["relaxation"] = {"law": "power", "n": 1.0, "lambda": 6.0}
    # the gap's: 1e-20 of θ's scale (f·V/(2L))², README "Solvers and numerics" (QA 8a, 9a)
    f = gap["material"].get("meso", {}).get("f", 1.0)
    V, L = gap["drive"]["value"], gap["gap"]["L"]
    expected = 1e-20 * (f * V / (2.0 * L)) ** 2
    reg = case_from_dict(gap).material.relaxation.theta_reg
    assert reg == pytest.approx(expected, rel=1e-12, abs=0.0)
    gap["material"]["relaxation"]["theta_reg"] = 1e-20  # a given value is kept
    assert case_from_dict(gap).material.relaxation.theta_reg == 1e-20


def test_power_law_flow_curve_at_tiny_rates_is_the_critical_state(tmp_path):
    """U1, n = 1, co-rotational: σ = Kλ/(4 + λ²) + ηγ̇ (Eq. (10)) at γ̇ = 1e-10 … 1e-2. With the gap's
    θ_reg = 1e-16 on the ODE core it was −90 % at 1e-10, +29 % at 1e-8 (black-box QA)."""
    run_case(case_from_dict(_power_flow_curve()), tmp_path, quiet=True)
    import csv

    with open(tmp_path / "history.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 9
    for r in rows:
        gd = float(r["gamma_dot"])
        assert float(r["sigma"]) == pytest.approx(50.0 * 6.0 / 40.0 + 0.02 * gd, rel=1e-12), gd


def test_supercritical_stress_fluidizes_a_state_at_rest(tmp_path):
    """U8: Σ = 12 above Kε^c = K/λ = 10 (small strain, 1/τ = λT_m) from T_m = 1e-9 flows to
    γ̇ = (Σ − K/λ)/η = 200; with θ_reg = 1e-16 it stayed at rest (T_m = 4e-53 at t = 2000)."""
    raw = {
        "name": "rest-super",
        "material": {
            "K": 100.0,
            "eta": 0.01,
            "corotational": False,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 10.0},
            "meso": {"r_m": 0.1},
        },
        "drive": {"control": "stress", "value": 12.0},
        "initial": {"eps_e": 0.12, "T_m": 1e-9},
        "time": {"t_end": 2000.0, "rtol": 1e-9, "atol": 1e-14},
        "output": {"times": {"list": [0.001, 1000.0, 2000.0]}, "plots": False},
    }
    s = run_case(case_from_dict(raw), tmp_path, quiet=True)
    assert s["final"]["gamma_dot"] == pytest.approx(200.0, rel=1e-5)


def test_quartic_flow_curve_flags_points_outside_the_yield_circle(tmp_path):
    """Constant τ = 1, co-rotational: the Eq. (5) state has ε² + ε_d² = (γ̇τ)²/(1 + 4(γ̇τ)²), which
    reaches K₁/(3K₂) = 2/9 (K₂ = 1.5) at γ̇τ = √2."""
    raw = _power_flow_curve(
        flow_curve={"rates": {"list": [0.5, 1.41, 1.42, 5.0]}, "method": "steady"},
    )
    raw["material"] = {
        "K": 1.0,
        "eta": 0.01,
        "corotational": True,
        "elasticity": {"law": "quartic", "K2": 1.5},
        "relaxation": {"law": "constant", "tau": 1.0},
        "meso": {"r_m": 1.0},
    }
    s = run_case(case_from_dict(raw), tmp_path, quiet=True)
    import csv

    with open(tmp_path / "history.csv") as fh:
        margins = [float(r["yield_margin"]) for r in csv.DictReader(fh)]
    for gd, m in zip([0.5, 1.41, 1.42, 5.0], margins):
        assert m == pytest.approx(1 - (gd**2 / (1 + 4 * gd**2)) / (2 / 9), abs=1e-12)
    assert s["beyond_yield"] == {"points_beyond": 2, "gamma_dot_first": 1.42}


def test_transient_flow_curve_says_when_the_dwell_is_too_short(tmp_path):
    raw = _power_flow_curve(
        flow_curve={"rates": {"list": [0.1, 1.0]}, "method": "transient", "dwell": 0.05},
    )
    s = run_case(case_from_dict(raw), tmp_path / "short", quiet=True)
    assert "lengthen flow_curve.dwell" in s["warning"]
    raw["flow_curve"]["dwell"] = 200.0
    s = run_case(case_from_dict(raw), tmp_path / "long", quiet=True)
    assert "warning" not in s


def test_a_homogeneous_oscillation_on_the_gap_records_no_band_events(tmp_path):
    """At each reversal γ̇ = 0 everywhere at once and its round-off profile crossed the band-edge
    root function: band_left/reached events on a flow that never banded (black-box QA)."""
    raw = {
        "name": "osc-gap",
        "solver": "gap",
        "material": {
            "K": 10.0,
            "eta": 0.5,
            "corotational": False,
            "relaxation": {"law": "constant", "tau": 0.4},
            "meso": {"r_m": 1.0},
        },
        "drive": {"control": "rate", "oscillation": {"amplitude": 0.6, "omega": 3.0, "periods": 3}},
        "time": {"rtol": 1e-10, "atol": 1e-13},
        "output": {"times": {"count": 20}, "plots": False, "vtu": False},
    }
    s = run_case(case_from_dict(raw), tmp_path, quiet=True)
    assert s["status"] == "ok" and s["events"] == []  # measured before: 6 events at t = π/2, 3π/2


def test_a_run_stopped_by_static_yield_says_so(tmp_path):
    from pathlib import Path

    from tegap.config import load_case

    path = Path(__file__).resolve().parents[2] / "cases" / "uniform" / "static-yield.yaml"
    case = load_case(path, overrides=["output.times={count: 40}", "output.plots=false"])
    s = run_case(case, tmp_path, quiet=True)
    assert s["stopped"] == "static_yield"
    assert s["t_reached"] == s["final"]["t"] == s["static_yield"]["t"] < s["t_end"]


def test_check_piped_into_head_is_not_an_internal_error():
    import subprocess
    import sys
    from pathlib import Path

    case = Path(__file__).resolve().parents[2] / "cases" / "gap" / "shear-wave.yaml"
    p = subprocess.Popen(
        [sys.executable, "-m", "tegap", "check", str(case)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    p.stdout.readline()
    p.stdout.close()  # the reader leaves, as `| head -1` does
    err = p.stderr.read().decode()
    assert p.wait(timeout=60) == 0, err
    assert "internal error" not in err


def test_a_gap_section_without_L_explains_what_drive_value_becomes():
    from tegap.config import raw
    from tegap.gap import problem

    assert (raw.UNIFORM_GAP_L, raw.UNIFORM_GAP_ELEMENTS) == (
        problem.UNIFORM_L,
        problem.UNIFORM_ELEMENTS,
    )
    raw = {**copy.deepcopy(BASE), "solver": "gap", "gap": {"elements": 4}}
    with pytest.raises(CaseError) as err:
        case_from_dict(raw)
    assert err.value.path == "gap.L"
    assert "wall velocity" in str(err.value) and "allowed" in str(err.value)


@pytest.mark.parametrize("solver", ["auto", "gap"])
def test_a_uniform_frozen_density_sets_K_and_lambda_on_both_solvers(tmp_path, solver):
    """ρ₂ = 0 everywhere, K(ρ₂) = K(1 + 0.5(ρ₂ − 1)) = K/2, λ(0) = 20 from a table: small strain, power
    n = 1 at γ̇ = 1 has T_m = 1, ε = 1/λ, σ = K(0)/λ(0) + ηγ̇ = 0.5/20 + 0.02 (Eq. (3a), (8)). The uniform
    core ignored the density (σ = 0.12; QA round 5) while the gap applied it."""
    raw = {
        "name": "dens-uniform",
        "solver": solver,
        "material": {
            "K": 1.0,
            "eta": 0.02,
            "corotational": False,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 10.0},
            "meso": {"r_m": 1.0},
            "density": {
                "mode": "frozen",
                "profile": {"type": "uniform", "value": 0.0},
                "K": {"law": "linear", "slope": 0.5},
                "lambda1": {"law": "table", "values": {0.0: 20.0, 1.0: 10.0}},
            },
        },
        "drive": {"control": "rate", "value": 1.0},
        "initial": {"T_m": 1.0},
        "time": {"t_end": 20.0, "rtol": 1e-8, "atol": 1e-12},
        "output": {"times": {"count": 4}, "plots": False, "vtu": False},
    }
    s = run_case(case_from_dict(raw), tmp_path, quiet=True)
    assert s["solver"] == ("uniform" if solver == "auto" else "gap")
    sigma = s["final"].get("sigma", s["final"].get("wall_stress"))
    assert sigma == pytest.approx(0.5 / 20.0 + 0.02, rel=1e-7)


def test_uniform_density_material_folds_the_laws_in():
    from tegap.model.material import uniform_density_material

    raw = {**copy.deepcopy(BASE)}
    raw["material"]["relaxation"] = {"law": "constant", "tau": 2.0}
    raw["material"]["density"] = {
        "mode": "frozen",
        "profile": {"type": "uniform", "value": 2.0},
        "K": {"law": "exponential", "slope": 0.3},
        "lambda1": {"law": "linear", "slope": 0.5},
    }
    m = uniform_density_material(case_from_dict(raw).material)
    assert m.density is None
    assert pytest.approx(1.0 * np.exp(0.3)) == m.K
    assert m.relaxation.tau == pytest.approx(2.0 / 1.5)  # 1/τ scales with λ(ρ₂)/λ = 1 + 0.5


@pytest.mark.parametrize("solver", ["uniform", "gap"])
def test_critical_start_below_the_flow_threshold_is_the_state_at_rest(tmp_path, solver):
    """Σ = 9.5 < Kε^c = K/λ = 10 (small strain, 1/τ = 10 T_m): no flowing steady state; the steady state
    of the drive is rest, ε = Σ/K, γ̇ = 0 (U8). The uniform core started at ε = 0, γ̇ = Σ/η = 950; the
    gap found a spurious root in θ_reg's range and failed at t = 0 (QA round 5)."""
    raw = {
        "name": "crit-rest",
        "solver": solver,
        "material": {
            "K": 100.0,
            "eta": 0.01,
            "corotational": False,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 10.0},
            "meso": {"r_m": 0.1},
        },
        "drive": {"control": "stress", "value": 9.5},
        "initial": {"critical": True},
        "time": {"t_end": 10.0, "rtol": 1e-8, "atol": 1e-14},
        "output": {"times": {"list": [0.0, 10.0]}, "plots": False, "vtu": False},
    }
    s = run_case(case_from_dict(raw), tmp_path, quiet=True)
    assert s["status"] == "ok"
    import csv

    with open(tmp_path / "history.csv") as fh:
        first = next(csv.DictReader(fh))
    assert float(first["eps_e" if solver == "uniform" else "eps_e_mean"]) == pytest.approx(0.095)
    rate = float(first["gamma_dot" if solver == "uniform" else "apparent_rate"])
    assert abs(rate) < 1e-9


def test_resting_strain_of_the_quartic_energy():
    from tegap.model.material import MaterialModel

    raw = copy.deepcopy(BASE)
    raw["material"]["elasticity"] = {"law": "quartic", "K2": 2.0}
    mm = MaterialModel(case_from_dict(raw).material)
    e = mm.resting_strain(np.array([0.1, -0.2, 0.27, 0.3]))
    sig = e[:3] - 2.0 * e[:3] ** 3  # K₁ε − K₂ε³ (Eq. (19)), K₁ = 1
    np.testing.assert_allclose(sig, [0.1, -0.2, 0.27], rtol=1e-13)
    assert np.all(np.abs(e[:3]) < np.sqrt(1 / 6))  # inside the yield circle
    assert np.isnan(e[3])  # above σ_Y = 0.272166: no state at rest holds it


def test_sundials_c_warnings_do_not_reach_stdout(tmp_path):
    """SUNDIALS' C logger wrote '[WARNING] ... idaLsPerf ...' with C stdio to descriptor 1, past
    --quiet (4 lines on this case; QA round 5): `captured` takes the descriptor for the block."""
    raw = {
        "name": "c-warnings",
        "solver": "gap",
        "material": {
            "K": 1.0,
            "eta": 0.01,
            "corotational": False,
            "relaxation": {"law": "power", "n": 0.5, "lambda": 1.0},
            "meso": {"r_m": 1.0},
        },
        "drive": {"control": "stress", "value": 0.05},
        "initial": {"eps_e": 0.05, "T_m": 1e-10},
        "time": {"t_end": 10.0, "rtol": 1e-9, "atol": 1e-14},
        "output": {"times": {"log": {"from": 1e-2, "count": 40}}, "plots": False, "vtu": False},
    }
    r = _tegap("run", str(_case(tmp_path, raw)), "--out", str(tmp_path / "out"), "--quiet")
    assert r.returncode == 0, r.stderr
    assert r.stdout == "" and "WARNING" not in r.stderr


def _osc_gap(**analysis):
    raw = copy.deepcopy(GAP)  # L = 100
    raw["drive"] = {"control": "rate", "oscillation": {"amplitude": 0.1, "omega": 1.0}}
    raw["time"] = {"t_end": 20.0}
    raw["analysis"] = analysis
    if "wave" in analysis:
        raw["material"]["rho"] = 1.0  # a wave needs inertia (checked before the window)
    return raw


@pytest.mark.parametrize(
    ("raw", "path"),
    [
        (_osc_gap(wave={"window": [50.0, 160.0]}), "analysis.wave.window"),
        (_osc_gap(wave={"window": [20.0, 10.0]}), "analysis.wave.window"),
        (_osc_gap(wave={"window": [-10.0, 10.0]}), "analysis.wave.window"),
        ({**_osc_gap(moduli={}), "time": {"t_end": 3.0}}, "time.t_end"),  # 2π/ω = 6.28
        (
            {**copy.deepcopy(GAP), "analysis": {"decay_length": {"interface": 150.0}}},
            "analysis.decay_length.interface",
        ),
        (
            {
                **copy.deepcopy(GAP),
                "gap": {
                    "L": 100.0,
                    "elements": 200,
                    "refine": [{"y": 20.0, "width": 5.0, "factor": 1000000}],
                },
            },
            "gap.refine[0].factor",
        ),
    ],
)
def test_analysis_and_mesh_inputs_that_only_failed_at_run_time(raw, path):
    """QA round 5: each of these passed `tegap check`, then ran with an analysis error in summary.json
    (or, for the refinement to ~5e6 elements, was killed by the kernel at 24 GB with nothing written)."""
    with pytest.raises(CaseError) as err:
        case_from_dict(raw)
    assert err.value.path == path and "allowed" in str(err.value)


def test_sweep_csv_has_theta_min_columns(tmp_path):
    from tegap.sweep import flatten

    row = flatten({"final": {"t": 1.0}, "theta_min": {"value": -1e-9, "t": 2.0, "y": 3.0}})
    assert row["theta_min.value"] == -1e-9 and row["theta_min.y"] == 3.0


def test_an_interrupted_sweep_starts_no_further_point(tmp_path, monkeypatch):
    """QA round 6: after Ctrl-C the serial loop still started every remaining point (each recorded as
    'interrupted at t = 0') and the sweep exited 3. Now it stops after the running point, keeps
    sweep.csv, and raises Interrupted (exit 130); --resume runs the rest."""
    from tegap import interrupt
    from tegap.sweep import run_sweep, sweep_points

    raw = {**copy.deepcopy(BASE), "time": {"t_end": 1.0}, "output": {"plots": False}}
    raw["sweep"] = {"drive.value": [0.5, 1.0, 2.0]}
    case = case_from_dict(raw)
    monkeypatch.setattr(interrupt, "requested", lambda: True)  # the signal came during point 0
    with pytest.raises(interrupt.Interrupted):
        run_sweep(sweep_points(case, raw), tmp_path, workers=1, plots=False)
    import csv

    with open(tmp_path / "sweep.csv") as fh:
        assert len(list(csv.DictReader(fh))) == 1
    assert not (tmp_path / "point_001").exists()
    monkeypatch.setattr(interrupt, "requested", lambda: False)
    res = run_sweep(sweep_points(case, raw), tmp_path, workers=1, plots=False, resume=True)
    assert [r["status"] for r in res.rows] == ["ok", "ok", "ok"]
