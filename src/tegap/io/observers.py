"""`OutputObserver`: writes a run's output folder as the solver reports (INTERFACE.md).

- `start(meta)`: creates the folder, writes `case.yaml` (the resolved case + version) and an empty
  `history.csv` (header only: `meta.columns` then extra scalars of the first frame);
- `frame(f)`: appends a history row; for gap frames (with `y_nodes`) and `case.output.vtu`, writes
  `profiles_NNNN.vtu` and rewrites `profiles.pvd`; keeps the frame in `self.recorder`;
- `finish(final)`: writes `summary.json` with status "ok";
- `fail(exc)`: writes `summary.json` with status "failed" and "reason" (the exception's message).

Before `finish` the driver may fill `summary_extra` (e.g. {"analysis": {...}}); it is merged into the
summary last (nested dicts merged key by key). Every file is written atomically.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from tegap.errors import RunFailure
from tegap.io.atomic import atomic_write_text
from tegap.io.checkpoint import CHECKPOINT_NAME
from tegap.io.history import HistoryWriter
from tegap.io.summary import make_summary, write_summary
from tegap.io.vtu import VtuSeriesWriter
from tegap.results import GAP_COLUMNS, UNIFORM_COLUMNS, Final, Frame, Recorder, RunMeta

log = logging.getLogger(__name__)

CASE_NAME = "case.yaml"
HISTORY_NAME = "history.csv"
SUMMARY_NAME = "summary.json"
FIGURES_DIR = "figures"

_FINAL_KEYS = {
    "gap": ("t", "wall_stress", "wall_velocity", "apparent_rate"),
    "uniform": ("t", "sigma", "gamma_dot", "eps_e", "eps_d", "T_m"),
}


def deep_merge(base: dict[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    """`base` updated by `extra`, merging nested mappings instead of replacing them."""
    out = dict(base)
    for k, v in extra.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = deep_merge(dict(out[k]), v)
        else:
            out[k] = v
    return out


def failure_reason(exc: BaseException) -> str:
    """The user-facing reason of a failure: `RunFailure.as_dict()["reason"]`, else the message."""
    if isinstance(exc, RunFailure):
        return str(exc.as_dict()["reason"])
    text = str(exc)
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


class OutputObserver:
    """Observer that writes case.yaml, history.csv, VTU/PVD and summary.json into `out_dir`.

    `resume=True` keeps the rows / VTU frames already in `out_dir` (for a restart from a checkpoint);
    frames re-reported at or after the restart time replace the old ones.
    """

    def __init__(
        self,
        out_dir: str | os.PathLike[str],
        case: Any,
        version: str | None = None,
        *,
        resume: bool = False,
    ) -> None:
        self.out_dir = Path(out_dir)
        self.case = case
        self.version = version
        self.resume = resume
        self.recorder = Recorder()
        self.summary_extra: dict[str, Any] = {}
        self.summary: dict[str, Any] | None = None
        self.meta: RunMeta | None = None
        self._history: HistoryWriter | None = None
        self._vtu: VtuSeriesWriter | None = None
        self._case_written = False
        self._made_dir = not self.out_dir.exists()

    def discard(self) -> None:
        """Remove what this run wrote (a case refused once the solver looked at it: no half-written
        run folder is left, and a folder this run created goes too). Not for a resumed run."""
        if self.resume:
            return
        d = self.out_dir
        for path in [self.case_path, self.history_path, d / SUMMARY_NAME, d / "profiles.pvd"]:
            if path.is_file():
                path.unlink()
        for path in d.glob("profiles_*.vtu") if d.is_dir() else []:
            path.unlink()
        if self._made_dir and d.is_dir() and not any(d.iterdir()):
            d.rmdir()

    # ------------------------------------------------------------------------------ paths
    @property
    def case_path(self) -> Path:
        return self.out_dir / CASE_NAME

    @property
    def history_path(self) -> Path:
        return self.out_dir / HISTORY_NAME

    @property
    def summary_path(self) -> Path:
        return self.out_dir / SUMMARY_NAME

    @property
    def checkpoint_path(self) -> Path:
        return self.out_dir / CHECKPOINT_NAME

    @property
    def frames(self) -> list[Frame]:
        return self.recorder.frames

    # --------------------------------------------------------------------------- observer
    def _write_case(self) -> None:
        from tegap.config import dump_case

        self.out_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_text(self.case_path, dump_case(self.case, self.version))
        self._case_written = True

    def _clear_previous(self) -> None:
        """A fresh run into a folder that holds an earlier run: remove that run's outputs (its VTU
        frames, checkpoint, summary, history, figures), so none of them pass for this run's. Only
        tegap's own file names are touched; anything else in the folder stays."""
        d = self.out_dir
        if not d.is_dir():
            return
        stale = [d / SUMMARY_NAME, d / CHECKPOINT_NAME, self.history_path, d / "profiles.pvd"]
        stale += sorted(d.glob("profiles_*.vtu")) + sorted((d / "figures").glob("*.png"))
        removed = 0
        for path in stale:
            if path.is_file():
                path.unlink()
                removed += 1
        if removed:
            log.info("%s: removed %d output files of an earlier run", d, removed)

    def start(self, meta: RunMeta) -> None:
        self.meta = meta
        self.recorder.start(meta)
        if not self.resume:
            self._clear_previous()
        self._write_case()
        if meta.columns:
            self._history = HistoryWriter(self.history_path, meta.columns, resume=self.resume)
        log.info("writing %s (%s solver)", self.out_dir, meta.solver)

    def _open_history(self, frame: Frame) -> HistoryWriter:
        """The writer for the first frame: header = meta.columns, then the frame's extra scalars."""
        columns = list(self.meta.columns) if self.meta is not None else []
        if not columns:
            columns = list(GAP_COLUMNS if frame.y_nodes is not None else UNIFORM_COLUMNS)
        columns += [k for k in frame.scalars if k not in columns]
        if self._history is not None and tuple(columns) == self._history.columns:
            return self._history
        return HistoryWriter(self.history_path, columns, resume=self.resume)

    def frame(self, frame: Frame) -> None:
        self.recorder.frame(frame)
        if len(self.recorder.frames) == 1:
            self._history = self._open_history(frame)
        assert self._history is not None
        self._history.append({"t": frame.t, **frame.scalars})
        if frame.y_nodes is not None and getattr(self.case.output, "vtu", True):
            if self._vtu is None:
                self._vtu = VtuSeriesWriter(self.out_dir, "profiles", resume=self.resume)
            self._vtu.write(frame)

    def flush(self) -> None:
        """Put every row and frame listed so far on disk (history.csv, the .pvd): at the end of a run,
        at a failure or an interruption, and before a checkpoint, so --resume finds them."""
        if self._history is not None:
            self._history.flush()
        if self._vtu is not None:
            self._vtu.flush()

    def _solver(self) -> str:
        return self.meta.solver if self.meta is not None else "unknown"

    def _base(self, status: str) -> dict[str, Any]:
        return make_summary(
            case=self.case.name,
            solver=self._solver(),
            status=status,
            t_end=self.case.time.t_end,
            version=self.version,
        )

    def _write(self, summary: dict[str, Any]) -> dict[str, Any]:
        summary = deep_merge(summary, self.summary_extra)
        if not self._case_written:
            self._write_case()
        self.summary = summary
        write_summary(self.summary_path, summary)
        return summary

    def finish(self, final: Final) -> None:
        self.flush()
        self.recorder.finish(final)
        summary = self._base("ok")
        summary["final"] = dict(final.final)
        summary["energy"] = dict(final.energy)
        summary["stats"].update(final.stats)
        extra = dict(final.extra)
        if isinstance(extra.get("analysis"), Mapping):
            summary["analysis"] = dict(extra.pop("analysis"))
        for k, v in extra.items():
            summary.setdefault(k, v)
        t_last = summary["final"].get("t")
        if isinstance(extra.get("static_yield"), Mapping) and t_last is not None:
            if t_last < self.case.time.t_end:  # a terminal event: `final` is the state there
                summary["t_reached"] = t_last
                summary["stopped"] = "static_yield"
        self._write(summary)
        log.info("run finished: %s", self.summary_path)

    def fail(self, failure: Exception) -> None:
        self.flush()
        self.recorder.fail(failure)
        summary = self._base("failed")
        summary["reason"] = failure_reason(failure)
        if isinstance(failure, RunFailure):
            summary["failure"] = failure.as_dict()
        else:
            summary["failure"] = {"reason": summary["reason"], "kind": type(failure).__name__}
        if self.recorder.frames:
            last = self.recorder.frames[-1]
            keys = _FINAL_KEYS.get(self._solver(), tuple(last.scalars))
            summary["final"] = {
                "t": last.t,
                **{k: last.scalars[k] for k in keys if k in last.scalars},
            }
            summary["t_reached"] = last.t
            if "energy_residual" in last.scalars:  # the budget as of the last output frame
                summary["energy"] = {"residual": last.scalars["energy_residual"], "t": last.t}
        summary["stats"].update(getattr(failure, "stats", None) or {})
        for k, v in (getattr(failure, "extra", None) or {}).items():
            if v:
                summary.setdefault(k, v)
        self._write(summary)
        log.info("run failed (%s): %s", summary["reason"], self.summary_path)
