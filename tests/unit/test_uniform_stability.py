"""Where homogeneous flow is mechanically unstable the uniform core says so (`tegap.uniform.stability`,
QA 13a MED-1): a held rate on a falling flow curve gets a note, a ramp past the stress peak a warning.
Expected values: the closed-form flow curves of MODEL.md (U1, the HB law of §2.5) and their derivatives."""

from __future__ import annotations

import math

import pytest

from tegap import uniform
from tegap.config import case_from_dict
from tegap.model.material import MaterialModel, uniform_density_material
from tegap.results import Recorder
from tegap.run import preflight, run_case
from tegap.uniform.stability import SofteningWatch, decreasing_branch_notes, flow_curve_slope


def _case(material: dict, drive: dict, **time) -> dict:
    return {
        "name": "stability",
        "solver": "uniform",
        "material": {"K": 10.0, "eta": 0.1, "meso": {"r_m": 2.0}, **material},
        "drive": {"control": "rate", **drive},
        "time": {"t_end": 10.0, "rtol": 1e-8, "atol": 1e-12, **time},
        "output": {"times": {"count": 5}},
    }


HB = {"relaxation": {"law": "herschel_bulkley", "lambda1": 2.0, "T0": 0.5, "n": 0.4}}


def _hb_slope(gd: float, K=10.0, eta=0.1, lam=2.0, T0=0.5, n=0.4) -> float:
    """Small strain, T_m = γ̇ (f = 1): σ = K/(λ₁(1 + (γ̇/T₀)ⁿ)) + ηγ̇ (Eq. (3a), 1/τ = λ₁T_m[1 + (T_m/T₀)ⁿ])."""
    u = (gd / T0) ** n
    return -K * n * u / (lam * gd * (1.0 + u) ** 2) + eta


@pytest.mark.parametrize("gd", [0.05, 0.5, 3.0])
def test_flow_curve_slope_is_the_closed_form_derivative(gd):
    case = case_from_dict(_case(HB, {"value": gd}))
    mm = MaterialModel(uniform_density_material(case.material))
    assert flow_curve_slope(mm, gd) == pytest.approx(_hb_slope(gd), rel=1e-6)


def test_a_held_rate_on_the_falling_branch_gets_a_note_in_check_and_in_the_run(tmp_path):
    """QA 13a: HB at γ̇ = 0.05 (dσ/dγ̇ = −8.05); the gap solver ended 48 % below the core's σ."""
    case = case_from_dict(_case(HB, {"value": 0.05}))
    notes = preflight(case)
    assert len(notes) == 1 and "γ̇ = 0.05" in notes[0] and "-8.05" in notes[0]
    summary = run_case(case, tmp_path / "run", quiet=True, plots=False)
    assert summary["notes"] == notes
    assert _hb_slope(30.0) > 0
    assert decreasing_branch_notes(case_from_dict(_case(HB, {"value": 30.0}))) == []


def test_corotational_maxwell_falls_past_gamma_dot_tau_one_half():
    """Co-rotational, constant τ, η = 0: σ = Kx/(1 + 4x²), x = γ̇τ (U1), falls for x > ½."""
    mat = {"eta": 0.0, "corotational": True, "relaxation": {"law": "constant", "tau": 1.0}}
    protocol = [{"until": 1.0, "value": 0.2}, {"until": 2.0, "value": 2.0}]
    notes = decreasing_branch_notes(case_from_dict(_case(mat, {"protocol": protocol})))
    slope = 10.0 * (1.0 - 16.0) / 17.0**2  # K(1 − 4x²)/(1 + 4x²)² at x = 2
    assert len(notes) == 1 and f"{slope:.3g}" in notes[0]
    assert "γ̇ = 0.2 " not in notes[0]


def test_a_slow_ramp_past_the_stress_peak_is_reported_where_the_flow_curve_peaks():
    """A slow ramp γ̇ = 0.01t keeps the co-rotational Maxwell material near its steady state, so σ
    starts to fall where the flow curve peaks: (1 − 4x²)/(1 + 4x²)² + η/(Kτ) = 0, x = γ̇τ ≈ 0.5005."""
    mat = {
        "K": 1.0,
        "eta": 0.001,
        "corotational": True,
        "relaxation": {"law": "constant", "tau": 1.0},
    }
    drive = {"protocol": [{"ramp_to": 2.0, "until": 200.0}], "initial_value": 0.0}
    raw = _case(mat, drive, t_end=200.0)
    raw["output"] = {"times": {"count": 401}}
    fin = uniform.solve(case_from_dict(raw), Recorder())
    found = fin.extra["homogeneous_unstable"]
    x = 0.5
    for _ in range(50):  # the flow curve's maximum, by fixed-point iteration
        x = math.sqrt((1.0 + 0.001 * (1.0 + 4.0 * x * x) ** 2) / 4.0)
    assert found["gamma_dot_from"] == pytest.approx(x, abs=0.01)
    assert found["t_to"] == pytest.approx(200.0) and found["sigma_to"] < found["sigma_from"]
    assert "dσ/dγ̇ < 0" in found["warning"]


def test_a_start_up_overshoot_at_a_held_rate_is_not_softening():
    """The paper's Fig. 4 overshoot: σ falls after its peak but the rate does not rise."""
    mat = {"K": 1.0, "eta": 0.0, "relaxation": {"law": "power", "n": 1.0, "lambda": 10.0}}
    raw = _case(mat, {"value": 2.0}, t_end=3.0)
    raw["initial"] = {"eps_e": 0.1, "T_m": 1.0}
    raw["material"]["meso"] = {"r_m": 3.0}
    fin = uniform.solve(case_from_dict(raw), Recorder())
    assert "homogeneous_unstable" not in fin.extra


def test_the_watch_ignores_oscillations_and_stress_control():
    osc = case_from_dict(_case(HB, {"oscillation": {"amplitude": 1.0, "omega": 1.0}}))
    stress = case_from_dict(_case(HB, {"control": "stress", "value": 3.0}))
    for case in (osc, stress):
        w = SofteningWatch(case)
        for t, gd, sig in ((0.0, 0.1, 2.0), (1.0, 0.2, 1.0), (2.0, 0.3, 0.5)):
            w.see(t, gd, sig)
        assert w.report() is None
    w = SofteningWatch(case_from_dict(_case(HB, {"value": 1.0})))
    for t, gd, sig in ((0.0, 0.1, 2.0), (1.0, 0.2, 1.0), (2.0, 0.3, 1.5), (3.0, 0.4, 1.2)):
        w.see(t, gd, sig)
    rep = w.report()
    assert (rep["t_from"], rep["t_to"]) == (0.0, 1.0)  # the first unbroken fall only


def test_a_rate_jump_during_an_overshoot_decay_is_not_softening():
    """QA 13b MED-2: the overshoot material (η = 0, σ_steady = K/λ at every rate: a flat flow curve)
    stepped from γ̇ = 2 to 2.5 on an output frame while its start-up overshoot decayed: the frames
    before and at the jump showed σ lower and γ̇ higher, and the run was called unstable."""
    mat = {"K": 1.0, "eta": 0.0, "relaxation": {"law": "power", "n": 1.0, "lambda": 10.0}}
    drive = {"protocol": [{"until": 0.3, "value": 2.0}, {"until": 3.0, "value": 2.5}]}
    raw = _case(mat, drive, t_end=3.0, rtol=1e-10, atol=1e-13)
    raw["initial"] = {"eps_e": 0.1, "T_m": 1.0}
    raw["material"]["meso"] = {"r_m": 3.0}
    raw["output"] = {"times": {"every": 0.1}}
    rec = Recorder()
    fin = uniform.solve(case_from_dict(raw), rec)
    sig = {round(f.t, 9): f.scalars["sigma"] for f in rec.frames}
    assert sig[0.3] < sig[0.2]  # the situation: σ fell across the jump frame
    assert "homogeneous_unstable" not in fin.extra
