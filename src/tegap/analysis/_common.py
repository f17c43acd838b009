"""Shared helpers: profiles out of a `Frame`, guarded log-linear fits, harmonic projection, JSON-safe dicts."""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from tegap.results import Frame

log = logging.getLogger(__name__)


class AnalysisError(ValueError):
    """A measurement is not defined for this profile (flat, empty, non-finite, ...)."""


def profile(frame: Frame, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(y, values) of field `name`: nodal `point_data` on `y_nodes`, else element means of `cell_data`
    placed at the element midpoints. Raises AnalysisError when the frame has no such profile."""
    if frame.y_nodes is None:
        raise AnalysisError("frame has no y_nodes (a uniform run has no profile)")
    y = np.asarray(frame.y_nodes, dtype=float)
    if y.ndim != 1 or y.size < 2:
        raise AnalysisError("y_nodes must be a 1D array of at least 2 nodes")
    if name in frame.point_data and np.size(frame.point_data[name]) == y.size:
        vals = np.asarray(frame.point_data[name], dtype=float)
    elif name in frame.cell_data and np.size(frame.cell_data[name]) == y.size - 1:
        vals = np.asarray(frame.cell_data[name], dtype=float)
        y = 0.5 * (y[1:] + y[:-1])
    else:
        raise AnalysisError(f"frame has no profile of {name!r}")
    if not (np.all(np.isfinite(vals)) and np.all(np.isfinite(y))):
        raise AnalysisError(f"profile {name!r} is not finite")
    if np.any(np.diff(y) <= 0):
        raise AnalysisError("y_nodes must be strictly increasing")
    return y, vals


def trapezoid(x: np.ndarray, f: np.ndarray) -> float:
    """∫ f dx of the piecewise-linear interpolant (0 for fewer than two points)."""
    if x.size < 2:
        return 0.0
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))


def linear_fit(x: np.ndarray, z: np.ndarray) -> tuple[float, float, float]:
    """Least-squares z ≈ c + s·x: (s, c, r²), r² = 1 − SS_res/SS_tot (1 when z is exactly linear and
    not constant; 0 for a constant z with a perfect fit is reported as 1). Needs ≥ 3 points."""
    if x.size < 3:
        raise AnalysisError(f"need at least 3 points for a fit, got {x.size}")
    xm = x.mean()
    dx = x - xm
    sxx = float(np.dot(dx, dx))
    if not sxx > 0:
        raise AnalysisError("fit abscissae coincide")
    s = float(np.dot(dx, z - z.mean())) / sxx
    c = float(z.mean() - s * xm)
    res = z - (c + s * x)
    ss_res = float(np.dot(res, res))
    dz = z - z.mean()
    ss_tot = float(np.dot(dz, dz))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    return s, c, r2


WINDOW_SLACK = (
    1e-9  # relative to the gap width: a node on a window edge is inside in any length unit
)


def in_window(x: np.ndarray, lo: float, hi: float, length: float) -> np.ndarray:
    """lo ≤ x ≤ hi up to WINDOW_SLACK·length. The user's window edges are exact numbers and mesh nodes
    are sums of element sizes: in mm the node at an edge fell 1 ulp outside ([3, 12] → [0.003, 0.012]
    dropped 37 → 36 points and moved a decay length by 1e-4, 1000× rtol; QA 8a)."""
    tol = WINDOW_SLACK * abs(length)
    return (x >= lo - tol) & (x <= hi + tol)


def positive_for_log(values: np.ndarray, rel: float = 1e-14) -> np.ndarray:
    """Mask of entries safe to take the log of: > 0 and > rel·max|values| (guards log 0)."""
    vmax = float(np.max(np.abs(values))) if values.size else 0.0
    return (values > 0) & (values > rel * vmax)


def harmonic(t: np.ndarray, s: np.ndarray, omega: float, drift: bool = False) -> np.ndarray:
    """Complex amplitude(s) Â of s(t) ≈ c₀ [+ c₁t] + Re[Â e^{−iωt}] = c₀ + a cos ωt + b sin ωt, Â = a + ib.

    Least-squares projection onto {1, (t), cos ωt, sin ωt}: for samples uniform over whole periods it is
    the Fourier (lock-in) projection Â = (2/T)∫ s e^{iωt} dt; for uneven sampling or fractional periods
    it stays unbiased for a pure harmonic. `s` may be (nt,) or (nt, ny); returns () or (ny,).
    `drift` adds the linear term (a strain that grows with a mean rate).
    """
    t = np.asarray(t, dtype=float)
    cols = [np.ones_like(t)]
    if drift:
        cols.append(t - t.mean())
    cols += [np.cos(omega * t), np.sin(omega * t)]
    B = np.stack(cols, axis=1)
    if t.size < B.shape[1] + 1:
        raise AnalysisError(f"need at least {B.shape[1] + 1} samples in the lock-in window")
    if np.linalg.matrix_rank(B) < B.shape[1]:
        raise AnalysisError("samples do not resolve the harmonic (aliased sampling)")
    coef, *_ = np.linalg.lstsq(B, np.asarray(s, dtype=float), rcond=None)
    return coef[-2] + 1j * coef[-1]


def last_periods(t: np.ndarray, omega: float, periods: float) -> np.ndarray:
    """Mask of the samples in the half-open window (t_end − periods·2π/ω, t_end].

    Half-open so that uniform samples over whole periods do not count the same phase twice (then the
    projection is exactly orthogonal to the other harmonics). Raises AnalysisError when the record is
    shorter than half a period."""
    t = np.asarray(t, dtype=float)
    if t.size == 0:
        raise AnalysisError("no samples")
    span = periods * 2.0 * math.pi / omega
    t_end = float(t[-1])
    if t_end - float(t[0]) < 0.5 * 2.0 * math.pi / omega:
        raise AnalysisError("record shorter than half a period")
    return t > t_end - span * (1.0 - 1e-9)


def periods_note(t: np.ndarray, omega: float, periods: float) -> dict[str, Any]:
    """{"periods_used", and "warning" when the record is shorter than the `periods` asked}: the window
    of `last_periods` then holds the whole record, start-up transient included."""
    t = np.asarray(t, dtype=float)
    covered = (float(t[-1]) - float(t[0])) * omega / (2.0 * math.pi)
    used = min(covered, periods)
    if covered >= periods * (1.0 - 1e-9):
        return {"periods_used": periods}
    msg = f"the record covers {covered:.3g} periods, fewer than the {periods:g} asked (start-up included)"
    return {"periods_used": used, "warning": msg}


def clean(obj: Any) -> Any:
    """JSON-safe copy: numpy scalars → float/int, non-finite floats → None, tuples → lists."""
    if isinstance(obj, dict):
        return {str(k): clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [clean(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else None
    return obj
