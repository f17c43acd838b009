"""decay_length on exact exponentials; interface detection from ρ₂; side selection."""

from __future__ import annotations

import numpy as np
import pytest

from tegap.analysis import AnalysisError, decay_length, density_interface
from tegap.results import Frame


def _profile(y, yi, ell_lower, fluid=1.0):
    """T_m = fluid in y > yi, exp(−(yi − y)/ell) below (the solid)."""
    return np.where(y >= yi, fluid, fluid * np.exp(-(yi - y) / ell_lower))


def test_exact_exponential_with_given_interface():
    y = np.linspace(0, 100, 1001)
    T = _profile(y, 80.0, 3.7)
    fr = Frame(t=0.0, scalars={}, y_nodes=y, point_data={"T_m": T})
    res = decay_length(fr, field="T_m", window=(2.0, 20.0), interface=80.0)
    assert res["length"] == pytest.approx(3.7, rel=1e-10)
    assert res["side"] == "lower"
    assert res["r2"] == pytest.approx(1.0, abs=1e-12)
    assert res["fit_window"] == [2.0, 20.0]
    assert res["interface"] == 80.0


def test_interface_from_cell_and_point_rho2_and_upper_side():
    y = np.linspace(0, 50, 501)
    yi = 20.0
    T = np.where(y <= yi, 2.0, 2.0 * np.exp(-(y - yi) / 1.3))
    rho_cell = np.where(0.5 * (y[1:] + y[:-1]) < yi, 0.5, 1.0)
    fr = Frame(t=0.0, scalars={}, y_nodes=y, point_data={"T_m": T}, cell_data={"rho2": rho_cell})
    assert density_interface(fr) == pytest.approx(yi)
    res = decay_length(fr, window=(1.0, 10.0))
    assert res["side"] == "upper"
    assert res["interface"] == pytest.approx(yi)
    assert res["length"] == pytest.approx(1.3, rel=1e-10)
    # tanh density on nodes: the mid-level crossing
    rho_pt = 0.75 + 0.25 * np.tanh((y - 20.05) / 0.5)
    fr2 = Frame(t=0.0, scalars={}, y_nodes=y, point_data={"T_m": T, "rho2": rho_pt})
    assert density_interface(fr2) == pytest.approx(20.05, abs=1e-3)


def test_theta_decays_twice_as_fast_as_T_m():
    y = np.linspace(0, 30, 301)
    T = _profile(y, 25.0, 2.0)
    fr = Frame(t=0.0, scalars={}, y_nodes=y, point_data={"T_m": T, "theta": T**2})
    assert decay_length(fr, "theta", interface=25.0, window=(1, 10))["length"] == pytest.approx(1.0)


def test_interface_from_band_when_no_density():
    y = np.linspace(0, 40, 4001)
    gd = np.where(y > 30.0, 1.0, np.exp(-(30.0 - y) / 2.5))
    fr = Frame(t=0.0, scalars={}, y_nodes=y, point_data={"gamma_dot": gd})
    res = decay_length(fr, field="gamma_dot", window=(3.0, 15.0))
    # half-maximum crossing at 30 − 2.5 ln 2; the slope is what matters
    assert res["interface"] == pytest.approx(30.0 - 2.5 * np.log(2.0), abs=2e-3)
    assert res["length"] == pytest.approx(2.5, rel=1e-9)


def test_zero_tail_is_guarded_and_noise_lowers_r2(rng):
    y = np.linspace(0, 100, 1001)
    T = _profile(y, 80.0, 2.0)
    T[y < 40] = 0.0  # exact zeros in the window: log must not be taken
    fr = Frame(t=0.0, scalars={}, y_nodes=y, point_data={"T_m": T})
    res = decay_length(fr, window=(1.0, 60.0), interface=80.0)
    assert res["length"] == pytest.approx(2.0, rel=1e-9)
    noisy = _profile(y, 80.0, 2.0) * np.exp(0.5 * rng.standard_normal(y.size))
    fr_n = Frame(t=0.0, scalars={}, y_nodes=y, point_data={"T_m": noisy})
    res_n = decay_length(fr_n, window=(1.0, 20.0), interface=80.0)
    assert res_n["r2"] < 0.99
    assert res_n["length"] == pytest.approx(2.0, rel=0.05)


def test_non_decaying_profile_raises():
    y = np.linspace(0, 10, 101)
    fr = Frame(t=0.0, scalars={}, y_nodes=y, point_data={"T_m": np.exp(y / 3.0)})
    with pytest.raises(AnalysisError):
        decay_length(fr, side="upper", interface=2.0)
    with pytest.raises(AnalysisError):
        decay_length(Frame(t=0.0, scalars={}, y_nodes=y, point_data={"T_m": np.ones(101)}))


@pytest.mark.parametrize("wall", ["lower", "upper"])
def test_a_decay_from_a_wall_source(wall):
    """QA 16 L4: a decay from a wall T_m source (meso.wall_T_m into a resting gap) measured from the
    wall: `interface: 0` (or L) was refused by the case check although the fit works there."""
    from tegap.config import case_from_dict
    from tegap.errors import CaseError

    L, ell = 10.0, 1.7
    y = np.linspace(0.0, L, 201)
    s = y if wall == "lower" else L - y
    fr = Frame(t=0.0, scalars={}, y_nodes=y, point_data={"T_m": 0.6 * np.exp(-s / ell)})
    y_i = 0.0 if wall == "lower" else L
    res = decay_length(fr, window=(1.0, 5.0), interface=y_i)
    assert res["length"] == pytest.approx(ell, rel=1e-10)
    assert res["side"] == ("upper" if wall == "lower" else "lower")
    raw = {
        "name": "wall-decay",
        "material": {
            "K": 1.0,
            "eta": 0.1,
            "relaxation": {"law": "power", "n": 1.0, "lambda": 5.0},
            "meso": {"r_m": 0.8, "D": 1.8, "wall_T_m": {wall: 0.6}},
        },
        "gap": {"L": L, "elements": 20},
        "drive": {"control": "rate", "value": 0.0},
        "time": {"t_end": 1.0},
        "analysis": {"decay_length": {"interface": y_i, "window": [1.0, 5.0]}},
    }
    assert case_from_dict(raw).analysis.decay_length.interface == y_i
    raw["analysis"]["decay_length"]["side"] = wall  # out of the gap
    with pytest.raises(
        CaseError, match=rf"analysis\.decay_length\.side: an interface on the {wall}"
    ):
        case_from_dict(raw)
