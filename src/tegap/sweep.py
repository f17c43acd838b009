"""Parameter sweeps: serial, local processes, or a Dask `distributed` cluster — same `sweep.csv` from all.

A sweep is a list of points (key paths → values, cartesian product or zip); each point is a whole case run
into its own folder `point_NNN/`. A failing point is recorded (status, reason) and never stops the others;
`--resume` skips points whose folder already holds a finished summary of the same resolved case.
"""

from __future__ import annotations

import concurrent.futures as cf
import copy
import itertools
import json
import logging
import os
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from tegap import interrupt
from tegap.config import Case, case_from_dict, dump_case
from tegap.config.overrides import apply_override
from tegap.errors import CaseError
from tegap.results import SWEEP_RESULT_SECTIONS

log = logging.getLogger(__name__)

# Columns of sweep.csv that would differ between identical runs: never written.
_NONDETERMINISTIC = ("stats.wall_time_s",)
RESULT_SECTIONS = SWEEP_RESULT_SECTIONS


@dataclass(frozen=True)
class SweepPoint:
    """One point: its index, the swept values, and the full raw case with them applied."""

    index: int
    values: tuple[tuple[str, Any], ...]
    raw: dict
    source: str | None

    @property
    def folder(self) -> str:
        return f"point_{self.index:03d}"

    def case(self) -> Case:
        return case_from_dict(self.raw, source=self.source)


@dataclass(frozen=True)
class SweepResult:
    out_dir: Path
    rows: tuple[dict, ...]

    @property
    def all_ok(self) -> bool:
        return all(r.get("status") == "ok" for r in self.rows)


def _split_values(rhs: str) -> list[str]:
    """Split at the commas outside brackets, braces and quotes: `[0.02, 0.03],[0.04, 0.05]` is two
    lists, `{until: 5, value: 1},{until: 5, value: 2}` two mappings (QA 17 F2: splitting at every
    comma made YAML fail on '[0.02' as an internal error, exit 1)."""
    parts, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(rhs):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(rhs[start:i])
            start = i + 1
    parts.append(rhs[start:])
    return [p.strip() for p in parts]


def parse_param(text: str) -> tuple[str, tuple[Any, ...]]:
    """'drive.value=10,20,40' → ('drive.value', (10, 20, 40)); each value is YAML (a scalar, or a
    [list] or {mapping} whose own commas do not split the values)."""
    if "=" not in text:
        raise CaseError(
            "--param must read key.path=v1,v2,...", path="--param", value=text, has_value=True
        )
    key, _, rhs = text.partition("=")
    parts = _split_values(rhs)
    items = [s for s in parts if s]
    if items and len(items) != len(parts):  # 'K=1,' or 'K=1,,2': a value left out by mistake
        raise CaseError(
            "--param has an empty value in its list (a stray comma?)",
            path=f"--param {key.strip()}",
            value=rhs,
            has_value=True,
            allowed="comma-separated values, none empty",
        )
    if not key.strip() or not items:
        raise CaseError(
            "--param needs a key path and at least one value",
            path="--param",
            value=text,
            has_value=True,
        )
    values = []
    for item in items:
        try:
            values.append(yaml.safe_load(item))
        except yaml.YAMLError as exc:
            raise CaseError(
                f"cannot parse the value ({exc.__class__.__name__})",
                path=f"--param {key.strip()}",
                value=item,
                has_value=True,
                allowed="YAML values separated by commas: 1,2 or [1, 2],[3, 4] or {a: 1},{a: 2}",
            ) from None
    return key.strip(), tuple(values)


def sweep_points(
    case: Case,
    raw: dict,
    overrides: Sequence[str] = (),
    params: Sequence[str] = (),
    zipped: bool = False,
    source: str | None = None,
) -> list[SweepPoint]:
    """All points of the sweep in `case.sweep` plus `--param` values; every point is validated now, so a
    bad value exits with code 2 before anything runs."""
    from tegap.config.overrides import parse_override

    swept: list[tuple[str, tuple[Any, ...]]] = []
    if case.sweep is not None:
        swept += list(case.sweep.params)
        zipped = zipped or case.sweep.zip
    try:
        given = [parse_param(p) for p in params]
    except CaseError as exc:
        raise exc.with_file(source or "<case>") from None
    # a --param replaces the case's own sweep list of the same key (it used to multiply with it:
    # --param drive.value=30,50,70,90 on shear-band-width.yaml ran 40 points, each value 10 times)
    keys_given = {k for k, _ in given}
    if len(keys_given) < len(given):  # QA 17 F4: the points repeated, all at the last list's values
        twice = sorted({k for k, _ in given if [g for g, _ in given].count(k) > 1})
        raise CaseError(
            "--param gives this key more than once",
            file=source,
            path=f"--param {twice[0]}",
            allowed="each key once, with all its values: key=v1,v2,...",
        )
    swept = [(k, v) for k, v in swept if k not in keys_given] + given
    if not swept:
        raise CaseError("nothing to sweep", file=source)
    keys = [k for k, _ in swept]
    if zipped:
        if len({len(v) for _, v in swept}) > 1:
            raise CaseError("zipped sweep lists must have equal lengths", file=source, path="sweep")
        combos: Iterable[tuple] = zip(*[v for _, v in swept], strict=True)
    else:
        combos = itertools.product(*[v for _, v in swept])
    base = copy.deepcopy(raw)
    base.pop("sweep", None)
    for text in overrides:
        key, value = parse_override(text)
        apply_override(base, key, value)
    points = []
    for i, combo in enumerate(combos):
        point_raw = copy.deepcopy(base)
        for key, value in zip(keys, combo, strict=True):
            try:
                apply_override(point_raw, key, value)
            except CaseError as exc:
                raise exc.with_file(source or "<case>") from None
        pt = SweepPoint(i, tuple(zip(keys, combo, strict=True)), point_raw, source)
        try:
            pt.case()
        except CaseError as exc:
            exc.reason = f"sweep point {i} ({_label(pt)}): {exc.reason}"
            exc.args = (exc.render(),)
            raise
        points.append(pt)
    return points


def _label(pt: SweepPoint) -> str:
    return ", ".join(f"{k}={v}" for k, v in pt.values)


def run_point(point: SweepPoint, out_dir: str, plots: bool = True, resume: bool = False) -> dict:
    """Run one point into `out_dir/point_NNN` (a top-level function so workers can unpickle it).
    With `resume`, a point that left a checkpoint (interrupted) continues from it, as `run --resume`.
    Never raises: a failure comes back as {"status": "failed", "reason": ...}."""
    from tegap.errors import RunFailure
    from tegap.run import run_case

    folder = Path(out_dir) / point.folder
    again = resume and (folder / "checkpoint.npz").exists()
    try:
        return run_case(point.case(), folder, quiet=True, plots=plots, resume=again)
    except RunFailure as exc:
        summary = _read_summary(folder) or {}
        summary.setdefault("status", "failed")
        summary.setdefault("reason", str(exc))
        return summary
    except Exception as exc:  # a point's internal error must not stop the sweep
        return {"status": "failed", "reason": f"{type(exc).__name__}: {exc}"}


def _read_summary(folder: Path) -> dict | None:
    try:
        return json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return None


def _check_resumable(points: Sequence[SweepPoint], out_dir: Path) -> None:
    """With --resume, a point whose folder holds a run of another resolved case (other --set values,
    or a value list that moved) is bad input, as it is for `run --resume`: exit 2 before anything
    runs (QA 17 F3: such points became 'failed' rows, the sweep exited 3 and the good sweep.csv was
    overwritten, while the folders kept the other case's results)."""
    from tegap.run import changed_keys

    for pt in points:
        folder = out_dir / pt.folder
        if not (folder / "case.yaml").exists():
            continue
        changed = changed_keys(folder, pt.case())
        if changed:
            raise CaseError(
                f"--resume: {pt.folder}/ holds a run of a different case than sweep point "
                f"{pt.index} ({_label(pt)}){changed}; run without --resume, or use another --out",
                file=str(folder / "case.yaml"),
            )


def _finished(point: SweepPoint, out_dir: Path) -> dict | None:
    """The point's summary if it finished with the same resolved case (for --resume)."""
    from tegap import __version__
    from tegap.io.rundir import finished_summary

    return finished_summary(out_dir / point.folder, dump_case(point.case(), __version__))


def flatten(summary: dict) -> dict[str, Any]:
    """The scalar results of a summary as 'section.key' columns (RESULT_SECTIONS)."""
    out: dict[str, Any] = {}

    def walk(prefix: str, node: Any) -> None:
        if isinstance(node, dict):
            for k, v in node.items():
                walk(f"{prefix}.{k}" if prefix else str(k), v)
        elif isinstance(node, (int, float)) and not isinstance(node, bool):
            out[prefix] = node

    for section in RESULT_SECTIONS:
        walk(section, summary.get(section, {}))
    for key in _NONDETERMINISTIC:
        out.pop(key, None)
    return out


def _row(point: SweepPoint, summary: dict) -> dict:
    row: dict[str, Any] = {"index": point.index, "folder": point.folder}
    row.update({k: v for k, v in point.values})
    row["status"] = summary.get("status", "failed")
    row["reason"] = summary.get("reason", "")
    row.update(flatten(summary))
    return row


def write_sweep_csv(path: Path, rows: Sequence[dict]) -> None:
    """One row per point, sorted by index; columns: index, folder, swept keys, status, reason, results."""
    from tegap.io.atomic import atomic_write_text

    rows = sorted(rows, key=lambda r: r["index"])
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    head = [c for c in cols if not _is_result(c)]
    cols = head + sorted(c for c in cols if _is_result(c))

    def fmt(v: Any) -> str:
        if v is None:
            return ""
        if isinstance(v, float):
            return repr(v)
        text = str(v)
        return '"' + text.replace('"', '""') + '"' if ("," in text or '"' in text) else text

    lines = [",".join(cols)] + [",".join(fmt(r.get(c)) for c in cols) for r in rows]
    atomic_write_text(path, "\n".join(lines) + "\n")


def _is_result(col: str) -> bool:
    return col.split(".", 1)[0] in RESULT_SECTIONS


class _Bar:
    def __init__(self, total: int, quiet: bool) -> None:
        self.total, self.done, self.quiet = total, 0, quiet
        self.tty = sys.stderr.isatty()

    def tick(self, label: str) -> None:
        self.done += 1
        if self.quiet:
            return
        if self.tty:
            n = int(30 * self.done / max(self.total, 1))
            sys.stderr.write(
                f"\rsweep [{'#' * n}{'.' * (30 - n)}] {self.done}/{self.total} {label}"
            )
            if self.done == self.total:
                sys.stderr.write("\n")
        else:
            sys.stderr.write(f"sweep: {self.done}/{self.total} points done ({label})\n")
        sys.stderr.flush()


def _dask_logs(level: int) -> None:
    """Dask sets its loggers to INFO when imported (cluster start-up chatter on stderr): raise every
    one of them to `level` (WARNING; ERROR with --quiet). tegap's own progress is unaffected."""
    for name in list(logging.root.manager.loggerDict):
        if name.split(".")[0] in ("distributed", "tornado", "bokeh"):
            logging.getLogger(name).setLevel(level)


def _executor(workers: int | None, scheduler: str | None, quiet: bool = False):
    """(submit, close): a callable that submits run_point and returns a concurrent future."""
    if scheduler:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise CaseError(
                "--scheduler needs Dask distributed: pip install 'tegap[dask]'", path="--scheduler"
            ) from None
        _dask_logs(logging.ERROR if quiet else logging.WARNING)
        if scheduler == "local":
            cluster = LocalCluster(
                n_workers=workers or os.cpu_count() or 1,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                host="127.0.0.1",
                silence_logs=logging.ERROR if quiet else logging.WARNING,
            )
            client = Client(cluster)
        else:
            cluster = None
            try:
                client = Client(scheduler, timeout="20s")
            except (OSError, ValueError, TypeError) as exc:  # TimeoutError is an OSError
                raise CaseError(
                    f"cannot reach the Dask scheduler ({type(exc).__name__}: {exc})",
                    path="--scheduler",
                    value=scheduler,
                    has_value=True,
                    allowed="'local', or the address of a running scheduler (tcp://host:8786)",
                ) from None

        def submit(fn: Callable, *args: Any):
            return client.submit(fn, *args, pure=False)

        def close() -> None:
            client.close()
            if cluster is not None:
                cluster.close()

        return submit, close, "dask"
    n = workers if workers is not None else (os.cpu_count() or 1)
    if n <= 1:
        return None, lambda: None, "serial"
    pool = cf.ProcessPoolExecutor(max_workers=n)
    return pool.submit, lambda: pool.shutdown(wait=True, cancel_futures=True), "processes"


def run_sweep(
    points: Sequence[SweepPoint],
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    quiet: bool = False,
    plots: bool = True,
) -> SweepResult:
    """Run every point (skipping finished ones with `resume`), write `sweep.csv` as points finish and
    the sweep figures at the end."""
    # absolute: a worker of a Dask cluster has its own working directory (a relative out_dir put the
    # point folders under the worker's cwd, not next to sweep.csv)
    out = Path(out_dir).resolve()
    rows: dict[int, dict] = {}
    todo = []
    for pt in points:
        done = _finished(pt, out) if resume else None
        if done is not None:
            rows[pt.index] = _row(pt, done)
        else:
            todo.append(pt)
    if resume:
        _check_resumable(todo, out)
        log.info("resume: %d of %d points already finished", len(rows), len(points))
    bar = _Bar(len(todo), quiet)
    try:
        submit, close, kind = _executor(workers, scheduler, quiet)
    except CaseError as exc:
        raise exc.with_file((points[0].source if points else None) or "<case>") from None
    out.mkdir(
        parents=True, exist_ok=True
    )  # after the executor: a scheduler not reached leaves nothing
    stopped = False
    try:
        if submit is None:
            for pt in todo:
                rows[pt.index] = _row(pt, run_point(pt, str(out), plots, resume))
                write_sweep_csv(out / "sweep.csv", list(rows.values()))
                bar.tick(_label(pt))
                if interrupt.requested():  # Ctrl-C / SIGTERM: no further point is started
                    stopped = True
                    break
        else:
            futures = {submit(run_point, pt, str(out), plots, resume): pt for pt in todo}
            for fut in _as_completed(futures, kind):
                pt = futures[fut]
                try:
                    summary = fut.result()
                except Exception as exc:  # a worker that died, or a future cancelled at Ctrl-C
                    # whose point had finished: its folder has the summary (QA 17 F5: a Dask sweep
                    # stopped by SIGTERM listed such a point 'failed … cancelled')
                    summary = _finished(pt, out) or {
                        "status": "failed",
                        "reason": f"worker failed: {exc}",
                    }
                rows[pt.index] = _row(pt, summary)
                write_sweep_csv(out / "sweep.csv", list(rows.values()))
                bar.tick(_label(pt))
                if interrupt.requested() and not stopped:
                    stopped = True
                    for other in futures:  # the running points stop at their checkpoints
                        other.cancel()
    finally:
        close()
    if stopped:
        finished = sum(1 for r in rows.values() if r.get("status") == "ok")
        log.warning(
            "sweep interrupted: %d of %d points finished (%d stopped or failed); resume with --resume",
            finished,
            len(points),
            len(rows) - finished,
        )
        raise interrupt.Interrupted()
    if rows:
        write_sweep_csv(out / "sweep.csv", list(rows.values()))
    if plots and rows:
        try:
            from tegap.plots import plot_sweep

            plot_sweep(out)
        except Exception as exc:
            log.warning("sweep figures were not drawn: %s", exc)
    return SweepResult(out, tuple(rows[i] for i in sorted(rows)))


def _as_completed(futures: dict, kind: str):
    if kind == "dask":
        from distributed import as_completed

        return as_completed(list(futures))
    return cf.as_completed(futures)
