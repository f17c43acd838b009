"""Analyses that must say when they do not apply or are doubtful (null + "reason", or "warning").

Synthetic Frames with closed-form expectations (step and tanh profiles, pure harmonics)."""

from __future__ import annotations

import numpy as np
import pytest

from tegap.analysis import band_width, decay_length, moduli, moduli_from_rate, run_analysis, wave
from tegap.config.schema import (
    Analysis,
    Case,
    Drive,
    Gap,
    Material,
    Meso,
    Moduli,
    Oscillation,
    Relaxation,
    Time,
)
from tegap.results import Frame


def _gap(y, gd, V=None, sigma=None):
    scalars = {}
    if V is not None:
        scalars["wall_velocity"] = V
    if sigma is not None:
        scalars["wall_stress"] = sigma
    return Frame(t=1.0, scalars=scalars, y_nodes=y, point_data={"gamma_dot": gd})


# --- band_width: two bands -------------------------------------------------------------------


def test_two_wall_bands_total_width_solid_rate_and_lever_rule():
    # bands [0, 17] and [83, 100] at γ̇_B, solid between at γ̇_S: ∫γ̇ dy = γ̇_B·34 + γ̇_S·66 = V/2
    L, gB, gS = 100.0, 0.6, 1e-3
    y = np.linspace(0.0, L, 10001)
    gd = np.where((y < 17.0) | (y > 83.0), gB, gS)
    V = 2.0 * (gB * 34.0 + gS * 66.0)
    res = band_width(_gap(y, gd, V=V, sigma=0.12))
    assert res["n_bands"] == 2
    assert res["d"] == pytest.approx(34.0, abs=0.02)
    assert res["bands"] == [
        [0.0, pytest.approx(17.0, abs=0.01)],
        [pytest.approx(83.0, abs=0.01), L],
    ]
    assert res["gamma_dot_solid"] == pytest.approx(gS, rel=1e-9)  # not averaged over the other band
    assert res["gamma_dot_band"] == pytest.approx(gB, rel=1e-9)
    assert res["d_lever"] == pytest.approx(34.0, rel=1e-3)
    assert res["interfaces"] == [pytest.approx(17.0, abs=0.01), pytest.approx(83.0, abs=0.01)]


def test_band_and_mid_gap_band_keep_the_maximum_as_band():
    # a faster mid-gap band [40, 50] and a slower wall band [90, 100]: `band` is the maximum's
    L, g1, g2, gS = 100.0, 1.0, 0.7, 0.01
    y = np.linspace(0.0, L, 10001)
    gd = np.where((y > 40.0) & (y < 50.0), g1, np.where(y > 90.0, g2, gS))
    V = 2.0 * (g1 * 10.0 + g2 * 10.0 + gS * 80.0)
    res = band_width(_gap(y, gd, V=V))
    assert res["band"] == [pytest.approx(40.0, abs=0.01), pytest.approx(50.0, abs=0.01)]
    assert res["y_interface"] == [pytest.approx(40.0, abs=0.01), pytest.approx(50.0, abs=0.01)]
    assert res["d"] == pytest.approx(20.0, abs=0.02)
    assert res["gamma_dot_solid"] == pytest.approx(gS, rel=1e-9)
    # γ̇_B: core-length weighted mean, cores 5 (mid band, both edges interior) and 7.5 (wall band)
    assert res["gamma_dot_band"] == pytest.approx((5.0 * g1 + 7.5 * g2) / 12.5, rel=1e-3)


# --- band_width: no band ---------------------------------------------------------------------


def test_rest_under_stress_is_no_flow_with_a_reason():
    # at rest under σ = 0.04 (η = 0.02: viscous rate scale 2): max|γ̇| ~ 1e-14 is round-off
    y = np.linspace(0.0, 100.0, 101)
    gd = 1e-14 * np.abs(np.sin(0.3 * y)) + 1e-19
    res = band_width(_gap(y, gd, V=-1.5e-13, sigma=0.04), eta=0.02, rtol=1e-7)
    assert res["d"] is None and res["d_lever"] is None and res["gamma_dot_band"] is None
    assert res["reason"].startswith("no flow: max|γ̇|")
    assert "round-off of the drive's rate" in res["reason"]
    assert res["sigma"] == 0.04 and res["n_bands"] == 0


def test_zero_rate_is_no_flow_with_a_reason():
    y = np.linspace(0.0, 1.0, 11)
    res = band_width(_gap(y, np.zeros(11)))
    assert res["d"] is None and "no flow" in res["reason"]


def test_slow_but_resolved_flow_is_a_band():
    # rate control V = 40 over L = 100 (scale V/2L = 0.2), rtol 1e-7: a band at 1e-5 is resolved
    y = np.linspace(0.0, 100.0, 1001)
    gd = np.where(y > 70.0, 1e-5, 1e-9)
    res = band_width(_gap(y, gd, V=40.0), eta=0.02, rtol=1e-7)
    assert res["d"] == pytest.approx(30.0, abs=0.1)
    assert "reason" not in res and "homogeneous" not in res


def test_band_filling_the_gap_is_homogeneous():
    y = np.linspace(0.0, 100.0, 101)
    res = band_width(_gap(y, np.full(101, 0.2), V=40.0, sigma=0.0042), eta=0.02)
    assert res["d"] == pytest.approx(100.0)  # kept
    assert res["homogeneous"] is True
    assert "homogeneous" in res["warning"]


def test_low_contrast_band_is_homogeneous():
    # threshold 0.99 on a 2 % ramp: a "band" at 0.2037 next to a "solid" at 0.1998
    y = np.linspace(0.0, 100.0, 1001)
    gd = 0.1998 + (0.2037 - 0.1998) * np.clip((y - 94.0) / 2.0, 0.0, 1.0)
    res = band_width(_gap(y, gd, V=40.0), threshold=0.99, eta=0.02)
    assert res["gamma_dot_band"] / res["gamma_dot_solid"] < 1.02
    assert res["homogeneous"] is True
    assert "factor 1.02 < 2" in res["warning"]


def test_contrasted_band_is_not_flagged():
    y = np.linspace(0.0, 100.0, 1001)
    gd = np.where(y > 67.7, 0.62, 7e-8)
    res = band_width(_gap(y, gd, V=40.0, sigma=0.12), eta=0.02, rtol=1e-6)
    assert "homogeneous" not in res and "warning" not in res and "reason" not in res


# --- decay_length ----------------------------------------------------------------------------


def _tm(y, T):
    return Frame(t=1.0, scalars={}, y_nodes=y, point_data={"T_m": T})


def test_constant_field_has_no_decay_length():
    # T_m = 0.5 with a 1e-12 tilt (round-off): the old fit gave a length ~ 1e13
    y = np.linspace(0.0, 100.0, 201)
    T = 0.5 * (1.0 - 1e-12 * (50.0 - y))
    res = decay_length(_tm(y, T), side="lower", interface=50.0)
    assert res["length"] is None
    assert "constant" in res["reason"] and "does not decay" in res["reason"]
    assert res["fit_window"] == [0.0, 25.0] and res["field"] == "T_m"


def test_symmetric_dip_is_not_exponential_warning():
    # the window s ∈ [0, 15] from y_i = 10 reaches the second interface at y = 30:
    # T = e^{−(y−10)/2} + e^{−(30−y)/2} is a cosh, not an exponential
    y = np.linspace(10.0, 30.0, 401)
    T = np.exp(-(y - 10.0) / 2.0) + np.exp(-(30.0 - y) / 2.0)
    res = decay_length(_tm(y, T), side="upper", interface=10.0, window=(0.0, 15.0))
    assert res["r2"] < 0.99
    assert res["length"] is not None
    assert f"r2 = {res['r2']:.4g}" in res["warning"] and "not exponential" in res["warning"]


def test_exponential_has_no_warning_and_small_variation_still_fits():
    # a genuine decay with a 1e-4 relative variation over the window: fitted, no warning
    y = np.linspace(0.0, 100.0, 1001)
    ell = 2e5
    T = np.exp(-(80.0 - y) / ell)
    res = decay_length(_tm(y, T), side="lower", interface=80.0, window=(0.0, 20.0))
    assert res["length"] == pytest.approx(ell, rel=1e-6)
    assert "warning" not in res and "reason" not in res


# --- wave ------------------------------------------------------------------------------------

OMEGA, LW = 2.0, 16.0


def _wave_frames(A_of_y, y, noise=0.0, periods=4):
    """v(y, t) = Re[A(y) e^{−iωt}] at 32 samples a period, plus deterministic noise of rms `noise`."""
    t = np.linspace(0.0, periods * 2 * np.pi / OMEGA, 32 * periods + 1)
    A = A_of_y(y)
    rng = np.random.default_rng(7)
    frames = []
    for tk in t:
        v = np.real(A * np.exp(-1j * OMEGA * tk)) + noise * rng.standard_normal(y.size)
        frames.append(Frame(t=float(tk), scalars={}, y_nodes=y, point_data={"v": v}))
    return frames


def _damped(ell, q_re, a0=0.01):
    return lambda y: a0 * np.exp(-(LW - y) / ell) * np.exp(1j * q_re * (LW - y))


def test_wave_window_in_the_noise_is_null_with_reason():
    # overdamped: ℓ = 0.1, the true |A| over y ≤ 8 is < 1e-36; the record holds 1e-7 noise
    y = np.linspace(0.0, LW, 241)
    frames = _wave_frames(_damped(0.1, 4.7), y, noise=1e-7)
    res = wave(frames, OMEGA, window=(0.0, 8.0), rtol=1e-6)
    assert res["decay_length"] is None and res["phase_speed"] is None
    assert "noise floor" in res["reason"]
    assert res["noise_floor"] == pytest.approx(1e3 * 1e-6 * 0.01, rel=1e-4)


def test_wave_noise_tail_is_left_out_of_the_fit():
    # Eq. (62) telegraph values of K = 2, ρ = 1, τ = 0.05, ω = 2: q = 4.7010 + 4.2544i
    q = complex(4.701037251739426, 4.254380241849779)
    y = np.linspace(0.0, LW, 241)
    frames = _wave_frames(lambda yy: 0.01 * np.exp(1j * q * (LW - yy)), y, noise=1e-7)
    res = wave(frames, OMEGA, window=(8.0, 16.0), rtol=1e-6)
    assert res["decay_length"] == pytest.approx(1.0 / q.imag, rel=2e-3)
    assert res["phase_speed"] == pytest.approx(OMEGA / q.real, rel=2e-3)
    assert res["window_fitted"][1] == LW and res["window_fitted"][0] > 13.0
    assert "noise floor" in res["warning"]


def test_standing_wave_warns_on_r2():
    # A = cos(k (L − y)): a standing wave with a node at L − y = π/(2k); no travelling wave
    y = np.linspace(0.0, LW, 321)
    k = np.pi / 8.0
    frames = _wave_frames(lambda yy: 0.01 * np.cos(k * (LW - yy)) + 0j, y)
    res = wave(frames, OMEGA, window=(2.0, 14.0), rtol=1e-6)
    assert res["amplitude_fit_r2"] < 0.99
    assert f"amplitude_fit_r2 = {res['amplitude_fit_r2']:.4g} < 0.99" in res["warning"]


def test_travelling_wave_has_no_warning():
    y = np.linspace(0.0, LW, 241)
    frames = _wave_frames(_damped(2.0, 2.0), y)
    res = wave(frames, OMEGA, window=(8.0, 16.0), rtol=1e-6)
    assert res["decay_length"] == pytest.approx(2.0, rel=1e-6)
    assert res["phase_speed"] == pytest.approx(1.0, rel=1e-6)
    assert "warning" not in res and "window_fitted" not in res


# --- moduli ----------------------------------------------------------------------------------

W = 1.0  # ω


def _osc(periods, n_per=64):
    return np.linspace(0.0, periods * 2 * np.pi / W, int(periods * n_per) + 1)


def test_moduli_warn_not_periodic_yet_with_both_periods_numbers():
    # σ = γ₀[G′ sin + G″ cos](1 + e^{−t/20}): a start-up transient still in the window; the
    # envelope changes by e^{−t/20}(1 − e^{−2π/20}) ≈ 0.27·e^{−t/20} ≫ 1 % from one period to the next
    G1, G2, g0 = 50.0, 56.0, 0.7
    t = _osc(4)
    env = 1.0 + np.exp(-t / 20.0)
    g = g0 * np.sin(W * t)
    s = g0 * (G1 * np.sin(W * t) + G2 * np.cos(W * t)) * env
    res = moduli(t, g, s, W, periods=4)
    assert "not periodic yet" in res["warning"]
    p = res["periodicity"]
    assert p["rel_diff"] > 0.01
    assert f"{p['G1_last_period']:.4g}" in res["warning"]
    assert f"{p['G1_earlier_period']:.4g}" in res["warning"]


def test_moduli_periodic_signal_has_no_warning_and_third_harmonic_ratio():
    G1, G2, g0, a3 = 50.0, 56.0, 0.1, 0.2
    t = _osc(4)
    g = g0 * np.sin(W * t)
    s1 = g0 * (G1 * np.sin(W * t) + G2 * np.cos(W * t))
    I1 = g0 * np.hypot(G1, G2)
    for ratio, warned in ((0.01, False), (a3, True)):
        s = s1 + ratio * I1 * np.sin(3 * W * t + 0.3)
        res = moduli(t, g, s, W, periods=4)
        assert res["G1"] == pytest.approx(G1, rel=1e-9)
        assert res["G2"] == pytest.approx(G2, rel=1e-9)
        assert res["I3_I1"] == pytest.approx(ratio, rel=1e-9)
        assert ("warning" in res) is warned
        if warned:
            assert "I3/I1 = 0.2 > 0.05: nonlinear response" in res["warning"]


def test_moduli_floor_to_whole_periods():
    # a strong 3rd harmonic leaks into the first over 3.3 periods; over 3 whole periods it does not
    G1, G2, g0 = 17.5, 29.9, 2.0
    t = _osc(20)
    rate = g0 * W * np.cos(W * t)
    s = g0 * (G1 * np.sin(W * t) + G2 * np.cos(W * t)) + 8.0 * np.sin(3 * W * t + 1.0)
    res = moduli_from_rate(t, rate, s, W, periods=3.3)
    assert res["periods_used"] == 3
    assert res["G1"] == pytest.approx(G1, rel=1e-9)
    assert res["G2"] == pytest.approx(G2, rel=1e-9)
    assert "3.3 periods floored to 3 whole periods" in res["warning"]


def _gap_case():
    mat = Material(
        K=1.0,
        eta=0.02,
        relaxation=Relaxation(law="hybrid", lambda1=10.0, T0=0.05),
        meso=Meso(r_m=1.0, D=1.0),
    )
    return Case(
        name="t",
        solver="gap",
        material=mat,
        drive=Drive(control="rate", oscillation=Oscillation(amplitude=1.0, omega=W)),
        gap=Gap(L=10.0),
        time=Time(t_end=1.0),
        analysis=Analysis(moduli=Moduli(periods=2)),
    )


def _gap_frames(spread):
    """γ̇(y, t) = γ̇₀(1 − spread·y/L) cos ωt on the nodes; V = 2∫γ̇dy; σ_wall from G′ = 0.8, G″ = 0.3."""
    L, g0 = 10.0, 0.01
    y = np.linspace(0.0, L, 51)
    prof = 1.0 - spread * y / L
    mean = float(np.mean(1.0 - spread * y / L))
    frames = []
    for tk in _osc(6):
        gd = g0 * W * prof * np.cos(W * tk)
        V = 2 * L * g0 * W * mean * np.cos(W * tk)
        sig = g0 * mean * (0.8 * np.sin(W * tk) + 0.3 * np.cos(W * tk))
        frames.append(
            Frame(
                t=float(tk),
                scalars={"wall_velocity": V, "wall_stress": sig},
                y_nodes=y,
                point_data={"gamma_dot": gd},
            )
        )
    return frames


def test_gap_moduli_warn_when_the_shear_is_not_homogeneous():
    out = run_analysis(_gap_case(), _gap_frames(0.5))["moduli"]
    assert out["gamma_dot_amplitude_spread"] == pytest.approx(0.5, rel=1e-9)
    assert "not homogeneous across the gap" in out["warning"]
    out_h = run_analysis(_gap_case(), _gap_frames(0.0))["moduli"]
    assert out_h["gamma_dot_amplitude_spread"] == pytest.approx(0.0, abs=1e-9)
    assert "warning" not in out_h
    assert out_h["G1"] == pytest.approx(0.8, rel=1e-9)


# --- flow curve: decreasing branch -----------------------------------------------------------


def test_flow_curve_flags_the_decreasing_branch():
    from tegap.uniform.flowcurve import _checks

    # σ(γ̇) = γ̇/(1 + γ̇²) + 0.02 γ̇ falls where 1 − γ̇² + 0.02(1 + γ̇²)² < 0, i.e. between the roots
    # γ̇² = (0.96 ∓ √0.84)/0.04; with both extrema among the rates the flagged points are exactly those
    # in [lo, hi]
    lo, hi = (np.sqrt((0.96 + sgn * np.sqrt(0.84)) / 0.04) for sgn in (-1.0, 1.0))
    rates = np.sort(np.concatenate((np.geomspace(0.1, 20.0, 25), [lo, hi])))
    rows = [{"gamma_dot": g, "sigma": g / (1 + g * g) + 0.02 * g} for g in rates]
    out = _checks(rows[::-1], [0.0] * len(rows), "steady")  # the order of the rates does not matter
    falling = out["decreasing_branch"]
    expected = [g for g in rates if lo <= g <= hi]
    assert falling["gamma_dot"] == pytest.approx(expected)
    assert falling["points"] == len(expected)
    assert falling["gamma_dot_range"] == [pytest.approx(lo), pytest.approx(hi)]
    assert "decreasing branch" in out["warning"]
    mono = [{"gamma_dot": g, "sigma": 0.1 + 0.02 * g} for g in rates]
    assert "decreasing_branch" not in _checks(mono, [0.0] * len(rows), "steady")


def test_moduli_from_one_whole_period_say_periodicity_was_not_checked():
    """QA 7d: a record of 1.2 periods (1 whole) gave G′, G″ with no periodicity block and no word
    that periodicity could not be checked. A pure harmonic: G = σ̂/γ̂ = 3 + 2i exactly (Eq. (50) form)."""
    omega = 2.0
    t = np.linspace(0.0, 1.2 * 2 * np.pi / omega, 400)
    strain = 0.1 * np.sin(omega * t)
    stress = 0.1 * (3.0 * np.sin(omega * t) + 2.0 * np.cos(omega * t))
    out = moduli(t, strain, stress, omega, periods=1.0)
    assert out["G1"] == pytest.approx(3.0, rel=1e-6) and out["G2"] == pytest.approx(2.0, rel=1e-6)
    assert "periodicity" not in out
    assert "periodicity not checked" in out["warning"]
