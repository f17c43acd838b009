"""Decay length and phase speed of a driven shear wave (MODEL.md S4; paper Sec. "Elastic Shear Waves",
Eq. (62)). Reference: `tegap.model.analytic_gap.shear_wave` (1/Im q and ω/Re q)."""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from tegap.analysis._common import (
    AnalysisError,
    clean,
    harmonic,
    in_window,
    last_periods,
    linear_fit,
    periods_note,
    positive_for_log,
)
from tegap.results import Frame

log = logging.getLogger(__name__)


def lock_in(
    frames: Sequence[Frame], omega: float, field: str = "v", periods: float = 2.0
) -> tuple[np.ndarray, np.ndarray]:
    """(y, A(y)): the complex amplitude at ω of `field` at each node over the last `periods` periods,
    s(y, t) ≈ c₀(y) + Re[A(y) e^{−iωt}] (see `_common.harmonic`)."""
    if not frames:
        raise AnalysisError("no frames")
    t = np.array([fr.t for fr in frames], dtype=float)
    sel = last_periods(t, omega, periods)
    picked = [fr for fr, k in zip(frames, sel) if k]
    y = picked[-1].y_nodes
    if y is None:
        raise AnalysisError("frames have no y_nodes")
    y = np.asarray(y, dtype=float)
    rows = []
    for fr in picked:
        if field not in fr.point_data or np.size(fr.point_data[field]) != y.size:
            raise AnalysisError(f"frame at t = {fr.t} has no nodal {field!r} on the common mesh")
        rows.append(np.asarray(fr.point_data[field], dtype=float))
    S = np.stack(rows)
    if not np.all(np.isfinite(S)):
        raise AnalysisError(f"{field} is not finite")
    return y, harmonic(t[sel], S, omega)


def wave(
    frames: Sequence[Frame],
    omega: float,
    field: str = "v",
    periods: float = 2.0,
    window: tuple[float, float] | None = None,
    rtol: float = 1e-8,
) -> dict[str, Any]:
    """Lock-in A(y) at ω, then fits over y in `window`:
    ln|A| = c − (distance from the source)/decay_length, and the unwrapped phase arg A(y) = φ₀ + k y.

    With s = Re[A e^{−iωt}] and A ∝ e^{iq(y−y_s)} the wave moves with phase speed ω/|k| in the direction
    sign(k) (a wave from the upper wall into the gap has k < 0). `window`: a y range; default the half of
    the gap next to the wall with the larger |A| (the driven wall); nodes with |A| ≤ 1e-14 max are left out.
    Returns {"decay_length", "phase_speed", "amplitude_fit_r2", "phase_fit_r2", "direction" (±1),
    "window", "amplitude_source" (|A| at the source wall)}.

    Noise floor: nodes with |A| ≤ NOISE_FLOOR·rtol·|A_source| (NOISE_FLOOR = 1e3, `rtol` the integrator's
    time.rtol) are left out of both fits. The integrator bounds each step's error by rtol relative to the
    state, whose scale is the wall amplitude; over the ~10²–10³ steps of a run these errors accumulate
    and the lock-in picks them up as an amplitude of 10–100·rtol·|A_source| where the wave has died out
    (an overdamped wave falls to 1e-17 and the lock-in reads 1e-7 noise). When fewer than 3 nodes of the
    window stand above the floor, decay_length and phase_speed are None with a "reason"; when some were
    left out, "window_fitted" gives the range fitted and a "warning" says so.
    Doubt: an amplitude or phase fit with r² < R2_MIN = 0.99 keeps the numbers but adds a "warning":
    the window holds no single travelling, decaying wave (overdamped window, a standing wave or node,
    a front that has not arrived).
    """
    if not (omega > 0 and math.isfinite(omega)):
        raise AnalysisError(f"omega must be positive, got {omega}")
    y, A = lock_in(frames, omega, field, periods)
    amp = np.abs(A)
    if not float(amp.max()) > 0:
        raise AnalysisError(f"no oscillation of {field} at ω = {omega}")
    if window is None:
        mid = 0.5 * (y[0] + y[-1])
        window = (mid, float(y[-1])) if amp[-1] >= amp[0] else (float(y[0]), mid)
    lo, hi = float(min(window)), float(max(window))
    src = float(amp[-1] if amp[-1] >= amp[0] else amp[0])
    inside = in_window(y, lo, hi, float(y[-1] - y[0]))
    floor = NOISE_FLOOR * rtol * src
    m = inside & positive_for_log(amp) & (amp > floor)
    note = periods_note([fr.t for fr in frames], omega, periods)
    base = {"window": [lo, hi], "amplitude_source": src, "noise_floor": floor}
    if np.count_nonzero(m) < 3:
        return _below_floor(base, note, amp[inside], floor, rtol)
    ys, As = y[m], A[m]
    slope_a, _, r2_a = linear_fit(ys, np.log(np.abs(As)))
    phase = np.unwrap(np.angle(As))
    k, _, r2_p = linear_fit(ys, phase)
    if slope_a == 0 or k == 0:
        raise AnalysisError("flat amplitude or phase: no travelling, decaying wave")
    out = {
        "decay_length": 1.0 / abs(slope_a),
        "phase_speed": omega / abs(k),
        "amplitude_fit_r2": r2_a,
        "phase_fit_r2": r2_p,
        "direction": 1 if k > 0 else -1,
        **base,
        **note,
    }
    warnings = [note["warning"]] if "warning" in note else []
    if np.count_nonzero(m) < np.count_nonzero(inside):
        out["window_fitted"] = [float(ys[0]), float(ys[-1])]
        warnings.append(
            f"|A| falls below the noise floor {floor:.3g} (1e3·rtol·|A_source|) in part of the window: "
            f"fitted over y in [{ys[0]:.4g}, {ys[-1]:.4g}] only"
        )
    warnings += _fit_doubts(r2_a, r2_p)
    if warnings:
        out["warning"] = "; ".join(warnings)
    return clean(out)


NOISE_FLOOR = 1e3  # × rtol × |A_source|: below it the lock-in amplitude is integration error
R2_MIN = 0.99  # a log-amplitude or phase fit below this r² does not describe one travelling wave


def _fit_doubts(r2_a: float, r2_p: float) -> list[str]:
    """Warnings for fits that do not describe a single travelling, decaying wave."""
    out = []
    for name, r2 in (("amplitude_fit_r2", r2_a), ("phase_fit_r2", r2_p)):
        if r2 < R2_MIN:
            out.append(
                f"{name} = {r2:.4g} < {R2_MIN:g}: no single travelling, decaying wave in the window "
                "(overdamped, a standing wave or node, or a front that has not arrived)"
            )
    return out


def _below_floor(
    base: dict[str, Any], note: dict[str, Any], amp: np.ndarray, floor: float, rtol: float
) -> dict[str, Any]:
    """The null result (keys kept, "reason") of a window where the wave is below the noise floor."""
    top = float(np.max(amp)) if amp.size else 0.0
    reason = (
        f"no wave in the window: |A| ≤ {top:.3g} there, below the noise floor {floor:.3g} "
        f"(1e3·rtol·|A_source|, rtol = {rtol:.3g}) at all but {np.count_nonzero(amp > floor)} node(s)"
    )
    log.info("wave: %s", reason)
    return clean(
        {
            "decay_length": None,
            "phase_speed": None,
            "amplitude_fit_r2": None,
            "phase_fit_r2": None,
            "direction": None,
            **base,
            **note,
            "reason": reason,
        }
    )
