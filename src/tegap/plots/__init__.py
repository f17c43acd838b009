"""Figures (the only package that imports matplotlib; Figure API, no pyplot state, headless-safe).

`plot_run(run_dir)` draws a run's figures into `run_dir/figures/`; `plot_sweep(sweep_dir)` draws
`figures/sweep_*.png` from `sweep.csv`.
"""

from tegap.plots.run import plot_run
from tegap.plots.sweep import plot_sweep

__all__ = ["plot_run", "plot_sweep"]
