"""wave(): lock-in of synthetic damped travelling waves with known decay length and phase speed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tegap.analysis import AnalysisError, lock_in, wave
from tegap.results import Frame


def _frames(t, y, signal):
    return [Frame(t=float(tk), scalars={}, y_nodes=y, point_data={"v": signal(tk, y)}) for tk in t]


def test_damped_wave_from_upper_wall():
    L, ell, k, omega, phi0 = 10.0, 2.5, 1.7, 4.0, 0.4
    y = np.linspace(0.0, L, 201)

    def v(t, y):
        s = L - y  # distance from the driving wall
        return 0.3 * np.exp(-s / ell) * np.cos(omega * t - k * s + phi0) + 0.05 * np.exp(-t)

    T = 2 * math.pi / omega
    t = np.linspace(0.0, 12 * T, 12 * 17 + 1)  # 17 samples per period, not a power of two
    res = wave(_frames(t, y, v), omega, periods=3)
    assert res["decay_length"] == pytest.approx(ell, rel=1e-4)
    assert res["phase_speed"] == pytest.approx(omega / k, rel=1e-4)
    assert res["direction"] == -1
    assert res["amplitude_fit_r2"] == pytest.approx(1.0, abs=1e-6)
    assert res["window"] == [5.0, 10.0]


def test_lock_in_amplitude_and_phase_convention_uneven_sampling(rng):
    # s = Re[A e^{−iωt}] = Re A cos ωt + Im A sin ωt
    omega = 2.0
    t = np.sort(rng.uniform(0.0, 20.0, 400))
    y = np.array([0.0, 1.0])
    A = np.array([0.7 - 0.2j, -0.1 + 0.5j])
    fr = _frames(t, y, lambda tk, yy: (A * np.exp(-1j * omega * tk)).real + 3.0)
    yy, Ahat = lock_in(fr, omega, periods=4)
    np.testing.assert_allclose(Ahat, A, atol=1e-12)


def test_wave_to_plus_y_with_zero_far_wall_and_window():
    # source at y = 0; v ≡ 0 near y = L must not be logged
    ell, k, omega = 1.0, 3.0, 1.0
    y = np.linspace(0.0, 8.0, 321)

    def v(t, y):
        out = np.exp(-y / ell) * np.cos(omega * t - k * y)
        out[y > 7.0] = 0.0
        return out

    t = np.linspace(0, 6 * 2 * np.pi, 241)
    res = wave(_frames(t, y, v), omega, window=(0.5, 7.5), periods=2)
    assert res["decay_length"] == pytest.approx(ell, rel=1e-6)
    assert res["phase_speed"] == pytest.approx(omega / k, rel=1e-6)
    assert res["direction"] == 1


def test_wave_degenerate():
    y = np.linspace(0, 1, 11)
    t = np.linspace(0, 10, 50)
    with pytest.raises(AnalysisError):
        wave(_frames(t, y, lambda tk, yy: np.zeros_like(yy)), 2.0)
    with pytest.raises(AnalysisError):
        wave(_frames(t[:2], y, lambda tk, yy: yy * np.cos(tk)), 0.01)  # shorter than half a period
    with pytest.raises(AnalysisError):
        wave([], 1.0)
