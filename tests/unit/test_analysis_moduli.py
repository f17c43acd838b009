"""moduli(): Fourier projection against constructed signals and the Jeffrey model, Eq. (50)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tegap.analysis import AnalysisError, moduli, moduli_from_rate


def test_constructed_signal_with_phase_drift_and_harmonic():
    omega, g0, G1, G2, phi = 3.0, 0.02, 5.0, 1.5, 0.7
    t = np.linspace(0.0, 10 * 2 * math.pi / omega, 1001)
    ph = omega * t + phi
    strain = 0.1 * t + g0 * np.sin(ph)  # a mean rate 0.1 plus the oscillation
    stress = 2.0 + g0 * (G1 * np.sin(ph) + G2 * np.cos(ph)) + 0.01 * np.sin(3 * ph)
    res = moduli(t, strain, stress, omega, periods=4)
    assert res["G1"] == pytest.approx(G1, rel=1e-8)
    assert res["G2"] == pytest.approx(G2, rel=1e-8)
    assert res["strain_amplitude"] == pytest.approx(g0, rel=1e-8)
    rate = 0.1 + g0 * omega * np.cos(ph)
    res_r = moduli_from_rate(t, rate, stress, omega, periods=4)
    assert res_r["G1"] == pytest.approx(G1, rel=1e-8)
    assert res_r["G2"] == pytest.approx(G2, rel=1e-8)


def test_jeffrey_model_eq50():
    K, eta, tau, omega, g0 = 2.0, 0.1, 0.8, 2.5, 0.01

    def rhs(t, e):  # Eq. (3a): ∂_t ε = γ̇ − ε/τ, γ = γ₀ sin ωt
        return [g0 * omega * math.cos(omega * t) - e[0] / tau]

    T = 2 * math.pi / omega
    t = np.linspace(0.0, 30 * T, 30 * 64 + 1)
    with np.errstate(under="ignore"):  # scipy's nextafter(0) underflows under seterr(all="raise")
        sol = solve_ivp(rhs, (0, t[-1]), [0.0], t_eval=t, rtol=1e-11, atol=1e-14, method="DOP853")
    rate = g0 * omega * np.cos(omega * t)
    stress = K * sol.y[0] + eta * rate
    res = moduli(t, g0 * np.sin(omega * t), stress, omega, periods=2)
    wt = omega * tau
    assert res["G1"] == pytest.approx(K * wt**2 / (1 + wt**2), rel=1e-6)
    assert res["G2"] == pytest.approx(K * wt / (1 + wt**2) + eta * omega, rel=1e-6)


def test_moduli_degenerate():
    t = np.linspace(0, 10, 100)
    with pytest.raises(AnalysisError):
        moduli(t, np.zeros(100), np.sin(t), 1.0)
    with pytest.raises(AnalysisError):
        moduli(t, np.full(100, np.nan), np.sin(t), 1.0)


def test_a_record_shorter_than_the_periods_asked_says_so():
    """G′, G″ of γ = γ₀ sin ωt, σ = G′γ + (G″/ω)γ̇ over 1.5 periods when 4 are asked: the result
    says how many periods it used and warns (QA: 2.4 of 4 periods gave G′ −3.7 % silently)."""
    omega = 2.0
    for periods_recorded, warned in ((1.5, True), (5.0, False)):
        t = np.linspace(0.0, periods_recorded * 2 * np.pi / omega, 601)
        g = 0.01 * np.sin(omega * t)
        s = 2.4 * g + 1.7 / omega * np.gradient(g, t, edge_order=2)
        out = moduli(t, g, s, omega, periods=4.0)
        assert ("warning" in out) is warned
        assert out["periods_used"] == math.floor(min(periods_recorded, 4.0))  # whole periods
