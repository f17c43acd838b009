"""Prescribed profiles in y (frozen ρ₂, initial fields) and the material jumps the mesh must resolve.

A `tegap.config.Profile` is one of (MODEL.md §2.6): uniform {value} · step {y0, left, right} ·
band {y1, y2, inside, outside} · tanh {y0, left, right, width} · table {y, values} (piecewise linear).
"""

from __future__ import annotations

from tegap.config.profile_values import evaluate, field_value

__all__ = ["evaluate", "field_value", "jumps"]


def jumps(profile) -> list[float]:
    """Positions where the profile is discontinuous (mesh nodes go there)."""
    if profile is None:
        return []
    if profile.type == "step":
        return [float(profile.y0)]
    if profile.type == "band":
        return [float(profile.y1), float(profile.y2)]
    if profile.type == "table":
        return [float(v) for v in profile.y]  # kinks: nodes there keep the interpolation exact
    return []
