"""Shared figure helpers: Figure API only (no pyplot state), atomic PNG saving, titles and labels."""

from __future__ import annotations

import io
import logging
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from tegap.io.atomic import atomic_write_bytes

log = logging.getLogger(__name__)

DPI = 120
UNITLESS = "(dimensionless)"

# Axis labels of the quantities tegap writes. The model has no built-in units: every quantity is in
# the units of the case's inputs (stress in the units of K, time in those of 1/γ̇ and τ, length in those
# of L); strains are dimensionless.
STRESS = "(units of K)"
TIME = "(time units of the case)"
RATE = "(1/time)"
LENGTH = "(length units of L)"
LABELS = {
    "t": f"time t {TIME}",
    "y": f"position across the gap y {LENGTH}",
    "v": "velocity v (length/time)",
    "gamma_dot": f"shear rate γ̇ {RATE}",
    "sigma": f"shear stress σ {STRESS}",
    "sigma_e": f"elastic stress σᵉ {STRESS}",
    "eps_e": f"elastic strain εₑ {UNITLESS}",
    "eps_d": f"strain εd {UNITLESS}",
    "T_m": f"meso-temperature T_m {RATE}",
    "theta": "θ = T_m² (1/time²)",
    "rho2": f"structure density ρ₂ {UNITLESS}",
    "mu2": f"chemical potential μ₂ {STRESS}",
    "dissipation": "dissipation rate (stress/time)",
    "wall_stress": f"wall stress Σ {STRESS}",
    "wall_velocity": "wall velocity V (length/time)",
    "apparent_rate": f"apparent rate {RATE}",
    "band_width": f"band width d {LENGTH}",
    "eps_e_mean": f"mean elastic strain ⟨εₑ⟩ {UNITLESS}",
    "T_m_mean": f"mean meso-temperature ⟨T_m⟩ {RATE}",
    "energy_residual": "relative energy residual (dimensionless)",
    "N1": f"first normal stress difference N₁ {STRESS}",
    "strain": f"strain γ {UNITLESS}",
    "d": f"band width d {LENGTH}",
    "G1": f"storage modulus G′ {STRESS}",
    "G2": f"loss modulus G″ {STRESS}",
    "residual": "relative energy residual (dimensionless)",
    "phase_speed": "phase speed (length/time)",
    "decay_length": f"decay length {LENGTH}",
    "length": f"decay length {LENGTH}",
}

_FIG_RE = re.compile(r"\b(?:Fig(?:ure|s)?\.?|Figs?\.)\s*\(?\d+[a-z]?(?:\([a-z]\))?", re.IGNORECASE)
_EQ_RE = re.compile(r"\bEqs?\.\s*\(\d+[a-z]?\)(?:\s*[-–]\s*\(\d+[a-z]?\))?")


def label(name: str) -> str:
    """Axis label with units for a field or column name (the name itself when unknown)."""
    return LABELS.get(name, name)


def paper_figure(description: str | None) -> str | None:
    """'Fig. 7' if the case description names a paper figure (else an equation, 'Eq. (39)'), or None."""
    if not description:
        return None
    m = _FIG_RE.search(description) or _EQ_RE.search(description)
    return m.group(0) if m else None


def title(case: Mapping[str, Any] | None, name: str, what: str) -> str:
    """'<what> — <case name> (paper Fig. N)'."""
    fig = paper_figure((case or {}).get("description"))
    text = f"{what} — {name}"
    return f"{text} (paper {fig})" if fig else text


def new_figure(
    nrows: int = 1, ncols: int = 1, *, size: tuple[float, float] | None = None
) -> tuple[Figure, np.ndarray]:
    """A Figure (not registered with pyplot) and its axes as a 2D array."""
    w, h = size or (5.0 * ncols + 1.0, 3.6 * nrows + 0.8)
    fig = Figure(figsize=(w, h), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def save(fig: Figure, path: Path) -> Path:
    """Render to PNG in memory, then write atomically (a killed run leaves no truncated PNG)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, buf.getvalue())
    log.debug("wrote %s", path)
    return path


def finite(*arrays: np.ndarray) -> np.ndarray:
    """Mask of entries finite in every array."""
    mask = np.ones(np.shape(arrays[0]), dtype=bool)
    for a in arrays:
        mask &= np.isfinite(a)
    return mask


def spans_decades(x: np.ndarray, decades: float = 1.5) -> bool:
    """True when x is positive and spans more than `decades` decades (worth a log axis)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 2 or np.any(x <= 0):
        return False
    return bool(np.log10(x.max() / x.min()) > decades)


def set_log_if_positive(ax: Axes, axis: str, values: np.ndarray) -> bool:
    """Log scale on `axis` ('x'/'y') when every finite value is positive; returns whether it did."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size and np.all(v > 0) and v.max() > v.min():
        (ax.set_xscale if axis == "x" else ax.set_yscale)("log")
        return True
    return False


def get(d: Mapping[str, Any] | None, path: str, default: Any = None) -> Any:
    """Nested lookup 'a.b.c' in plain dicts (None-safe)."""
    node: Any = d
    for part in path.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return default
        node = node[part]
    return node if node is not None else default
