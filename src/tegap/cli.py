"""The `tegap` command (INTERFACE.md): run, check, list, plot, sweep.

Exit codes: 0 success; 2 bad input (file, YAML, schema, values); 3 the run failed. No Python traceback
reaches the user (set TEGAP_DEBUG=1 to see one for an internal error).
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import tempfile
import traceback
from collections.abc import Sequence
from pathlib import Path

from tegap import __version__, interrupt
from tegap.errors import EXIT_BAD_INPUT, EXIT_RUN_FAILED, CaseError, RunFailure
from tegap.interrupt import Interrupted

log = logging.getLogger("tegap")


class _Parser(argparse.ArgumentParser):
    """argparse that exits with code 2 and one line on a usage error (as it does), without a traceback."""

    def error(self, message: str) -> None:  # pragma: no cover - argparse prints usage
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"tegap: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="tegap", description="Transient Elasticity across a 1D shear gap")
    p.add_argument("--version", action="version", version=f"tegap {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def common_run(q: argparse.ArgumentParser) -> None:
        q.add_argument("case", help="case file (YAML)")
        q.add_argument("--out", help="output folder (default runs/<name>/)")
        q.add_argument(
            "--set",
            action="append",
            default=[],
            metavar="KEY.PATH=VALUE",
            help="override a case key (repeatable)",
        )
        q.add_argument("--quiet", action="store_true", help="no progress output")
        q.add_argument("--resume", action="store_true", help="continue an interrupted run or sweep")
        q.add_argument(
            "--workers", type=_positive_int, default=None, help="sweep: local worker processes"
        )
        q.add_argument("--scheduler", default=None, help="sweep: Dask scheduler address or 'local'")
        q.add_argument("--no-plots", action="store_true", help="skip the figures")

    r = sub.add_parser("run", help="run one case (a sweep if the file has sweep:)")
    common_run(r)
    s = sub.add_parser("sweep", help="a parameter sweep")
    common_run(s)
    s.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="KEY.PATH=V1,V2,...",
        help="swept key and its values (repeatable; cartesian product)",
    )
    s.add_argument("--zip", action="store_true", help="zip the swept lists instead of a product")
    c = sub.add_parser("check", help="validate a case and print it resolved")
    c.add_argument("case")
    c.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE")
    sub.add_parser("list", help="list the shipped cases")
    pl = sub.add_parser("plot", help="(re)draw the figures of a finished run or sweep")
    pl.add_argument("run_dir")
    return p


def cases_root() -> Path:
    """The shipped `cases/` folder: $TEGAP_CASES, ./cases, or the one beside the source tree."""
    env = os.environ.get("TEGAP_CASES")
    if env:
        return Path(env)
    here = Path(__file__).resolve().parents[2] / "cases"
    if here.is_dir():
        return here
    return Path.cwd() / "cases"


def _cmd_list() -> int:
    import yaml

    root = cases_root()
    files = sorted(root.rglob("*.yaml"))
    if not files:
        print(f"no cases found under {root}")
        return 0
    width = max(len(str(f.relative_to(root))) for f in files)
    for f in files:
        try:
            desc = (yaml.safe_load(f.read_text()) or {}).get("description", "")
        except Exception:
            desc = "(unreadable)"
        print(f"{f.relative_to(root)!s:<{width}}  {desc}")
    return 0


def _cmd_check(args: argparse.Namespace) -> int:
    from tegap.config import dump_case, load_case
    from tegap.run import choose_solver, preflight

    case = load_case(args.case, args.set)
    n_points = None
    start_notes: list[str] = []
    if case.sweep is not None:  # every point is validated, as `run` does before starting any
        from tegap.config.load import read_yaml
        from tegap.sweep import sweep_points

        raw = read_yaml(args.case)
        points = sweep_points(case, raw, args.set, source=args.case)
        n_points = len(points)
        start_notes = _sweep_start_notes(points)
    else:  # what the run's start refuses or meets (exit 2 as `run` would, before it writes anything)
        try:
            start_notes = preflight(case)
        except CaseError as exc:
            raise exc.with_file(case.source or args.case) from None
    sys.stdout.write(dump_case(case, __version__))
    kind = choose_solver(case)
    sys.stdout.write(f"# solver chosen: {kind}\n")
    if n_points is not None:
        sys.stdout.write(f"# sweep: {n_points} points, each one validated\n")
    if kind == "gap" and case.gap is None:
        from tegap.gap.problem import UNIFORM_ELEMENTS, UNIFORM_L

        sys.stdout.write(
            f"# gap: none given: the gap solver runs the uniform limit on L = {UNIFORM_L:g} with "
            f"{UNIFORM_ELEMENTS} P1 elements (wall velocity V = 2γ̇L; summary.json 'mesh')\n"
        )
    from tegap.config.solver_rules import case_notes

    for note in case_notes(case) + start_notes:
        sys.stdout.write(f"# note: {note}\n")
    if case.drive.control == "rate":
        what = "wall velocity V" if case.gap is not None else "shear rate γ̇ (V = 2γ̇L in a gap)"
        sys.stdout.write(f"# drive.value is the {what}\n")
    from tegap.config.load import read_yaml

    oscillates = case.drive.oscillation is not None
    given = read_yaml(args.case).get("time") if oscillates else None  # (a 4 MB file: 4 s a read)
    if oscillates and not (isinstance(given, dict) and "t_end" in given):
        sys.stdout.write(
            "# time.t_end above is drive.oscillation.periods·2π/ω of this ω; as a case file it stays "
            "fixed when ω is changed or swept (drop it to keep it derived)\n"
        )
    return 0


def _sweep_start_notes(points) -> list[str]:
    """`preflight` of every sweep point: a point a run would refuse at its start fails alone (the
    sweep goes on), so it is a note here, as a start outside the yield circle is."""
    from tegap.run import preflight

    notes = []
    for point in points:
        label = f"point {point.index} (" + ", ".join(f"{k}={v}" for k, v in point.values) + ")"
        try:
            notes += [f"{label}: {note}" for note in preflight(point.case())]
        except CaseError as exc:
            notes.append(f"{label} fails at its start: {exc}")
    return notes


def _check_out_dir(out: str) -> None:
    """The output folder can be created and written, before anything runs (bad --out values were
    'internal error', exit 1, after the case was read: an existing file, a path under a file, /proc,
    a read-only folder, a name too long; `--out ""` wrote into the current folder)."""
    if not out.strip():
        raise CaseError(
            "an empty folder name", file='--out ""', allowed="a folder path (default runs/<name>/)"
        )
    d = Path(out)
    created: list[Path] = []  # removed again: a refused or failing check leaves nothing behind
    try:
        if d.exists() and not d.is_dir():
            raise CaseError("--out names an existing file, not a folder", file=out)
        missing = [p for p in (d, *d.parents) if not p.exists()]
        for p in reversed(missing):
            p.mkdir()
            created.append(p)
        with tempfile.TemporaryFile(dir=d):
            pass
    except OSError as exc:
        raise CaseError(
            f"cannot write the output folder ({exc.strerror or exc})", file=out[:300]
        ) from None
    finally:
        for p in reversed(created):
            p.rmdir()


def _cmd_run(
    args: argparse.Namespace, sweep_params: Sequence[str] = (), zipped: bool = False
) -> int:
    from tegap.config.load import case_from_dict, read_yaml

    raw = read_yaml(args.case)
    case = case_from_dict(raw, source=args.case, overrides=args.set)
    out_dir = args.out if args.out is not None else str(Path("runs") / case.name)
    if case.sweep is not None or sweep_params:
        from tegap.sweep import run_sweep, sweep_points

        points = sweep_points(case, raw, args.set, sweep_params, zipped, source=args.case)
        _check_out_dir(out_dir)
        result = run_sweep(
            points,
            out_dir=args.out or str(Path("runs") / case.name),
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            quiet=args.quiet,
            plots=not args.no_plots,
        )
        failed = [r for r in result.rows if r.get("status") != "ok"]
        if failed:
            first = failed[0]
            print(
                f"tegap: sweep: {len(failed)} of {len(result.rows)} points failed "
                f"(see {result.out_dir / 'sweep.csv'}); first: {first['folder']}: {first['reason']}",
                file=sys.stderr,
            )
            return EXIT_RUN_FAILED
        if not args.quiet:
            print(f"{case.name}: sweep of {len(result.rows)} points ok → {result.out_dir}")
        return 0
    from tegap.run import already_finished, run_case

    if getattr(args, "scheduler", None):
        logging.getLogger("tegap").warning(
            "--scheduler %s is used by sweeps only; %s has no sweep: section, so it runs here",
            args.scheduler,
            args.case,
        )

    out = out_dir
    _check_out_dir(out)
    if args.resume and already_finished(case, out) is not None:
        if not args.quiet:
            print(f"{case.name}: ok (already finished, nothing to resume) → {out}")
        return 0
    summary = run_case(
        case,
        args.out,
        quiet=args.quiet,
        resume=args.resume,
        plots=False if args.no_plots else None,
    )
    if not args.quiet:
        stop = summary.get("static_yield") if summary.get("stopped") == "static_yield" else None
        how = f", stopped at static yield (Eq. (18)) at t = {stop['t']:.6g}" if stop else ""
        print(f"{case.name}: {summary.get('status', 'ok')}{how} → {out}")
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    d = Path(args.run_dir)
    if not d.is_dir():
        raise CaseError("no such run folder", file=str(d))
    try:
        return _plot_folder(d)
    except (ValueError, KeyError, IndexError, OSError) as exc:  # JSONDecodeError is a ValueError
        raise CaseError(
            f"cannot read the run folder's outputs ({type(exc).__name__}: {exc})", file=str(d)
        ) from None


def _plot_folder(d: Path) -> int:
    from tegap.plots import plot_run, plot_sweep

    if (d / "sweep.csv").exists():
        files = plot_sweep(d)
    elif (d / "summary.json").exists() or (d / "history.csv").exists():
        files = plot_run(d)
        if _is_gap_run(d) and not (d / "profiles.pvd").exists():
            print(
                f"tegap: {d}: no VTU frames (the run had output.vtu: false), so only the wall "
                "history is redrawn; profiles.png and space_time.png are drawn during a run from "
                "its frames",
                file=sys.stderr,
            )
    else:
        raise CaseError("not a run folder (no summary.json, history.csv or sweep.csv)", file=str(d))
    for f in files:
        print(f)
    if not files:
        print(f"tegap: {d}: nothing to plot (the run wrote no output frame)", file=sys.stderr)
    return 0


def _is_gap_run(d: Path) -> bool:
    """A gap run's folder: its history has the gap columns (summary.json may be missing)."""
    hist = d / "history.csv"
    if not hist.exists():
        return False
    with open(hist, encoding="utf-8") as fh:
        return "wall_velocity" in fh.readline().split(",")


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number ≥ 1, found {text!r}")
    return n


def main(argv: Sequence[str] | None = None) -> int:
    logging.basicConfig(level=logging.WARNING, format="tegap: %(message)s")
    logging.captureWarnings(
        True
    )  # numpy's RuntimeWarnings as one "tegap:" line, silenced by --quiet
    args = _parser().parse_args(argv)
    if getattr(args, "quiet", False):
        for name in ("py.warnings", "distributed", "tornado", "bokeh"):
            logging.getLogger(name).setLevel(logging.ERROR)
    restore = interrupt.install() if args.command in ("run", "sweep") else (lambda: None)
    try:
        if args.command == "list":
            return _cmd_list()
        if args.command == "check":
            return _cmd_check(args)
        if args.command == "plot":
            return _cmd_plot(args)
        if args.command == "sweep":
            if not args.param:
                from tegap.config.load import read_yaml

                if "sweep" not in read_yaml(args.case):
                    raise CaseError(
                        "a sweep needs --param key.path=v1,v2,... or a sweep: section",
                        file=args.case,
                    )
            return _cmd_run(args, args.param, args.zip)
        return _cmd_run(args)
    except CaseError as exc:
        print(f"tegap: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Interrupted as exc:
        print(f"tegap: {exc}; outputs so far are kept", file=sys.stderr)
        return 130
    except RunFailure as exc:
        print(f"tegap: run failed: {exc}", file=sys.stderr)
        return EXIT_RUN_FAILED
    except KeyboardInterrupt:
        print("tegap: interrupted; outputs so far are kept", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `tegap check case.yaml | head`: the reader left, nothing is wrong
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes stdout at exit
        return 0
    except Exception as exc:  # an internal error: one line, the traceback only on request
        if os.environ.get("TEGAP_DEBUG"):
            traceback.print_exc()
        print(
            f"tegap: internal error: {type(exc).__name__}: {exc} (set TEGAP_DEBUG=1 for details)",
            file=sys.stderr,
        )
        return 1
    finally:
        restore()


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
