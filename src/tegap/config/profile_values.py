"""Values of a `tegap.config.Profile` (or of an initial-field number) at positions y: the one
evaluation the gap discretisation (`tegap.gap.profiles`) and the case rules (`solver_rules`) share.

A profile is one of (MODEL.md §2.6): uniform {value} · step {y0, left, right} · band {y1, y2, inside,
outside} · tanh {y0, left, right, width} · table {y, values} (piecewise linear).
"""

from __future__ import annotations

import numpy as np


def evaluate(profile, y: np.ndarray) -> np.ndarray:
    """The profile at positions y (vectorised). Steps take `right` at y ≥ y0; bands are closed."""
    y = np.asarray(y, dtype=float)
    p = profile
    if p.type == "uniform":
        return np.full(y.shape, float(p.value))
    if p.type == "step":
        return np.where(y < p.y0, float(p.left), float(p.right))
    if p.type == "band":
        inside = (y >= p.y1) & (y <= p.y2)
        return np.where(inside, float(p.inside), float(p.outside))
    if p.type == "tanh":
        s = 0.5 * (1.0 + np.tanh((y - p.y0) / p.width))
        return p.left + (p.right - p.left) * s
    if p.type == "table":
        return np.interp(y, np.asarray(p.y, dtype=float), np.asarray(p.values, dtype=float))
    raise ValueError(f"unknown profile type {p.type!r}")


def field_value(spec, y: np.ndarray) -> np.ndarray:
    """An initial-field spec (a number or a Profile) at positions y."""
    if isinstance(spec, (int, float)):
        return np.full(np.shape(y), float(spec))
    return evaluate(spec, y)
