"""Analyses that must say when they do not apply or are doubtful (null + "reason", or "warning").

Synthetic Frames with closed-form expectations (step and tanh profiles, pure harmonics)."""

from __future__ import annotations

import numpy as np
import pytest

from tegap.analysis import band_width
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
