"""Read a finished (or failed) run folder back: case.yaml, summary.json, history.csv, VTU frames."""

from __future__ import annotations

import dataclasses
import logging
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from tegap.io.history import read_history
from tegap.io.summary import read_summary
from tegap.io.vtu import read_pvd, read_vtu_frame
from tegap.results import Frame

log = logging.getLogger(__name__)


@dataclass
class RunData:
    """What a run folder holds; each part is empty/None when its file is missing."""

    run_dir: Path
    case: dict[str, Any] | None = None
    summary: dict[str, Any] | None = None
    history: dict[str, np.ndarray] | None = None
    frames: list[Frame] = field(default_factory=list)

    @property
    def name(self) -> str:
        if self.summary and self.summary.get("case"):
            return str(self.summary["case"])
        if self.case and self.case.get("name"):
            return str(self.case["name"])
        return self.run_dir.name

    @property
    def is_gap(self) -> bool:
        if self.frames:
            return True
        if self.summary and self.summary.get("solver") == "gap":
            return True
        return bool(self.history) and "wall_stress" in (self.history or {})


def _scalars_at(history: dict[str, np.ndarray] | None, t: float) -> dict[str, float]:
    if not history or "t" not in history or history["t"].size == 0:
        return {}
    i = int(np.argmin(np.abs(history["t"] - t)))
    if not np.isclose(history["t"][i], t, rtol=1e-12, atol=1e-300):
        return {}
    return {k: float(v[i]) for k, v in history.items()}


def finished_summary(run_dir: str | os.PathLike[str], resolved_case: str) -> dict[str, Any] | None:
    """The summary of `run_dir` if it holds a finished run ("ok") of exactly this resolved case
    (`case.yaml` equal to `resolved_case`, tegap version line included), else None (for --resume)."""
    d = Path(run_dir)
    try:
        summary = read_summary(d / "summary.json")
        same = (d / "case.yaml").read_text(encoding="utf-8") == resolved_case
    except (OSError, ValueError):
        return None
    if not isinstance(summary, dict) or summary.get("status") != "ok" or not same:
        return None
    return summary


def load_run(run_dir: str | os.PathLike[str], *, frames: bool = True) -> RunData:
    """Load the files of `run_dir`; with `frames`, every .vtu of `profiles.pvd` as a Frame."""
    d = Path(run_dir)
    if not d.is_dir():
        raise FileNotFoundError(f"{d}: no such run folder")
    data = RunData(run_dir=d)
    if (d / "case.yaml").exists():
        data.case = yaml.safe_load((d / "case.yaml").read_text(encoding="utf-8"))
    if (d / "summary.json").exists():
        data.summary = read_summary(d / "summary.json")
    if (d / "history.csv").exists():
        data.history = read_history(d / "history.csv")
    pvd = d / "profiles.pvd"
    if frames and pvd.exists():
        for t, name in read_pvd(pvd):
            path = d / name
            if not path.exists():
                log.warning("%s lists %s, which is missing", pvd, name)
                continue
            f = read_vtu_frame(path, t)
            data.frames.append(dataclasses.replace(f, scalars=_scalars_at(data.history, t)))
    return data
