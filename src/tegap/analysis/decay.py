"""Decay length of T_m (or θ, γ̇) from an interface into the solid (MODEL.md S2; paper Eq. (cr1)).

The reference is `tegap.model.analytic_gap.nonlocal_decay`: θ ∝ exp(−s/ℓ_θ) and T_m ∝ exp(−s/(2ℓ_θ)),
s the distance from the interface into the solid.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from tegap.analysis._common import (
    AnalysisError,
    clean,
    in_window,
    linear_fit,
    positive_for_log,
    profile,
)
from tegap.results import Frame

log = logging.getLogger(__name__)

FLAT_REL = (
    1e-6  # relative variation (max − min)/max over the window at or below which a field is constant
)
R2_MIN = 0.99  # a log-linear fit below this r² does not describe an exponential profile


def density_interface(frame: Frame) -> float | None:
    """Position of the structure-density step: the node between the two elements whose cell ρ₂ differs
    most, else the mid-level crossing of nodal ρ₂; None when ρ₂ is absent or uniform."""
    y = frame.y_nodes
    if y is None:
        return None
    y = np.asarray(y, dtype=float)
    rho = frame.cell_data.get("rho2")
    if rho is not None and np.size(rho) == y.size - 1 and y.size >= 3:
        rho = np.asarray(rho, dtype=float)
        jumps = np.abs(np.diff(rho))
        if np.all(np.isfinite(jumps)) and jumps.max() > 1e-12 * max(
            float(np.max(np.abs(rho))), 1e-300
        ):
            return float(y[int(np.argmax(jumps)) + 1])
    rho = frame.point_data.get("rho2")
    if rho is not None and np.size(rho) == y.size:
        rho = np.asarray(rho, dtype=float)
        lo, hi = float(np.min(rho)), float(np.max(rho))
        if np.isfinite(lo) and np.isfinite(hi) and hi - lo > 1e-12 * max(abs(hi), 1e-300):
            mid = 0.5 * (lo + hi)
            s = np.sign(rho - mid)
            idx = np.nonzero(s[:-1] * s[1:] <= 0)[0]
            j = int(idx[np.argmax(np.abs(np.diff(rho))[idx])])
            r0, r1 = rho[j], rho[j + 1]
            w = 0.5 if r1 == r0 else (mid - r0) / (r1 - r0)
            return float(y[j] + w * (y[j + 1] - y[j]))
    return None


def _band_interface(frame: Frame) -> float | None:
    from tegap.analysis.band import band_width

    try:
        edges = band_width(frame)["y_interface"]
    except AnalysisError:
        return None
    return float(edges[0]) if edges else None


def decay_length(
    frame: Frame,
    field: str = "T_m",
    side: str = "auto",
    window: tuple[float, float] | None = None,
    interface: float | None = None,
) -> dict[str, Any]:
    """Exponential decay length of `field` away from `interface`, by a log-linear least-squares fit.

    s = |y − y_i| on the chosen side; fit ln|field| = c − s/length over a ≤ s ≤ b (`window` = (a, b),
    default (0, half the distance from the interface to that side's wall)); entries ≤ 1e-14·max are left out
    (log 0). `interface`: given, else the density step of the frame (`density_interface`), else the first
    interior edge of the half-maximum γ̇ band. `side`: "lower" (y < y_i), "upper" (y > y_i) or "auto" (the
    side where the field's mean over the window is smaller: the solid).
    Returns {"length", "field", "fit_window" [a, b], "r2" (of the log fit), "interface", "side", "n_points"}.
    A field whose relative variation (max − min)/max over the window is ≤ FLAT_REL = 1e-6 is constant: it
    does not decay (a length ≥ window/1e-6 says nothing but the solver's tolerance), so "length" is None
    with a "reason". A fit with r² < R2_MIN = 0.99 keeps the length but adds a "warning": the profile in
    the window is not the exponential of Eq. (cr1) (e.g. the default window crosses a second interface).
    Raises AnalysisError for a profile that rises away from the interface (slope ≥ 0) or too few points.
    """
    y, f = profile(frame, field)
    f = np.abs(f)
    y_i = interface
    if y_i is None:
        y_i = density_interface(frame)
    if y_i is None:
        y_i = _band_interface(frame)
    if y_i is None:
        raise AnalysisError("no interface: give one, or a ρ₂ step or a γ̇ band must be present")
    y_i = float(y_i)
    yn = np.asarray(frame.y_nodes, dtype=float)  # not None: `profile` checked it
    y0, yL = float(yn[0]), float(yn[-1])
    if not y0 <= y_i <= yL:
        raise AnalysisError(f"interface {y_i} outside the gap [{y0}, {yL}]")

    def select(which: str) -> tuple[np.ndarray, np.ndarray, tuple[float, float]]:
        if which == "lower":
            m = y < y_i
            s = y_i - y[m]
            extent = y_i - y0
        else:
            m = y > y_i
            s = y[m] - y_i
            extent = yL - y_i
        win = (float(window[0]), float(window[1])) if window is not None else (0.0, 0.5 * extent)
        win = (win[0], min(win[1], extent))  # a window past the wall: fitted up to the wall
        fm = f[m]
        keep = in_window(s, win[0], win[1], yL - y0)
        return s[keep], fm[keep], win

    if side == "auto":
        candidates = []
        for which in ("lower", "upper"):
            s, fv, win = select(which)
            if s.size >= 3:
                candidates.append((float(np.mean(fv)), which))
        if not candidates:
            raise AnalysisError("no side of the interface has 3 points in the window")
        side_used = min(candidates)[1]
    elif side in ("lower", "upper"):
        side_used = side
    else:
        raise AnalysisError(f"side must be auto, lower or upper, got {side!r}")
    s, fv, win = select(side_used)
    ok = positive_for_log(fv)
    s, fv = s[ok], fv[ok]
    slope, _, r2 = linear_fit(s, np.log(fv))
    variation = _relative_variation(fv)
    if variation <= FLAT_REL:
        return _flat(field, win, r2, y_i, side_used, s.size, variation)
    if not slope < 0:
        raise AnalysisError(f"{field} does not decay away from the interface (slope {slope:.3g})")
    out = {
        "length": -1.0 / slope,
        "field": field,
        "fit_window": [win[0], win[1]],
        "r2": r2,
        "interface": y_i,
        "side": side_used,
        "n_points": int(s.size),
    }
    warnings = []
    if window is not None and float(window[1]) > win[1]:
        out["window_requested"] = [float(window[0]), float(window[1])]
        warnings.append(
            f"the window reaches past the {side_used} wall ({win[1]:g} from the interface): "
            "fitted up to the wall, where the zero-flux layer bends the profile"
        )
    if r2 < R2_MIN:
        warnings.append(
            f"r2 = {r2:.4g} < {R2_MIN:g}: the profile in the window [{win[0]:g}, {win[1]:g}] is not "
            "exponential (a second interface or the wall layer inside it?); the length is doubtful"
        )
    if warnings:
        out["warning"] = "; ".join(warnings)
    return clean(out)


def _relative_variation(fv: np.ndarray) -> float:
    """(max − min)/max of the fitted |field| values (0 for a constant profile)."""
    top = float(np.max(fv))
    return (top - float(np.min(fv))) / top if top > 0 else 0.0


def _flat(
    field: str, win: tuple[float, float], r2: float, y_i: float, side: str, n: int, var: float
) -> dict[str, Any]:
    """The null result of a profile that does not vary over the window (keys kept, "reason")."""
    reason = (
        f"{field} is constant over the window (relative variation {var:.3g} ≤ {FLAT_REL:g}): "
        "it does not decay, the fitted length would be the inverse of round-off"
    )
    log.info("decay_length: %s", reason)
    return clean(
        {
            "length": None,
            "field": field,
            "fit_window": [win[0], win[1]],
            "r2": r2,
            "interface": y_i,
            "side": side,
            "n_points": int(n),
            "reason": reason,
        }
    )
