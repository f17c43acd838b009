"""band_width on synthetic γ̇ profiles with known crossings, band rates and lever-rule widths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tegap.analysis import AnalysisError, band_width
from tegap.results import Frame


def _frame(y, gd, V=None, sigma=None, cell=False):
    scalars = {}
    if V is not None:
        scalars["wall_velocity"] = V
    if sigma is not None:
        scalars["wall_stress"] = sigma
    if cell:
        return Frame(t=1.0, scalars=scalars, y_nodes=y, cell_data={"gamma_dot": gd})
    return Frame(t=1.0, scalars=scalars, y_nodes=y, point_data={"gamma_dot": gd})


def test_tanh_band_at_moving_wall():
    L, yi, w, gS, gB = 100.0, 70.0, 1.5, 0.01, 0.64
    y = np.linspace(0.0, L, 2001)
    gd = gS + (gB - gS) * 0.5 * (1.0 + np.tanh((y - yi) / w))
    # V from ∫γ̇ dy = V/2, integrated in closed form: ∫ tanh = w ln cosh
    half_V = gS * L + (gB - gS) * 0.5 * (
        L + w * math.log(math.cosh((L - yi) / w) / math.cosh(yi / w))
    )
    res = band_width(_frame(y, gd, V=2 * half_V, sigma=0.1206))
    gmax = gS + (gB - gS) * 0.5 * (1.0 + math.tanh((L - yi) / w))
    u = (0.5 * gmax - gS) / (gB - gS)
    y_cross = yi + w * math.atanh(2 * u - 1)
    assert res["y_interface"] == [pytest.approx(y_cross, abs=2e-3)]
    assert res["d"] == pytest.approx(L - y_cross, abs=2e-3)
    assert res["band"] == [pytest.approx(y_cross, abs=2e-3), L]
    assert res["gamma_dot_band"] == pytest.approx(gB, rel=1e-5)  # core tail ~ e^{-2·5}
    assert res["gamma_dot_solid"] == pytest.approx(gS, rel=1e-5)
    assert res["sigma"] == 0.1206
    # lever rule recovers the tanh centre: d_lever = L − y_i
    assert res["d_lever"] == pytest.approx(L - yi, rel=1e-5)
    assert res["n_bands"] == 1


def test_linear_crossing_between_nodes_and_cell_data():
    y = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    gd = np.array([0.0, 0.0, 0.2, 1.0, 1.0])  # half max 0.5 crossed at 2 + 0.3/0.8
    res = band_width(_frame(y, gd))
    assert res["y_interface"] == [pytest.approx(2.375)]
    assert res["d"] == pytest.approx(4.0 - 2.375)
    assert res["d_lever"] is None  # no wall velocity recorded
    # cell data sits at element midpoints 0.5, 1.5, 2.5, 3.5
    res_c = band_width(_frame(y, np.array([0.0, 0.0, 1.0, 1.0]), cell=True))
    assert res_c["y_interface"] == [pytest.approx(2.0)]
    assert res_c["d"] == pytest.approx(1.5)


def test_threshold_and_negative_rates():
    y = np.linspace(0, 10, 11)
    gd = -np.clip(y - 4.0, 0.0, 4.0)  # ramp 0 → −4 from y = 4 to 8, then flat
    res = band_width(_frame(y, gd, V=-10.0), threshold=0.25)
    assert res["y_interface"] == [pytest.approx(5.0)]
    assert res["d"] == pytest.approx(5.0)


def test_mid_gap_band_two_interfaces_and_lever_rule():
    L = 20.0
    y = np.linspace(0, L, 4001)
    gS, gB = 0.05, 2.0
    gd = np.where((y > 8.0) & (y < 12.0), gB, gS)
    V = 2 * (gB * 4.0 + gS * 16.0)
    res = band_width(_frame(y, gd, V=V))
    assert res["y_interface"] == [pytest.approx(8.0, abs=5e-3), pytest.approx(12.0, abs=5e-3)]
    assert res["d"] == pytest.approx(4.0, abs=1e-2)
    assert res["d_lever"] == pytest.approx(4.0, rel=1e-3)
    assert res["gamma_dot_band"] == pytest.approx(gB)
    assert res["gamma_dot_solid"] == pytest.approx(gS)


def test_two_bands_picks_the_maximum():
    y = np.linspace(0, 10, 101)
    gd = np.where(y < 2.0, 1.0, 0.0) + np.where(y > 7.0, 2.0, 0.0)
    res = band_width(_frame(y, gd))
    assert res["n_bands"] == 2
    assert res["band"][1] == 10.0
    assert res["band"][0] == pytest.approx(7.05)  # 0 at y = 7.0, 2 at 7.1


def test_band_fills_gap():
    y = np.linspace(0, 1, 11)
    res = band_width(_frame(y, np.full(11, 3.0), V=6.0, sigma=1.0))
    assert res["d"] == pytest.approx(1.0)
    assert res["y_interface"] == []
    assert res["d_lever"] is None
    assert res["gamma_dot_solid"] is None


def test_degenerate_profiles_raise_analysis_error():
    y = np.linspace(0, 1, 11)
    with pytest.raises(AnalysisError):
        band_width(_frame(y, np.full(11, np.nan)))
    with pytest.raises(AnalysisError):
        band_width(Frame(t=0.0, scalars={"gamma_dot": 1.0}))
