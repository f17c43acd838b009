"""run_analysis(): dispatch on case.analysis; degenerate profiles give {"error"} instead of raising."""

from __future__ import annotations

import math

import numpy as np

from tegap.analysis import run_analysis
from tegap.config.schema import (
    Analysis,
    BandWidth,
    Case,
    DecayLength,
    Density,
    Drive,
    Gap,
    Material,
    Meso,
    Moduli,
    Oscillation,
    Profile,
    Relaxation,
    Time,
    Wave,
)
from tegap.results import Frame


def _case(analysis, oscillation=None, density=None):
    mat = Material(
        K=1.0,
        eta=0.02,
        relaxation=Relaxation(law="hybrid", lambda1=10.0, T0=0.05),
        meso=Meso(r_m=1.0, D=1.0),
        density=density,
    )
    drive = Drive(control="rate", oscillation=oscillation) if oscillation else Drive(value=1.0)
    return Case(
        name="t",
        material=mat,
        drive=drive,
        time=Time(t_end=1.0),
        gap=Gap(L=10.0),
        analysis=analysis,
    )


def _band_frame(t=1.0):
    y = np.linspace(0, 10, 101)
    gd = np.where(y > 6.0, 1.0, np.exp(-(6.0 - y) / 1.5))
    T = np.where(y > 6.0, 1.0, np.exp(-(6.0 - y) / 3.0))
    return Frame(
        t=t,
        scalars={"wall_velocity": 2 * 4.0, "wall_stress": 0.12},
        y_nodes=y,
        point_data={"gamma_dot": gd, "T_m": T},
    )


def test_dispatch_band_and_decay_with_config_interface():
    dens = Density(profile=Profile(type="step", y0=6.0, left=1.0, right=0.0))
    case = _case(
        Analysis(band_width=BandWidth(), decay_length=DecayLength(window=(0.5, 5.0))),
        density=dens,
    )
    out = run_analysis(case, [_band_frame()])
    assert set(out) == {"band_width", "decay_length"}
    assert math.isclose(out["band_width"]["sigma"], 0.12)
    assert math.isclose(out["decay_length"]["length"], 3.0, rel_tol=1e-9)
    assert out["decay_length"]["interface"] == 6.0


def test_dispatch_errors_do_not_raise():
    y = np.linspace(0, 10, 11)
    flat = Frame(t=1.0, scalars={}, y_nodes=y, point_data={"gamma_dot": np.zeros(11)})
    case = _case(Analysis(band_width=BandWidth(), wave=Wave(), moduli=Moduli()))
    out = run_analysis(case, [flat])
    assert out["band_width"]["d"] is None and "no flow" in out["band_width"]["reason"]
    assert "oscillation" in out["wave"]["error"]
    assert "error" in out["moduli"]
    assert "error" in run_analysis(case, [])["band_width"]
    assert run_analysis(_case(Analysis()), [flat]) == {}


def test_dispatch_wave_and_moduli_in_gap():
    omega, L = 2.0, 10.0
    y = np.linspace(0, L, 101)
    t = np.linspace(0, 10 * math.pi, 201)  # 10 periods
    G1, G2, g0 = 0.8, 0.3, 0.01
    frames = []
    for tk in t:
        s = L - y
        v = np.exp(-s / 2.0) * np.cos(omega * tk - 0.5 * s)
        # V(t) = 2L γ̇(t), γ = g0 sin ωt
        V = 2 * L * g0 * omega * math.cos(omega * tk)
        sig = g0 * (G1 * math.sin(omega * tk) + G2 * math.cos(omega * tk))
        frames.append(
            Frame(
                t=tk,
                scalars={"wall_velocity": V, "wall_stress": sig},
                y_nodes=y,
                point_data={"v": v},
            )
        )
    osc = Oscillation(amplitude=1.0, omega=omega)
    out = run_analysis(_case(Analysis(wave=Wave(), moduli=Moduli()), oscillation=osc), frames)
    assert math.isclose(out["wave"]["decay_length"], 2.0, rel_tol=1e-6)
    assert math.isclose(out["wave"]["phase_speed"], omega / 0.5, rel_tol=1e-6)
    assert math.isclose(out["moduli"]["G1"], G1, rel_tol=1e-9)
    assert math.isclose(out["moduli"]["G2"], G2, rel_tol=1e-9)


def test_a_failed_analysis_keeps_its_interface_keys_with_null():
    """QA 14a MED-1: a failed measurement left only {"error": …}, so a sweep's columns were ragged
    and INTERFACE.md's keys were missing. Now the keys are there with null, plus a reason (README:
    'a result that means nothing keeps its keys with the number null and a reason')."""
    from tegap.analysis.dispatch import CONTRACT_KEYS
    from tegap.config import case_from_dict

    raw = {
        "name": "an2",
        "material": {
            "K": 1.0,
            "eta": 0.02,
            "rho": 1.0,
            "relaxation": {"law": "constant", "tau": 1.0},
            "meso": {"r_m": 1.0},
        },
        "drive": {"control": "rate", "oscillation": {"amplitude": 0.1, "omega": 1.0}},
        "gap": {"L": 1.0, "elements": 4},
        "time": {"t_end": 20.0},
        "analysis": {"band_width": {}, "decay_length": {"field": "T_m"}, "wave": {}, "moduli": {}},
    }
    out = run_analysis(case_from_dict(raw), [])
    for section, keys in CONTRACT_KEYS.items():
        entry = out[section]
        assert entry["reason"] and entry["error"] == entry["reason"]
        for k in keys:
            assert k in entry
    assert out["decay_length"]["field"] == "T_m" and out["decay_length"]["length"] is None
    assert out["moduli"]["G1"] is None and out["band_width"]["d"] is None


def test_a_failed_run_keeps_the_analyses_it_was_asked_for(tmp_path):
    """QA 14b: a run that failed wrote `analysis: {}` though the case asked for analyses; now each
    requested section has its INTERFACE.md keys with null and the reason."""
    import json

    import pytest

    from tegap.config import case_from_dict
    from tegap.errors import RunFailure
    from tegap.run import run_case
    from tests.unit.test_gap_events import _cold_start

    raw = _cold_start(1e-30) | {"solver": "gap", "analysis": {"band_width": {}}}
    with pytest.raises(RunFailure):  # QA 10b's cold start at θ_reg = 1e-30: no consistent start
        run_case(case_from_dict(raw), tmp_path / "a", quiet=True)
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    bw = s["analysis"]["band_width"]
    assert s["status"] == "failed" and bw["d"] is None and "failed" in bw["reason"]
    assert set(s["analysis"]) == {"band_width"}
