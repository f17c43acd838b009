"""The hysteresis figure is for rate protocols with inversions, not for oscillations (QA 8b: every
oscillation run drew "Rate inversions" with a 41-entry legend over the panel)."""

from __future__ import annotations

import numpy as np

from tegap.plots.paper import hysteresis


def _history(t: np.ndarray, gd: np.ndarray) -> dict:
    gamma = np.concatenate([[0.0], np.cumsum(0.5 * (gd[1:] + gd[:-1]) * np.diff(t))])
    return {"t": t, "gamma_dot": gd, "gamma": gamma, "eps_e": 0.1 * np.sin(gamma)}


def test_oscillation_draws_no_hysteresis(tmp_path):
    t = np.linspace(0.0, 20 * np.pi, 400)
    case = {"drive": {"control": "rate", "oscillation": {"amplitude": 1.0, "omega": 1.0}}}
    assert hysteresis(_history(t, np.cos(t)), case, "osc", tmp_path) == []
    assert not (tmp_path / "hysteresis.png").exists()


def test_rate_inversions_draw_it(tmp_path):
    t = np.linspace(0.0, 3.0, 301)
    gd = np.where(t < 1.0, 1.0, np.where(t < 2.0, -1.0, 1.0))
    case = {"drive": {"control": "rate", "protocol": []}}
    files = hysteresis(_history(t, gd), case, "inv", tmp_path)
    assert files == [tmp_path / "hysteresis.png"] and files[0].stat().st_size > 0
