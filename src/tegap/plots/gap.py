"""Figures of gap runs: profiles at several output times, space–time maps of γ̇ and T_m, and the wall
histories (stress, velocity, apparent rate, band width)."""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.colors import LogNorm, Normalize

from tegap.plots.common import finite, get, label, new_figure, save, spans_decades, title
from tegap.results import Frame

log = logging.getLogger(__name__)

PROFILE_FIELDS = ("v", "gamma_dot", "T_m", "eps_e")
DENSITY_FIELDS = ("rho2", "mu2")  # added where ρ₂ varies (a mobile or frozen structure density)
MAP_FIELDS = ("gamma_dot", "T_m")
MAX_PROFILES = 7
SYMBOLS = {"gamma_dot": "γ̇", "T_m": "T_m", "theta": "θ", "eps_e": "εₑ", "v": "v", "rho2": "ρ₂"}


def _has_density(frames: Sequence[Frame]) -> bool:
    """ρ₂ in the frames and not uniform in some frame (QA 17 F9: a density run's figures never
    showed ρ₂, the field the case is about)."""
    for f in frames:
        prof = f.profile("rho2")
        if prof is not None:
            r = np.asarray(prof[1], dtype=float)
            r = r[np.isfinite(r)]
            if r.size and r.max() - r.min() > 1e-12 * max(abs(r.max()), 1e-300):
                return True
    return False


def _edges(x: np.ndarray) -> np.ndarray:
    """Cell edges for pcolormesh: midway between the samples, the first and last at the samples
    (with shading='nearest' the first and last cells reached half a spacing beyond the record, so
    frames at 0, 1.1 and 3.6 drew an axis from −0.5 to 4.9: QA 17 F9)."""
    x = np.asarray(x, dtype=float)
    if x.size == 1:
        half = 0.5 * max(abs(float(x[0])), 1.0)
        return np.array([x[0] - half, x[0] + half])
    return np.concatenate([x[:1], 0.5 * (x[1:] + x[:-1]), x[-1:]])


def pick_frames(frames: Sequence[Frame], n: int = MAX_PROFILES) -> list[Frame]:
    """Up to `n` frames spread over the run (log-spaced in index when the times are log-spaced)."""
    if len(frames) <= n:
        return list(frames)
    t = np.array([f.t for f in frames])
    if spans_decades(t[t > 0], 2.0):
        targets = np.geomspace(t[t > 0].min(), t.max(), n - 1)
        idx = {0} | {int(np.argmin(np.abs(t - x))) for x in targets}
    else:
        idx = {int(round(i)) for i in np.linspace(0, len(frames) - 1, n)}
    return [frames[i] for i in sorted(idx)]


def _field(f: Frame, name: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(y, values) on every node of the frame (P2: vertices and midpoints)."""
    return f.profile(name)


def plot_profiles(
    frames: Sequence[Frame], case: Mapping[str, Any] | None, name: str, out: Path
) -> Path:
    """v, γ̇, T_m, εₑ (and ρ₂, μ₂ where ρ₂ varies) across the gap at several output times (colour =
    time)."""
    chosen = pick_frames(frames)
    fields = PROFILE_FIELDS
    if _has_density(frames):  # μ₂ only where ρ₂ is mobile (the frames carry it)
        fields += tuple(d for d in DENSITY_FIELDS if chosen[0].profile(d) is not None)
    rows = (len(fields) + 1) // 2
    fig, axes = new_figure(rows, 2, size=(11.0, 4.0 * rows))
    for ax in axes.ravel()[len(fields) :]:
        ax.set_axis_off()
    cmap = colormaps["viridis"]
    times = np.array([f.t for f in chosen])
    norm = Normalize(
        vmin=times.min(), vmax=times.max() if times.max() > times.min() else times.min() + 1
    )
    for ax, fld in zip(axes.ravel(), fields):
        drawn = False
        for f in chosen:
            prof = _field(f, fld)
            if prof is None:
                continue
            ax.plot(*prof, lw=1.3, color=cmap(norm(f.t)), label=f"t = {f.t:.4g}")
            drawn = True
        if not drawn:
            ax.text(0.5, 0.5, f"no {fld} in the frames", ha="center", transform=ax.transAxes)
        ax.set_xlabel(label("y"))
        ax.set_ylabel(label(fld))
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=2)
    fig.colorbar(
        ScalarMappable(norm=norm, cmap=cmap),
        ax=axes[:, 1].tolist(),
        label=label("t"),
    )
    fig.suptitle(title(case, name, "Profiles across the gap"))
    return save(fig, out)


def _space_time(
    frames: Sequence[Frame], fld: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(y, t, values[t, y]) on the first frame's nodes (other meshes interpolated onto it)."""
    rows, times = [], []
    y0 = None
    for f in frames:
        prof = _field(f, fld)
        if prof is None:
            continue
        y, a = prof
        if y0 is None:
            y0 = y
        rows.append(a if y.shape == y0.shape and np.array_equal(y, y0) else np.interp(y0, y, a))
        times.append(f.t)
    if y0 is None:
        return None
    return y0, np.array(times), np.vstack(rows)


def plot_space_time(
    frames: Sequence[Frame], case: Mapping[str, Any] | None, name: str, out: Path
) -> Path:
    """pcolormesh maps of γ̇(y, t) and T_m(y, t), and ρ₂(y, t) where it varies (log colour scale
    when positive over decades); the axes end at the first and last node and frame."""
    fields = MAP_FIELDS + (("rho2",) if _has_density(frames) else ())
    fig, axes = new_figure(1, len(fields), size=(5.5 * len(fields), 4.8))
    for ax, fld in zip(axes.ravel(), fields):
        st = _space_time(frames, fld)
        if st is None:
            ax.text(0.5, 0.5, f"no {fld} in the frames", ha="center", transform=ax.transAxes)
            continue
        y, t, z = st
        z = np.where(np.isfinite(z), z, np.nan)
        zf = z[np.isfinite(z)]
        norm = None
        if zf.size and np.all(zf >= 0) and zf.max() > 0:
            pos = zf[zf > 0]
            if pos.size and spans_decades(pos, 3.0):
                norm = LogNorm(vmin=max(pos.min(), zf.max() * 1e-6), vmax=zf.max())
                z = np.where(z > 0, z, np.nan)
        mesh = ax.pcolormesh(_edges(y), _edges(t), z, shading="flat", cmap="magma", norm=norm)
        fig.colorbar(mesh, ax=ax, label=label(fld))
        if t.size > 2 and t[0] >= 0 and spans_decades(t[t > 0], 2.0) and np.all(np.diff(t) > 0):
            ax.set_yscale("symlog", linthresh=float(t[t > 0].min()))
        ax.set_xlabel(label("y"))
        ax.set_ylabel(label("t"))
        ax.set_title(f"{SYMBOLS.get(fld, fld)}(y, t)")
    fig.suptitle(title(case, name, "Space–time maps"))
    return save(fig, out)


def plot_wall(
    h: Mapping[str, np.ndarray], case: Mapping[str, Any] | None, name: str, out: Path
) -> Path:
    """Wall stress, wall velocity (and apparent rate, band width when present) against time."""
    cols = [c for c in ("wall_stress", "wall_velocity", "apparent_rate", "band_width") if c in h]
    cols = [c for c in cols if finite(h[c]).any()] or cols[:2]
    n = max(len(cols), 1)
    fig, axes = new_figure(n, 1, size=(7.5, 2.6 * n + 0.8))
    t = h["t"]
    for ax, c in zip(axes.ravel(), cols):
        m = finite(t, h[c])
        ax.plot(t[m], h[c][m], lw=1.5)
        ax.set_ylabel(label(c))
        ax.grid(alpha=0.3)
        if spans_decades(t[t > 0], 2.0):
            ax.set_xscale("log")
    axes[-1, 0].set_xlabel(label("t"))
    control = get(case, "drive.control", "rate")
    fig.suptitle(title(case, name, f"Wall histories ({control} control)"))
    return save(fig, out)


def plot_gap(
    h: Mapping[str, np.ndarray] | None,
    frames: Sequence[Frame],
    case: Mapping[str, Any] | None,
    name: str,
    fig_dir: Path,
) -> list[Path]:
    """All gap-run figures into `fig_dir` (profile figures only when frames with profiles exist)."""
    files = []
    with_profiles = [f for f in frames if f.y_nodes is not None and f.point_data]
    if with_profiles:
        files.append(plot_profiles(with_profiles, case, name, fig_dir / "profiles.png"))
        files.append(plot_space_time(with_profiles, case, name, fig_dir / "space_time.png"))
    else:
        log.info("%s: no profiles (VTU off and no frames given): wall histories only", name)
    if h is not None and "t" in h and h["t"].size:
        files.append(plot_wall(h, case, name, fig_dir / "wall.png"))
    return files
