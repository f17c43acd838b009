"""Sweep figures from `sweep.csv`: every scalar result against the swept parameter, one PNG per
summary section (`figures/sweep_final.png`, `sweep_analysis.png`, ...)."""

from __future__ import annotations

import csv
import logging
import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from tegap.plots.common import (
    LABELS,
    LENGTH,
    RATE,
    STRESS,
    TIME,
    UNITLESS,
    new_figure,
    save,
    set_log_if_positive,
    spans_decades,
)
from tegap.results import SWEEP_RESULT_SECTIONS

log = logging.getLogger(__name__)

# the sections drawn, one PNG each (theta_min/theta_first_negative/beyond_yield are diagnostics: in
# sweep.csv, not drawn); columns of any result section are never mistaken for swept parameters
SECTIONS = ("final", "analysis", "energy", "stats", "static_yield")
_META = ("index", "folder", "status", "reason")
_SKIP = ("stats.wall_time_s",)
MAX_PANELS = 12


def _num(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def read_sweep(path: str | os.PathLike[str]) -> tuple[list[str], list[dict[str, str]]]:
    """Header and rows (as text) of a sweep.csv."""
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
        return list(reader.fieldnames or []), rows


def swept_params(header: Sequence[str]) -> list[str]:
    """The swept key paths: the columns that are neither bookkeeping nor results."""
    return [c for c in header if c not in _META and c.split(".", 1)[0] not in SWEEP_RESULT_SECTIONS]


def _x_values(rows: list[dict[str, str]], param: str) -> tuple[np.ndarray, list[str] | None]:
    """Numeric x, or positions 0..n-1 with tick labels for a categorical parameter."""
    raw = [r.get(param, "") for r in rows]
    x = np.array([_num(v) for v in raw])
    if np.all(np.isfinite(x)):
        return x, None
    cats = list(dict.fromkeys(raw))
    return np.array([float(cats.index(v)) for v in raw]), cats


ENERGY = {"gap": "(units of K·L: per wall area)", "uniform": "(units of K: per volume)"}
_COUNTS = ("n_bands", "n_points", "points", "rates")
_LENGTHS = ("d_lever", "interface", "y")
_FRACTIONS = ("threshold", "r2", "yield_margin")


def _ylabel(col: str, solver: str = "gap") -> str:
    """'final.wall_stress' → the field label with units. A sweep.csv column is a summary.json scalar:
    rates (γ̇_band, γ̇_max, …) in 1/time, lengths in L's units, energies per wall area (K·L; K per
    volume on the uniform core: `solver`), times, counts; only what is a ratio is dimensionless (QA 13a:
    the band rates, d_lever and every energy term were labelled '(dimensionless)')."""
    section, _, last = col.rpartition(".")
    if section.startswith("stats") or last in _COUNTS:
        return f"{last} (count)" if last in _COUNTS else last
    if section.startswith("theta_min") and last == "value":
        return LABELS["theta"]
    if last in ("residual", "energy_residual") or last.startswith("residual_rel"):
        return LABELS["residual"]
    if section.startswith("energy"):
        return f"{last} {ENERGY.get(solver, ENERGY['gap'])}"
    if last in LABELS:
        return LABELS[last]
    if last.startswith("gamma_dot") or last.startswith("T_m"):
        return f"{last} {RATE}"
    if last in _LENGTHS or last.startswith("d_"):
        return f"{last} {LENGTH}"
    if last.startswith("t_") or last in ("t_end", "t_reached"):
        return f"{last} {TIME}"
    if last.startswith("sigma"):
        return f"{last} {STRESS}"
    if last in _FRACTIONS:
        return f"{last} {UNITLESS}"
    return last


def _solver_of(sweep_dir: Path, rows: list[dict[str, str]]) -> str:
    """The solver of the sweep's points ("gap", "uniform", "flow_curve"), from the first point's
    summary.json; "gap" when it cannot be read."""
    import json

    for r in rows[:1]:
        try:
            summary = json.loads((sweep_dir / r["folder"] / "summary.json").read_text())
        except (OSError, KeyError, ValueError):
            break
        return "uniform" if summary.get("solver") in ("uniform", "flow_curve") else "gap"
    return "gap"


def plot_sweep(sweep_dir: str | os.PathLike[str]) -> list[Path]:
    """Draw `sweep_dir/figures/sweep_<section>.png` from `sweep_dir/sweep.csv`; returns the files."""
    d = Path(sweep_dir)
    header, rows = read_sweep(d / "sweep.csv")
    params = swept_params(header)
    if not rows or not params:
        log.warning("%s: no rows or no swept parameter, no sweep figures", d)
        return []
    ok = [r for r in rows if r.get("status", "ok") == "ok"]
    n_failed = len(rows) - len(ok)
    solver = _solver_of(d, ok)
    xparam, others = params[0], params[1:]
    groups: dict[tuple[str, ...], list[dict[str, str]]] = {}
    for r in ok:
        groups.setdefault(tuple(r.get(p, "") for p in others), []).append(r)
    xlabel = f"{xparam} (swept)"
    if others and len(ok) > 1 and all(len(g) == 1 for g in groups.values()):
        # zipped lists (or one x per combination): one curve through all points, not one marker
        # per legend entry
        groups = {(): ok}
        xlabel = f"{xparam} (swept, zipped with {', '.join(others)})"
        others = []
    files: list[Path] = []
    for section in SECTIONS:
        cols = [
            c
            for c in header
            if c.startswith(section + ".")
            and c not in _SKIP
            and any(math.isfinite(_num(r.get(c, ""))) for r in ok)
        ]
        constant = [c for c in cols if len({_num(r.get(c, "")) for r in ok}) == 1]
        if constant and len(constant) < len(cols):
            log.debug("sweep %s: constant results not drawn: %s", section, constant)
            cols = [c for c in cols if c not in constant]
        if not cols:
            continue
        if len(cols) > MAX_PANELS:
            log.info("sweep %s: %d results, drawing the first %d", section, len(cols), MAX_PANELS)
            cols = cols[:MAX_PANELS]
        ncols = min(3, len(cols))
        nrows = math.ceil(len(cols) / ncols)
        fig, axes = new_figure(nrows, ncols, size=(4.6 * ncols + 0.6, 3.4 * nrows + 1.0))
        for ax, col in zip(axes.ravel(), cols):
            for key, grp in groups.items():
                x, cats = _x_values(grp, xparam)
                y = np.array([_num(r.get(col, "")) for r in grp])
                order = np.argsort(x)
                x, y = x[order], y[order]
                m = np.isfinite(y)
                lab = ", ".join(f"{p}={v}" for p, v in zip(others, key)) or None
                ax.plot(x[m], y[m], "o-", ms=4, lw=1.3, label=lab)
                if cats is not None:
                    ax.set_xticks(range(len(cats)), cats, rotation=30)
            all_x = np.array([_num(r.get(xparam, "")) for r in ok])
            if spans_decades(all_x, 1.0):
                ax.set_xscale("log")
            all_y = np.array([_num(r.get(col, "")) for r in ok])
            if spans_decades(all_y, 2.0):
                set_log_if_positive(ax, "y", all_y)
            ax.set_xlabel(xlabel)
            ax.set_ylabel(_ylabel(col, solver))
            ax.set_title(col, fontsize=9)
            ax.grid(alpha=0.3, which="both")
            if others:
                ax.legend(fontsize=7)
        for ax in axes.ravel()[len(cols) :]:
            ax.set_visible(False)
        note = f", {n_failed} failed point(s) not shown" if n_failed else ""
        fig.suptitle(f"Sweep {d.name}: {section} results vs {xparam} ({len(ok)} points{note})")
        files.append(save(fig, d / "figures" / f"sweep_{section}.png"))
    from tegap.plots.paper import sweep_figures

    files += sweep_figures(d, params, rows)
    return files
