"""Drive protocols and output times, shared by both solvers (pure numpy).

A `DriveSignal` is the wall drive as a function of time: constant, piecewise (holds and linear ramps, so
jumps and inversions are holds with a new value), or oscillation `mean + amplitude·cos(ωt + phase)`.
`breakpoints` lists the times where the signal or its slope jumps: solvers stop there and restart their
integrators (an integrator must never step across a jump).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class DriveSignal:
    """Piecewise-smooth drive. `pieces`: (t_start, t_end, kind, a, b), kind 'hold' (value a) or 'ramp'
    (a → b linearly); after the last piece the last value holds. `osc`: (mean, amplitude, ω, phase)."""

    control: str
    pieces: tuple[tuple[float, float, str, float, float], ...] = ()
    osc: tuple[float, float, float, float] | None = None
    before: float = 0.0  # value for t < 0 (the pre-jump state)
    closed_at: float | None = None  # `until`: at t ≥ closed_at the left limit there (a leg's end)

    @classmethod
    def from_config(cls, drive, scale: float = 1.0) -> DriveSignal:
        """From a `tegap.config.Drive`; `scale` converts units (e.g. γ̇ → V = 2γ̇L)."""
        if drive.oscillation is not None:
            o = drive.oscillation
            osc = (o.mean * scale, o.amplitude * scale, o.omega, o.phase)
            before = drive.initial_value * scale if drive.initial_value is not None else 0.0
            return cls(drive.control, (), osc, before)
        if drive.value is not None:
            v = drive.value * scale
            before = drive.initial_value * scale if drive.initial_value is not None else v
            return cls(drive.control, ((0.0, math.inf, "hold", v, v),), None, before)
        pieces = []
        t0 = 0.0
        prev = (drive.initial_value or 0.0) * scale
        for seg in drive.protocol:
            if seg.ramp_to is not None:
                end = seg.ramp_to * scale
                pieces.append((t0, seg.until, "ramp", prev, end))
            else:
                end = seg.value * scale
                pieces.append((t0, seg.until, "hold", end, end))
            prev = end
            t0 = seg.until
        before = drive.initial_value * scale if drive.initial_value is not None else 0.0
        return cls(drive.control, tuple(pieces), None, before)

    def until(self, t_end: float) -> DriveSignal:
        """The signal as an integrator leg that ends at `t_end` must see it: unchanged before t_end, its
        left limit at t_end (a jump there belongs to the next leg). Without this the last step of a leg
        was evaluated with the value after the jump (`value` is right-continuous)."""
        return replace(self, closed_at=float(t_end))

    def _left_piece(self, t: float) -> int:
        """Index of the piece holding t⁻ (t0 < t), −1 at or before the first start."""
        return bisect.bisect_left(self._table[0], t) - 1

    def _closed(self, t: float) -> bool:
        return self.closed_at is not None and bool(self.pieces) and t >= self.closed_at

    @cached_property
    def _table(
        self,
    ) -> tuple[list[float], np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The pieces as columns (starts as a list for bisect): t0, t1, a, b, is_ramp."""
        cols = list(zip(*self.pieces)) if self.pieces else [(), (), (), (), ()]
        t0, t1, kind, a, b = cols
        arr = [np.array(c, dtype=float) for c in (t0, t1, a, b)]
        return list(t0), arr[0], arr[1], arr[2], arr[3], np.array([k == "ramp" for k in kind])

    def _piece(self, t: float) -> int:
        """Index of the piece holding t (t0 ≤ t), −1 before the first: O(log n) by bisection (the
        linear scan over every piece made a 1000-segment protocol cost minutes, QA 7b)."""
        return bisect.bisect_right(self._table[0], t) - 1

    def value(self, t: float | np.ndarray) -> np.ndarray | float:
        """The drive at time t (vectorised); right-continuous at jumps; after the last piece its
        end value holds; before t = 0 `before`."""
        if self.osc is not None:
            mean, amp, om, ph = self.osc
            return mean + amp * np.cos(om * np.asarray(t) + ph)
        if not self.pieces:
            out = np.zeros(np.shape(t))
            out = np.where(np.asarray(t) < 0, self.before, out)
            return float(out) if np.ndim(out) == 0 else out
        if np.ndim(t) == 0:
            tt = float(t)
            closed = self._closed(tt)
            if closed:
                tt = self.closed_at
            if tt < 0 or (closed and tt <= 0):
                return float(self.before)
            i = self._left_piece(tt) if closed else self._piece(tt)
            t0, t1, kind, a, b = self.pieces[max(i, 0)]
            if i < 0 or tt > t1 or (tt == t1 and not closed):
                return float(b)
            return float(a + (b - a) * (tt - t0) / (t1 - t0)) if kind == "ramp" else float(a)
        if self.closed_at is not None:
            return np.vectorize(self.value, otypes=[float])(t)
        _, t0s, t1s, a_s, b_s, ramp = self._table
        t_arr = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(t0s, t_arr, side="right") - 1, 0, None)
        t0, t1, a, b = t0s[i], t1s[i], a_s[i], b_s[i]
        with np.errstate(invalid="ignore", divide="ignore"):
            along = np.where(ramp[i], a + (b - a) * (t_arr - t0) / (t1 - t0), a)
        out = np.where(t_arr < t1, along, b)
        return np.where(t_arr < 0, self.before, out)

    def rate(self, t: float) -> float:
        """d(drive)/dt at t (0 on holds)."""
        if self.osc is not None:
            mean, amp, om, ph = self.osc
            return -amp * om * math.sin(om * t + ph)
        closed = self._closed(t)
        if closed:
            t = self.closed_at
        i = self._left_piece(t) if closed else self._piece(t)
        if i < 0:
            return 0.0
        t0, t1, kind, a, b = self.pieces[i]
        if t > t1 or (t == t1 and not closed) or kind == "hold":
            return 0.0
        return (b - a) / (t1 - t0)

    def breakpoints(self, t_end: float) -> list[float]:
        """Times in (0, t_end) where the drive or its slope jumps."""
        pts = {p[1] for p in self.pieces if 0 < p[1] < t_end}
        return sorted(pts)

    def magnitude(self) -> float:
        """max |drive| over the whole protocol (a scale for tolerances)."""
        if self.osc is not None:
            mean, amp, _, _ = self.osc
            return abs(mean) + abs(amp)
        vals = [abs(self.before)] + [abs(x) for p in self.pieces for x in (p[3], p[4])]
        return max(vals)

    def initial(self) -> float:
        """The value just after t = 0."""
        return float(self.value(0.0))


def output_times(times, t_end: float) -> np.ndarray:
    """Requested output times (a `tegap.config.OutputTimes`) as an increasing array that includes 0
    and t_end."""
    if times.every is not None:
        n = int(math.floor(t_end / times.every + 1e-9))
        ts = times.every * np.arange(n + 1)
    elif times.list is not None:
        ts = np.asarray(times.list, dtype=float)
    elif times.log is not None:
        ts = np.geomspace(times.log.from_, t_end, times.log.count)
    else:
        ts = np.linspace(0.0, t_end, times.count + 1)
    ts = ts[(ts >= 0) & (ts <= t_end)]
    ts = np.unique(np.concatenate([[0.0], ts, [t_end]]))
    # times within round-off of the next one are that one (QA 10b: every = 0.1745 up to 1.745 gave
    # 10·0.1745 = 1.7449999999999999 and 1.745, two rows); the later is kept, so t_end stays last
    close = np.diff(ts, append=np.inf) <= 1e-12 * max(t_end, 1e-300)
    return ts[~close]


def snap_to_breaks(t_out: np.ndarray, breaks: list[float]) -> np.ndarray:
    """Output times within round-off of a drive breakpoint are that breakpoint (QA 10c: 12·0.3415 =
    4.098000000000001 next to a jump at 4.098 made the gap's next IDA leg start 1 ulp before its
    first target — an IDA flag scikit-sundae does not know, 'internal error: KeyError: -60' — and
    the uniform core write two rows). The frame at a breakpoint holds the state after it."""
    out = np.array(t_out, dtype=float)
    for b in breaks:
        near = np.abs(out - b) <= 1e-12 * max(abs(b), 1e-300)
        out[near] = b
    return np.unique(out)


def segments(t_out: np.ndarray, breaks: list[float]) -> list[np.ndarray]:
    """Split the output times into integration legs that end at the breakpoints: each leg is an array
    of times starting at a breakpoint (or 0) and ending at the next one (or t_end)."""
    edges = [float(t_out[0]), *[b for b in breaks if t_out[0] < b < t_out[-1]], float(t_out[-1])]
    legs = []
    for a, b in zip(edges[:-1], edges[1:]):
        inner = t_out[(t_out > a) & (t_out < b)]
        legs.append(np.concatenate([[a], inner, [b]]))
    return legs
