"""The four gap phenomena of MODEL.md §4 (S1–S4) from the shipped cases, against `analytic_gap`.

* S1 shear band (paper Fig. 7): wall stress = σ* (equal area) to 0.2%, band rate = γ̇_F to 2% (bands
  wider than 6ℓ_F),
  d = V/(2γ̇_F) within a few healing lengths for three V, d linear in V (slope 1/(2γ̇_F) to 2%).
* S2 nonlocal fluidization (Eq. (cr1)): T_m decays with 2ℓ_θ to 2% (θ with ℓ_θ), not with the paper's ξ_m.
* S3 narrow band (Eq. (cr2)): the selected stress meets k tan(kW/2) = q within 3% for two widths W.
* S4 damped shear wave (Eq. (62)): decay length 1/Im q to 2%, phase speed ω/Re q to 1%, at ωτ = 1
  where Eq. (62)'s 2cτ is 9% off.

Runs are the shipped case files with small overrides (fewer outputs, shorter times), a few seconds each.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from pathlib import Path

import numpy as np
import pytest

from tegap import gap
from tegap.analysis import decay_length, run_analysis
from tegap.config import load_case
from tegap.model import analytic_gap as ag
from tegap.results import Recorder

CASES = Path(__file__).resolve().parents[2] / "cases" / "gap"


@functools.cache
def _run(name: str, overrides: tuple[str, ...]):
    """(case, frames, analysis) of a case file without its sweep (cached within the session)."""
    case = load_case(CASES / name, overrides=list(overrides))
    case = dataclasses.replace(case, sweep=None)
    rec = Recorder()
    gap.solve(case, rec)
    return case, rec.frames, run_analysis(case, rec.frames)


# ---------------------------------------------------------------------------------------------- S1
S1_V = (24.0, 40.0, 64.0)


def _s1(V: float):
    return _run(
        "shear-band-width.yaml",
        (f"drive.value={V}", "time.t_end=400.0", "output.times={count: 5}", "output.vtu=false"),
    )


def _s1_ref(case):
    m = case.material
    r = m.relaxation
    return ag.shear_band(40.0, m.K, m.eta, r.lambda1, r.T0, m.meso.D, m.meso.r_m, m.meso.f)


@pytest.mark.parametrize("V", S1_V)
def test_s1_band_stress_rate_width(V: float):
    case, frames, an = _s1(V)
    ref = _s1_ref(case)
    bw = an["band_width"]
    assert bw["n_bands"] == 1, bw
    assert abs(bw["sigma"] / ref["sigma_star"] - 1) < 2e-3, (bw["sigma"], ref["sigma_star"])
    # the band's plateau rate (at the moving wall) is γ̇_F once the band is wider than ~6 healing
    # lengths ℓ_F (MODEL.md S1: narrower bands do not reach γ̇_F; V = 24, d ≈ 4ℓ_F, is 2.5% low)
    if ag.band_width(V, ref["gamma_dot_F"]) > 6.0 * ref["ell_F"]:
        assert abs(bw["gamma_dot_max"] / ref["gamma_dot_F"] - 1) < 2e-2, bw
    else:
        assert bw["gamma_dot_max"] < ref["gamma_dot_F"], bw
    # the solid is at rest
    assert bw["gamma_dot_solid"] < 1e-3 * ref["gamma_dot_F"], bw
    # d = V/(2γ̇_F) plus an interface offset of a few healing lengths ℓ = sqrt(D/r_m)
    d_ref = ag.band_width(V, ref["gamma_dot_F"])
    assert 0.0 < bw["d"] - d_ref < 3.0 * ref["ell"], (bw["d"], d_ref)


def test_s1_band_width_linear_in_V():
    ds = []
    for V in S1_V:
        case, _, an = _s1(V)
        ds.append(an["band_width"]["d"])
    ref = _s1_ref(case)
    slope, _ = np.polyfit(S1_V, ds, 1)
    assert abs(slope * 2 * ref["gamma_dot_F"] - 1) < 2e-2, (slope, 1 / (2 * ref["gamma_dot_F"]))


# ---------------------------------------------------------------------------------------------- S2
def _s2():
    return _run("nonlocal-fluidization.yaml", ("time.t_end=60.0", "output.times={count: 4}"))


def _s2_ref(case):
    m = case.material
    lam_S = dict(m.density.lambda1.table)[1.0]
    return ag.nonlocal_decay(case.drive.value, m.K, lam_S, m.meso.D, m.meso.r_m, m.meso.f)


def test_s2_Tm_decays_with_twice_ell_theta_not_xi_m():
    case, frames, an = _s2()
    nd = _s2_ref(case)
    dl = an["decay_length"]
    assert dl["side"] == "lower" and dl["r2"] > 0.999, dl
    assert abs(dl["length"] / nd.ell_T - 1) < 2e-2, (dl["length"], nd.ell_T)
    # the paper's ξ_m (Eq. (cr1)) is √2 shorter: the measurement must tell them apart
    assert abs(dl["length"] / nd.xi_m - 1) > 0.2, (dl["length"], nd.xi_m)


def test_s2_theta_decays_with_ell_theta():
    case, frames, an = _s2()
    nd = _s2_ref(case)
    th = decay_length(frames[-1], field="theta", side="lower", window=(3.0, 12.0), interface=30.0)
    assert abs(th["length"] / nd.ell_theta - 1) < 2e-2, (th["length"], nd.ell_theta)


# ---------------------------------------------------------------------------------------------- S3
def _s3(W: float):
    y1, y2 = 20.0 - W / 2, 20.0 + W / 2
    return _run(
        "narrow-band.yaml",
        (
            f"material.density.profile.y1={y1}",
            f"material.density.profile.y2={y2}",
            f"initial.T_m.y1={y1}",
            f"initial.T_m.y2={y2}",
            "gap.elements=160",
            "time.t_end=250.0",
            "output.times={count: 6}",
        ),
    )


def _s3_ref(case):
    m = case.material
    p = m.density.profile
    lam = dict(m.density.lambda1.table)
    return ag.narrow_band_stress(p.y2 - p.y1, m.K, lam[0.0], m.K, lam[1.0], m.meso.D, m.meso.r_m)


@pytest.mark.parametrize("W", (4.0, 6.0))
def test_s3_selected_stress_meets_narrow_band_condition(W: float):
    case, frames, an = _s3(W)
    sig = frames[-1].scalars["wall_stress"]
    sig_c = _s3_ref(case)
    assert abs(sig / sig_c - 1) < 3e-2, (sig, sig_c)
    # the band stays the region's width, not the paper's layer thickness πξ̂_m (> 2W here)
    m = case.material
    xi = ag.narrow_band_xi_hat(sig_c, m.K, dict(m.density.lambda1.table)[0.0], m.meso.D, m.meso.r_m)
    d = an["band_width"]["d"]
    assert abs(d - W) < 0.25 * W < xi["pi_xi_hat"] - W, (d, W, xi)


def test_s3_stress_follows_the_width():
    """σ(W = 4) − σ(W = 6) as the condition predicts (to 10%): the stress is selected by W."""
    (c4, f4, _), (c6, f6, _) = _s3(4.0), _s3(6.0)
    meas = f4[-1].scalars["wall_stress"] - f6[-1].scalars["wall_stress"]
    pred = _s3_ref(c4) - _s3_ref(c6)
    assert pred > 0 and abs(meas / pred - 1) < 0.1, (meas, pred)


def test_s3_small_viscosity_limit():
    """S3 holds for η → 0: at η = 0.00125 (K/η = 800) the band's σ is within 0.1% of the condition.
    At atol 1e-13 this rate-controlled case fails at t = 52.65 ("convergence tests failed", field v:
    IDA's error test on the algebraic v, `tegap.gap.tolerances.atol_vector`; black-box QA round 4);
    README names the remedies, of which atol 1e-11 is used here."""
    from tegap.config import case_from_dict

    W, L = 8.0, 48.0
    band = {"type": "band", "y1": 20.0, "y2": 20.0 + W}
    case = case_from_dict(
        {
            "name": "s3-small-eta",
            "material": {
                "K": 1.0,
                "eta": 0.00125,
                "corotational": False,
                "relaxation": {"law": "power", "n": 1.0, "lambda": 10.0, "theta_reg": 1e-12},
                "meso": {"r_m": 0.5, "D": 2.0},
                "density": {
                    "mode": "frozen",
                    "profile": {**band, "inside": 0.0, "outside": 1.0},
                    "lambda1": {"law": "table", "values": {0.0: 25.0, 1.0: 10.0}},
                },
            },
            "gap": {"L": L, "elements": 192},
            "drive": {"control": "rate", "value": 0.2},
            "initial": {"T_m": {**band, "inside": 0.02, "outside": 0.0}},
            "time": {"t_end": 600.0, "rtol": 1e-7, "atol": 1e-11},
            "output": {"times": {"list": [0.0, 600.0]}},
        }
    )
    rec = Recorder()
    gap.solve(case, rec)
    sig = rec.frames[-1].scalars["wall_stress"]
    sig_c = ag.narrow_band_stress(W, 1.0, 25.0, 1.0, 10.0, 2.0, 0.5)
    assert abs(sig / sig_c - 1) < 1e-3, (sig, sig_c)


# ---------------------------------------------------------------------------------------------- S4
def test_s4_decay_length_and_phase_speed():
    case, frames, an = _run(
        "shear-wave.yaml",
        (
            "drive.oscillation.omega=1.0",
            "drive.oscillation.periods=8",
            "gap.L=12.0",
            "gap.elements=160",
            "analysis.wave.window=[6.0, 12.0]",
            "output.times={count: 257}",
        ),
    )
    m = case.material
    om = case.drive.oscillation.omega
    ex = ag.shear_wave(om, m.K, m.rho, m.relaxation.tau, m.eta)
    wv = an["wave"]
    assert wv["direction"] == -1, wv  # from the moving wall at y = L into the gap
    assert abs(wv["decay_length"] / ex["decay_length"] - 1) < 2e-2, (wv, ex)
    assert abs(wv["phase_speed"] / ex["phase_speed"] - 1) < 1e-2, (wv, ex)
    # at ωτ = 1 Eq. (62)'s 2cτ is off by 9%: the measurement resolves that
    assert abs(wv["decay_length"] / ex["decay_length_eq62"] - 1) > 0.05
    assert math.isclose(ex["c"], math.sqrt(m.K / (2 * m.rho)))
