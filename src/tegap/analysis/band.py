"""Shear-band width from a γ̇ profile (MODEL.md S1; paper Sec. "Shear Band", Eq. (26b), Fig. 7).

γ̇ ≡ ½∂v/∂y (MODEL.md §1), so ∫₀ᴸ γ̇ dy = V/2; a band of rate γ̇_B and width d next to a solid of rate γ̇_S
obeys the lever rule γ̇_B d + γ̇_S (L − d) = V/2, i.e. d = V/(2γ̇_F) for a quiescent solid.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from tegap.analysis._common import AnalysisError, clean, profile, trapezoid
from tegap.results import Frame

log = logging.getLogger(__name__)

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


def _regions(above: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) node index of every maximal run of True in `above`."""
    edges = np.diff(np.concatenate(([0], above.astype(int), [0])))
    starts = np.nonzero(edges == 1)[0]
    ends = np.nonzero(edges == -1)[0] - 1
    return [(int(a), int(b)) for a, b in zip(starts, ends)]


def _edges(
    y: np.ndarray, g: np.ndarray, lo: int, hi: int, level: float
) -> tuple[float, float, bool, bool]:
    """(y_lo, y_hi, lower edge interior, upper edge interior) of the run of nodes lo..hi above level."""
    n = y.size
    lower_int, upper_int = lo > 0, hi < n - 1
    y_lo = _crossing(y, g, lo - 1, lo, level) if lower_int else float(y[0])
    y_hi = _crossing(y, g, hi + 1, hi, level) if upper_int else float(y[-1])
    return y_lo, y_hi, lower_int, upper_int


def _core_mean(y: np.ndarray, g: np.ndarray, parts: list[tuple[float, float, bool, bool]]) -> float:
    """Length-weighted mean of g over the cores of `parts` (y_a, y_b, a interior, b interior); nan if none."""
    if not parts:
        return float("nan")
    cores = [_core(a, b, ia, ib) for a, b, ia, ib in parts]
    lengths = np.array([q - p for p, q in cores])
    means = np.array([_mean_over(y, g, p, q) for p, q in cores])
    if np.sum(lengths) > 0:
        return float(np.sum(lengths * means) / np.sum(lengths))
    return float(means.mean())


def _solids(
    y: np.ndarray, bands: list[tuple[float, float, bool, bool]]
) -> list[tuple[float, float, bool, bool]]:
    """The regions outside every band, with their interior (band-facing) ends marked."""
    out = []
    prev, prev_int = float(y[0]), False
    for a, b, ia, _ib in bands:
        if ia:
            out.append((prev, a, prev_int, True))
        prev, prev_int = b, True
    if bands and bands[-1][3]:
        out.append((prev, float(y[-1]), True, False))
    return out


def _rate_scale(frame: Frame, L: float, eta: float | None, control: str | None = None) -> float:
    """The drive's rate scale: max(|V|/(2L), |σ_wall|/η) (the mean rate of the wall velocity, and the rate a
    viscous flow under the wall stress would have); under rate control |V|/(2L) alone, the scale of the
    history's floor (`tegap.gap.problem.rate_scale`: with σ_wall/η a prescribed slow flow at small η read
    as round-off, QA 9b); nan when the frame records neither."""
    cands = [abs(_wall_velocity(frame)) / (2.0 * L)]
    if eta is not None and eta > 0 and control != "rate":
        cands.append(abs(_wall_stress(frame)) / eta)
    cands = [c for c in cands if np.isfinite(c)]
    return max(cands) if cands else float("nan")


def _no_flow(frame: Frame, threshold: float, gmax: float, scale: float, rtol: float) -> dict:
    """The null result (keys kept, d None, "reason") of a gap at rest."""
    reason = (
        f"no flow: max|γ̇| = {gmax:.3g} is round-off of the drive's rate "
        f"(below rtol·scale = {rtol:.3g}·{scale:.3g})"
    )
    log.info("band_width: %s", reason)
    return clean(
        {
            "d": None,
            "gamma_dot_band": None,
            "sigma": _wall_stress(frame),
            "d_lever": None,
            "y_interface": [],
            "band": None,
            "bands": [],
            "gamma_dot_solid": None,
            "gamma_dot_max": gmax,
            "threshold": threshold,
            "n_bands": 0,
            "reason": reason,
        }
    )


def band_width(
    frame: Frame,
    threshold: float = 0.5,
    eta: float | None = None,
    rtol: float = 1e-8,
    control: str | None = None,
) -> dict[str, Any]:
    """Total width of the shear bands, the regions with |γ̇| ≥ threshold·max|γ̇| (MODEL.md S1).

    Every maximal region above the threshold (default half-maximum) is a band; each edge is the linearly
    interpolated crossing between nodes, or the wall when the band touches it. The lever rule
    ∫₀ᴸ γ̇ dy = V/2 holds for the total width, so `d` is the sum over all bands.
    Returns (plain floats, None where undefined):
      d: Σ (y_hi − y_lo) over the bands;  bands: [[y_lo, y_hi], ...];  band: the band around argmax|γ̇|
      (compatibility);  y_interface: the interior edges of `band`;  interfaces: all interior edges;
      gamma_dot_band: mean |γ̇| over the band cores (each band minus 25% of its extent next to each
      interior edge);  gamma_dot_solid: the same over the solid cores, the regions outside all bands
      (None when the bands fill the gap);  sigma: the wall stress (scalars `wall_stress`, else σ at y = L);
      d_lever: (V/2 − γ̇_S L)/(γ̇_B − γ̇_S), from ∫γ̇ dy = V/2 with V the wall velocity (`wall_velocity`,
      else v(L) − v(0));  n_bands: number of bands.
    No flow: when max|γ̇| ≤ rtol·S, S the drive's rate scale max(|V|/(2L), |σ_wall|/η) (η given; |V|/(2L)
    alone under `control="rate"`), the
    rates are within the integrator's relative error of the drive's rate — round-off, not a flow — and
    d is None with a "reason" (also for max|γ̇| = 0).
    Homogeneous flow: when no solid is left (min|γ̇| ≥ threshold·max: the band fills the gap) or the band
    is less than CONTRAST_MIN = 2 times faster than the solid (γ̇_B < 2γ̇_S: the half-maximum criterion
    itself separates rates that differ by 2), d is kept but "homogeneous": true and a "warning" say that
    there is no band/solid contrast.
    Raises AnalysisError for non-finite values or a threshold outside (0, 1).
    """
    if not 0.0 < threshold < 1.0:
        raise AnalysisError(f"threshold must lie in (0, 1), got {threshold}")
    y, g = profile(frame, "gamma_dot")
    g = np.abs(g)
    gmax = float(np.max(g))
    L = float(frame.y_nodes[-1] - frame.y_nodes[0])  # type: ignore[index]
    scale = _rate_scale(frame, L, eta, control)
    if not gmax > 0 or (np.isfinite(scale) and gmax <= rtol * scale):
        return _no_flow(frame, threshold, gmax, scale, rtol)
    level = threshold * gmax
    i0 = int(np.argmax(g))
    bands = [_edges(y, g, lo, hi, level) for lo, hi in _regions(g >= level)]
    main = next(b for (lo, hi), b in zip(_regions(g >= level), bands) if lo <= i0 <= hi)
    solids = _solids(y, bands)
    g_band = _core_mean(y, g, bands)
    g_solid = _core_mean(y, g, solids)

    V = abs(_wall_velocity(frame))
    d_lever = float("nan")
    if solids and np.isfinite(V) and g_band > g_solid:
        d_lever = (0.5 * V - g_solid * L) / (g_band - g_solid)
    out = {
        "d": float(sum(b - a for a, b, _, _ in bands)),
        "gamma_dot_band": g_band,
        "sigma": _wall_stress(frame),
        "d_lever": d_lever,
        "y_interface": [x for x, inner in ((main[0], main[2]), (main[1], main[3])) if inner],
        "interfaces": [x for a, b, ia, ib in bands for x, i in ((a, ia), (b, ib)) if i],
        "band": [main[0], main[1]],
        "bands": [[a, b] for a, b, _, _ in bands],
        "gamma_dot_solid": g_solid,
        "gamma_dot_max": gmax,
        "threshold": threshold,
        "n_bands": len(bands),
    }
    out.update(_homogeneity(g, level, g_band, g_solid))
    return clean(out)


CONTRAST_MIN = 2.0  # a band must flow at least this many times faster than the solid


def _homogeneity(g: np.ndarray, level: float, g_band: float, g_solid: float) -> dict[str, Any]:
    """{"homogeneous": True, "warning"} when there is no band/solid contrast (see `band_width`)."""
    if float(np.min(g)) >= level:
        msg = (
            f"the flow is homogeneous: |γ̇| ≥ threshold·max everywhere (min {float(np.min(g)):.4g}, "
            f"max {float(np.max(g)):.4g}): the band fills the gap, no band/solid contrast"
        )
    elif g_band < CONTRAST_MIN * g_solid:
        msg = (
            f"the flow is homogeneous: band rate {g_band:.4g} and solid rate {g_solid:.4g} differ by "
            f"a factor {g_band / g_solid:.4g} < {CONTRAST_MIN:g}: no band/solid contrast"
        )
    else:
        return {}
    return {"homogeneous": True, "warning": msg}
