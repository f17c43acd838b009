"""Decay length and phase speed of a driven shear wave (MODEL.md S4; paper Sec. "Elastic Shear Waves",
Eq. (62)). Reference: `tegap.model.analytic_gap.shear_wave` (1/Im q and ω/Re q)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from tegap.analysis._common import (
    AnalysisError,
    clean,
    harmonic,
    last_periods,
    linear_fit,
    periods_note,
    positive_for_log,
)
from tegap.results import Frame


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
) -> dict[str, Any]:
    """Lock-in A(y) at ω, then fits over y in `window`:
    ln|A| = c − (distance from the source)/decay_length, and the unwrapped phase arg A(y) = φ₀ + k y.

    With s = Re[A e^{−iωt}] and A ∝ e^{iq(y−y_s)} the wave moves with phase speed ω/|k| in the direction
    sign(k) (a wave from the upper wall into the gap has k < 0). `window`: a y range; default the half of
    the gap next to the wall with the larger |A| (the driven wall); nodes with |A| ≤ 1e-14 max are left out.
    Returns {"decay_length", "phase_speed", "amplitude_fit_r2", "phase_fit_r2", "direction" (±1),
    "window", "amplitude_source" (|A| at the source wall)}.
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
    m = (y >= lo) & (y <= hi)
    m &= positive_for_log(amp)
    ys, As = y[m], A[m]
    slope_a, _, r2_a = linear_fit(ys, np.log(np.abs(As)))
    phase = np.unwrap(np.angle(As))
    k, _, r2_p = linear_fit(ys, phase)
    if slope_a == 0 or k == 0:
        raise AnalysisError("flat amplitude or phase: no travelling, decaying wave")
    src = float(amp[-1] if amp[-1] >= amp[0] else amp[0])
    return clean(
        {
            "decay_length": 1.0 / abs(slope_a),
            "phase_speed": omega / abs(k),
            "amplitude_fit_r2": r2_a,
            "phase_fit_r2": r2_p,
            "direction": 1 if k > 0 else -1,
            "window": [lo, hi],
            "amplitude_source": src,
            **periods_note([fr.t for fr in frames], omega, periods),
        }
    )
