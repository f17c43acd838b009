"""`plot_run(run_dir)`: (re)draw the figures of one run folder into `run_dir/figures/`."""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from pathlib import Path

from tegap.io.rundir import load_run
from tegap.plots.gap import plot_gap
from tegap.plots.paper import hysteresis, static_yield
from tegap.plots.uniform import plot_uniform
from tegap.results import Frame

log = logging.getLogger(__name__)

FIGURES = "figures"


def plot_run(run_dir: str | os.PathLike[str], frames: Sequence[Frame] | None = None) -> list[Path]:
    """Draw the figures of `run_dir` from its files (history.csv, summary.json, case.yaml, VTU).

    `frames`: gap frames already in memory (e.g. the driver's Recorder), used instead of reading the
    VTU files back (needed when `output.vtu` is off). Returns the PNG paths written.
    """
    d = Path(run_dir)
    run = load_run(d, frames=frames is None)
    if frames is not None:
        run.frames = [f for f in frames if f.y_nodes is not None]
    fig_dir = d / FIGURES
    gap = run.is_gap or bool(run.summary and run.summary.get("solver") == "gap")
    if gap:
        files = plot_gap(run.history, run.frames, run.case, run.name, fig_dir)
    elif run.history is not None and "t" in run.history:
        files = plot_uniform(run.history, run.case, run.summary, run.name, fig_dir)
        files += hysteresis(run.history, run.case, run.name, fig_dir)
        files += static_yield(run.history, run.case, run.summary, run.name, fig_dir)
    else:
        log.warning("%s: no history.csv, nothing to plot", d)
        files = []
    log.info("%s: %d figure(s) in %s", run.name, len(files), fig_dir)
    return files
