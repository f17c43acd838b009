"""The run driver: one case → one output folder (INTERFACE.md), whatever the solver.

A solver makes steps and reports frames; this driver wires the observers (writers, progress, an in-memory
recorder), runs the analyses of `case.analysis` on the recorded frames, and draws the figures. A failing run
keeps what it wrote and ends with `summary.json` `status: failed` and the reason.
"""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path
from typing import Any

from tegap import __version__, interrupt
from tegap.config import Case, is_uniform
from tegap.config.solver_rules import case_notes
from tegap.errors import CaseError, RunFailure
from tegap.results import Fanout, Final, Frame, Recorder, RunMeta

log = logging.getLogger(__name__)


def choose_solver(case: Case) -> str:
    """'flow_curve', 'uniform' or 'gap'.

    `auto` runs a uniform case on the ODE core (MODEL.md §3) when it is written in uniform form (no
    `gap:` section, `drive.value` = γ̇); a case with a `gap:` section asks for the gap — its mesh, its
    profiles, and `drive.value` read as the wall velocity V — and gets the gap solver, so the meaning
    of `drive.value` and the outputs never depend on which solver `auto` picked."""
    if case.flow_curve is not None:
        return "flow_curve"
    if case.solver == "gap":
        return "gap"
    if case.solver == "uniform":
        return "uniform"
    return "uniform" if case.gap is None and is_uniform(case) else "gap"


class Progress:
    """Progress on stderr: a bar when stderr is a terminal, else one log line per output time."""

    def __init__(self, quiet: bool = False, stream: Any = None) -> None:
        self.quiet = quiet
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t_end = 1.0
        self.name = ""
        self.count = 0
        self.checkpointed = False  # gap runs with checkpoints stop after writing one instead

    def start(self, meta: RunMeta) -> None:
        self.t_end = meta.case.time.t_end
        self.name = meta.case.name
        self.t0 = time.perf_counter()

    def frame(self, frame: Frame) -> None:
        self.count += 1
        if interrupt.requested() and not self.checkpointed and frame.t < self.t_end:
            raise interrupt.Interrupted(t=frame.t)  # (the frame at t_end completes the run)
        if self.quiet:
            return
        frac = min(1.0, frame.t / self.t_end) if self.t_end > 0 else 1.0
        if self.tty:
            n = int(30 * frac)
            self.stream.write(
                f"\r{self.name}: [{'#' * n}{'.' * (30 - n)}] {100 * frac:5.1f}%  t = {frame.t:.4g}"
            )
            self.stream.flush()
        else:
            self.stream.write(f"{self.name}: output {self.count} at t = {frame.t:.6g}\n")

    def _close(self) -> None:
        if self.tty and not self.quiet:
            self.stream.write("\n")
            self.stream.flush()

    def finish(self, final: Final) -> None:
        self._close()

    def fail(self, failure: Exception) -> None:
        self._close()


def preflight(case: Case) -> list[str]:
    """Notes on the run's start, found without running it (`tegap check`), and the CaseError a run
    would raise there: a critical start under a stress no steady state exists for. A start outside the
    quartic energy's yield circle (Eq. (18)) gets a note: the run reports static yield at t = 0.
    Only where a start can meet either (a quartic energy, or a critical start under stress control):
    a gap problem is built for it."""
    kind = choose_solver(case)
    branch = uniform_notes(case, kind)
    quartic = case.material.elasticity.law == "quartic"
    stress_critical = case.initial.critical and case.drive.control == "stress"
    if kind == "flow_curve" or not (quartic or stress_critical):
        return branch
    if kind == "uniform":
        from tegap.uniform.core import preflight as start_check
    else:
        from tegap.gap.solve import preflight as start_check
    found = start_check(case)
    if found is None:
        return branch
    where = f" at y = {found['y']:.4g}" if found.get("y") is not None else ""
    return branch + [
        f"the start lies outside the yield circle of the quartic energy (r = {found['radius']:.4g} "
        f"r_Y{where}, Eq. (18)): elasticity is lost there, and the run reports static_yield at "
        "t = 0 and stops (a critical start takes the steady state inside the circle when there is "
        "one, else rest)"
    ]


def uniform_notes(case: Case, kind: str) -> list[str]:
    """Notes on a uniform run's held rates where the steady flow curve falls (homogeneous flow is
    unstable there: `tegap.uniform.stability`)."""
    if kind != "uniform":
        return []
    from tegap.uniform.stability import decreasing_branch_notes

    return decreasing_branch_notes(case)


def _solver_fn(kind: str):
    if kind == "flow_curve":
        from tegap.uniform import flow_curve

        return flow_curve
    if kind == "uniform":
        from tegap.uniform import solve

        return solve
    from tegap.gap import solve

    return solve


def run_case(
    case: Case,
    out_dir: str | Path | None = None,
    *,
    quiet: bool = False,
    resume: bool = False,
    plots: bool | None = None,
) -> dict:
    """Run `case`, writing the INTERFACE.md outputs to `out_dir` (default `runs/<name>/`).

    Returns the summary dict (as written to summary.json). Raises `RunFailure` after writing a failed
    summary when the run stops early.
    """
    from tegap.analysis.dispatch import run_analysis, unavailable
    from tegap.io.observers import OutputObserver

    out = Path(out_dir) if out_dir is not None else Path("runs") / case.name
    kind = choose_solver(case)
    if resume:
        done = already_finished(case, out)
        if done is not None:
            return done
    writer = OutputObserver(out, case, __version__, resume=resume)
    notes = case_notes(case) + uniform_notes(case, kind)
    for note in notes:
        log.warning("%s: %s", case.name, note)
    if notes:
        writer.summary_extra["notes"] = notes
    recorder = Recorder()
    progress = Progress(quiet=quiet)
    observer = Fanout(recorder, writer, progress)
    solve = _solver_fn(kind)
    kwargs: dict[str, Any] = {}
    if kind == "gap":
        kwargs.update(_gap_restart_kwargs(case, out, resume, before=writer.flush))
        progress.checkpointed = "checkpoint" in kwargs
    t0 = time.perf_counter()
    # what a failed summary says of the analyses asked for, whichever way the run stops (replaced below)
    writer.summary_extra["analysis"] = unavailable(case, "the run failed: no final state")
    try:
        final = solve(case, observer, **kwargs)
    except RunFailure as failure:
        writer.summary_extra["stats"] = {"wall_time_s": time.perf_counter() - t0}
        observer.fail(failure)
        raise
    except (
        ArithmeticError,
        MemoryError,
    ) as exc:  # overflow, out of memory: a failed run, not a crash
        failure = RunFailure(
            f"numerical failure ({type(exc).__name__}: {exc or 'no message'}); check the drive and "
            "the material parameters for values far outside the physical range",
            kind="numerical",
        )
        writer.summary_extra["stats"] = {"wall_time_s": time.perf_counter() - t0}
        observer.fail(failure)
        raise failure from exc
    except KeyboardInterrupt:
        observer.fail(RunFailure("interrupted by the user", kind="interrupted"))
        raise
    except CaseError as exc:  # bad input only the solver sees (no critical state to start in)
        writer.discard()
        raise exc.with_file(case.source or "<case>") from None
    stats = dict(final.stats)
    stats.setdefault("wall_time_s", time.perf_counter() - t0)
    final = Final(final.final, final.energy, stats, final.extra)
    analysis = (
        run_analysis(case, recorder.frames)
        if recorder.frames
        else unavailable(case, "no frames recorded")
    )
    _report_analyses(case.name, analysis)
    writer.summary_extra["analysis"] = analysis
    writer.summary_extra["solver"] = kind
    for key, value in final.extra.items():
        writer.summary_extra.setdefault(key, value)
    observer.finish(final)
    want_plots = case.output.plots if plots is None else plots
    if want_plots:
        _plot(out, recorder.frames)
    return writer.summary


def _report_analyses(name: str, analysis: dict) -> None:
    """An analysis that failed ('error'), does not apply ('reason') or is doubtful ('warning') is said
    on stderr once, here, not only in summary.json (QA 7c: a 2-point window, no interface, a profile
    that does not decay all printed 'ok'; the analyses themselves do not log, since one may call
    another — decay_length finds band edges with band_width — and a warning printed twice)."""
    for key, entry in analysis.items():
        if not isinstance(entry, dict):
            continue
        said = set()
        for kind in ("error", "reason", "warning"):
            if entry.get(kind) and entry[kind] not in said:  # a failure's reason repeats its error
                said.add(entry[kind])
                log.warning("%s: analysis.%s: %s", name, key, entry[kind])


def already_finished(case: Case, out: str | Path) -> dict | None:
    """The summary in `out` if it is the finished run of this very case, else None. --resume on a run that finished with this very case: nothing to do, its outputs stay as they are."""
    from tegap.config import dump_case
    from tegap.io.rundir import finished_summary

    summary = finished_summary(out, dump_case(case, __version__))
    if summary is not None:
        log.info("--resume: %s already holds the finished run of this case; nothing to do", out)
    return summary


def _plot(out: Path, frames: list[Frame]) -> None:
    try:
        from tegap.plots import plot_run

        plot_run(out, frames=frames)
    except Exception as exc:  # a figure must never turn a finished run into a failure
        log.warning("figures for %s were not drawn: %s", out, exc)


def _case_hash(case: Case) -> str:
    import hashlib

    from tegap.config import dump_case

    return hashlib.sha256(dump_case(case).encode()).hexdigest()[:16]


def changed_keys(out: Path, case: Case, limit: int = 4) -> str:
    """'; it differs in gap.theta_space: 'continuous' → 'auto', …' between the interrupted run's
    case.yaml and `case` (QA 11c: the refusal named no key), or '' when that file is unreadable."""
    import yaml

    from tegap.config import dump_case

    try:
        old = yaml.safe_load((out / "case.yaml").read_text(encoding="utf-8"))
    except (OSError, ValueError, yaml.YAMLError):
        return ""
    new = yaml.safe_load(dump_case(case))
    found: list[str] = []

    def walk(a, b, key):
        if isinstance(a, dict) and isinstance(b, dict):
            for k in sorted(set(a) | set(b), key=str):
                if not (key == "" and k == "tegap_version"):
                    walk(a.get(k), b.get(k), f"{key}.{k}" if key else str(k))
        elif a != b:
            found.append(f"{key}: {a!r} → {b!r}")

    walk(old, new, "")
    if not found:
        return ""
    more = f" and {len(found) - limit} more" if len(found) > limit else ""
    return "; it differs in " + ", ".join(found[:limit]) + more


def _gap_restart_kwargs(case: Case, out: Path, resume: bool, before=None) -> dict:
    """Checkpoint writer and, with --resume, the restart state of an interrupted gap run.

    The checkpoint (state, ẏ and the case's hash) is written at every output time; after writing it the
    run stops if SIGINT/SIGTERM arrived (`tegap.interrupt`), so `--resume` continues from exactly there.
    """
    from tegap.io.checkpoint import read_checkpoint, write_checkpoint

    path = out / "checkpoint.npz"
    digest = _case_hash(case)
    kwargs: dict[str, Any] = {}
    if case.output.checkpoint:

        def checkpoint(t, y, yp, meta=None):
            if before is not None:  # the outputs up to t on disk first (they are throttled)
                before()
            write_checkpoint(path, t, y, yp, {"case_hash": digest, **(meta or {})})
            if interrupt.requested():
                raise interrupt.Interrupted(t=float(t))

        kwargs["checkpoint"] = checkpoint
    if resume:
        if not path.exists():
            log.warning("--resume: no checkpoint in %s, starting from t = 0", out)
            return kwargs
        try:
            ck = read_checkpoint(path)
        except Exception as exc:  # truncated, not a zip, pickled objects: not a tegap checkpoint
            raise CaseError(
                f"the checkpoint cannot be read ({type(exc).__name__}: {exc}); run without "
                "--resume or use another --out",
                file=str(path),
            ) from None
        if (ck.meta or {}).get("case_hash") != digest:
            raise CaseError(
                "the checkpoint belongs to a different case (or other --set values)"
                + changed_keys(out, case)
                + "; run without --resume or use another --out",
                file=str(path),
            )
        from tegap.gap.problem import build_problem, layout_signature

        if (ck.meta or {}).get("layout") != layout_signature(build_problem(case)):
            raise CaseError(
                "the checkpoint's unknowns are laid out differently (written by another tegap "
                "version); run without --resume or use another --out",
                file=str(path),
            )
        kwargs["restart"] = (ck.t, ck.y, ck.yp, (ck.meta or {}).get("so_far", {}))
    return kwargs
