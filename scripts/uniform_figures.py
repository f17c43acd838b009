#!/usr/bin/env python3
"""Run every shipped uniform case and copy its paper-style figure to docs/figures/ (for the README).

Usage: .venv/bin/python scripts/uniform_figures.py [--out runs/uniform-figures]
"""

from __future__ import annotations

import argparse
import logging
import shutil
from pathlib import Path

from tegap.config.load import case_from_dict, read_yaml
from tegap.run import run_case
from tegap.sweep import run_sweep, sweep_points

ROOT = Path(__file__).resolve().parents[1]
PREFERRED = (
    "sweep_moduli.png",
    "sweep_histories.png",
    "flow_curve.png",
    "static_yield.png",
    "hysteresis.png",
    "rate.png",
    "stress.png",
)

# where the first figure found is not the one the README's table describes
FIRST = {"aging": ("histories.png",)}  # T_m's decay at rest: rate.png only shows σ relaxing


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default=str(ROOT / "runs" / "uniform-figures"))
    args = ap.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    dest = ROOT / "docs" / "figures"
    dest.mkdir(parents=True, exist_ok=True)
    for path in sorted((ROOT / "cases" / "uniform").glob("*.yaml")):
        raw = read_yaml(path)
        case = case_from_dict(raw, source=str(path))
        out = Path(args.out) / case.name
        if case.sweep is not None:
            run_sweep(sweep_points(case, raw, source=str(path)), out, workers=1, quiet=True)
        else:
            run_case(case, out, quiet=True)
        figs = out / "figures"
        for name in (*FIRST.get(case.name, ()), *PREFERRED):
            if (figs / name).exists():
                shutil.copy(figs / name, dest / f"uniform-{case.name}.png")
                logging.info("%s: %s", case.name, name)
                break


if __name__ == "__main__":
    main()
