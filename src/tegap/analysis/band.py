"""Shear-band width from a γ̇ profile (MODEL.md S1; paper Sec. "Shear Band", Eq. (26b), Fig. 7).

γ̇ ≡ ½∂v/∂y (MODEL.md §1), so ∫₀ᴸ γ̇ dy = V/2; a band of rate γ̇_B and width d next to a solid of rate γ̇_S
obeys the lever rule γ̇_B d + γ̇_S (L − d) = V/2, i.e. d = V/(2γ̇_F) for a quiescent solid.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tegap.analysis._common import AnalysisError, clean, profile, trapezoid
from tegap.results import Frame

CORE_MARGIN = (
    0.25  # the core of a region leaves out this fraction of its extent next to an interface
)


def _crossing(y: np.ndarray, g: np.ndarray, i_out: int, i_in: int, level: float) -> float:
    """Linear interpolation of g = level between node i_out (g < level) and i_in (g ≥ level)."""
    g0, g1 = g[i_out], g[i_in]
    w = (level - g0) / (g1 - g0)  # g1 ≥ level > g0, so g1 > g0
    return float(y[i_out] + w * (y[i_in] - y[i_out]))


def _mean_over(y: np.ndarray, g: np.ndarray, a: float, b: float) -> float:
    """Mean of the piecewise-linear g over [a, b] (nodes inside plus the interpolated ends)."""
    if not b > a:
        return float(np.interp(0.5 * (a + b), y, g))
    inner = (y > a) & (y < b)
    ys = np.concatenate(([a], y[inner], [b]))
    gs = np.concatenate(([np.interp(a, y, g)], g[inner], [np.interp(b, y, g)]))
    return trapezoid(ys, gs) / (b - a)


def _core(
    a: float, b: float, lower_is_interface: bool, upper_is_interface: bool
) -> tuple[float, float]:
    m = CORE_MARGIN * (b - a)
    return a + (m if lower_is_interface else 0.0), b - (m if upper_is_interface else 0.0)


def _wall_stress(frame: Frame) -> float:
    if "wall_stress" in frame.scalars:
        return float(frame.scalars["wall_stress"])
    for data in (frame.point_data, frame.cell_data):
        if "sigma" in data and np.size(data["sigma"]):
            return float(np.asarray(data["sigma"])[-1])
    return float("nan")


def _wall_velocity(frame: Frame) -> float:
    if "wall_velocity" in frame.scalars:
        return float(frame.scalars["wall_velocity"])
    if "v" in frame.point_data and np.size(frame.point_data["v"]) >= 2:
        v = np.asarray(frame.point_data["v"], dtype=float)
        return float(v[-1] - v[0])
    return float("nan")


def band_width(frame: Frame, threshold: float = 0.5) -> dict[str, Any]:
    """Width of the band around the maximum of |γ̇| (MODEL.md S1).

    The band is the connected region around argmax|γ̇| with |γ̇| ≥ threshold·max|γ̇| (default half-maximum);
    each edge is the linearly interpolated crossing between nodes, or the wall when the band touches it.
    Returns (plain floats, None where undefined):
      d: y_hi − y_lo;  band: [y_lo, y_hi];  y_interface: list of the interior edges (0, 1 or 2);
      gamma_dot_band: mean |γ̇| over the band core (the band minus 25% of its extent next to each
      interior edge);  gamma_dot_solid: the same over the solid cores (None when the band fills the gap);
      sigma: the wall stress (scalars `wall_stress`, else σ at y = L);
      d_lever: (V/2 − γ̇_S L)/(γ̇_B − γ̇_S), from ∫γ̇ dy = V/2 with V the wall velocity (`wall_velocity`,
      else v(L) − v(0));  n_bands: number of disjoint regions above the threshold.
    Raises AnalysisError for a profile with max|γ̇| = 0 or non-finite values.
    """
    if not 0.0 < threshold < 1.0:
        raise AnalysisError(f"threshold must lie in (0, 1), got {threshold}")
    y, g = profile(frame, "gamma_dot")
    g = np.abs(g)
    gmax = float(np.max(g))
    if not gmax > 0:
        raise AnalysisError("γ̇ vanishes everywhere: no band")
    level = threshold * gmax
    above = g >= level
    n = y.size
    i0 = int(np.argmax(g))
    lo, hi = i0, i0
    while lo > 0 and above[lo - 1]:
        lo -= 1
    while hi < n - 1 and above[hi + 1]:
        hi += 1
    lower_int, upper_int = lo > 0, hi < n - 1
    y_lo = _crossing(y, g, lo - 1, lo, level) if lower_int else float(y[0])
    y_hi = _crossing(y, g, hi + 1, hi, level) if upper_int else float(y[-1])
    n_bands = int(np.count_nonzero(np.diff(above.astype(int)) == 1) + (1 if above[0] else 0))

    a, b = _core(y_lo, y_hi, lower_int, upper_int)
    g_band = _mean_over(y, g, a, b)
    # solid cores: [y0, y_lo] (interface at its upper end) and [y_hi, yL] (interface at its lower end)
    parts = []
    if lower_int:
        parts.append(_core(float(y[0]), y_lo, False, True))
    if upper_int:
        parts.append(_core(y_hi, float(y[-1]), True, False))
    if parts:
        lengths = np.array([q - p for p, q in parts])
        means = np.array([_mean_over(y, g, p, q) for p, q in parts])
        g_solid = (
            float(np.sum(lengths * means) / np.sum(lengths))
            if np.sum(lengths) > 0
            else float(means.mean())
        )
    else:
        g_solid = float("nan")

    L = float(frame.y_nodes[-1] - frame.y_nodes[0])  # type: ignore[index]
    V = abs(_wall_velocity(frame))
    d_lever = float("nan")
    if parts and np.isfinite(V) and g_band > g_solid:
        d_lever = (0.5 * V - g_solid * L) / (g_band - g_solid)
    interfaces = [x for x, inner in ((y_lo, lower_int), (y_hi, upper_int)) if inner]
    return clean(
        {
            "d": y_hi - y_lo,
            "gamma_dot_band": g_band,
            "sigma": _wall_stress(frame),
            "d_lever": d_lever,
            "y_interface": interfaces,
            "band": [y_lo, y_hi],
            "gamma_dot_solid": g_solid,
            "gamma_dot_max": gmax,
            "threshold": threshold,
            "n_bands": n_bands,
        }
    )
