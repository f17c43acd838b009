"""`history.csv`: one row per output time, full-precision floats, always a complete CSV on disk.

The rows are kept in memory and the whole file is rewritten atomically, so a reader or a killed run never
sees a half-written row: at every append for the first 100 rows, then as `FlushPolicy` allows (at most
a fifth of the run's time), and at `flush()`, which the run calls when it ends, fails or checkpoints.
"""

from __future__ import annotations

import csv
import io
import logging
import math
import os
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np

from tegap.io.atomic import FlushPolicy, atomic_write_text

log = logging.getLogger(__name__)


def format_float(x: object) -> str:
    """Shortest text that reads back to the same float64 (`repr`), 'nan'/'inf'/'-inf' as is."""
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return "nan"
    if math.isnan(v):
        return "nan"
    return repr(v)


class HistoryWriter:
    """Append rows to a CSV with a fixed header; the file on disk is rewritten atomically each time.

    `columns`: the header (INTERFACE.md order: the contract columns first, then extras). A row value
    missing from the mapping passed to `append` is written as `nan`; keys not in `columns` are ignored
    (logged once). With `resume=True` the rows of an existing file are kept, and the first appended row
    drops every kept row at or after its time `t` (a restart that repeats output times stays monotone).
    """

    def __init__(
        self, path: str | os.PathLike[str], columns: Sequence[str], *, resume: bool = False
    ) -> None:
        self.path = Path(path)
        self.columns: tuple[str, ...] = tuple(columns)
        if len(set(self.columns)) != len(self.columns):
            raise ValueError(f"duplicate history columns: {self.columns}")
        self._lines: list[str] = []
        self._ignored: set[str] = set()
        self._trim_on_next = False
        self._policy = FlushPolicy()
        self._pending = False
        if resume and self.path.exists():
            self._load_existing()
        self._flush()

    def _load_existing(self) -> None:
        with open(self.path, newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            if header is None:
                return
            if tuple(header) != self.columns:
                log.warning(
                    "%s: existing header %s differs from %s; starting a new history",
                    self.path,
                    header,
                    self.columns,
                )
                return
            for row in reader:
                if len(row) == len(self.columns):
                    self._lines.append(_join(row))
        self._trim_on_next = "t" in self.columns
        log.debug("%s: resumed with %d rows", self.path, len(self._lines))

    def _trim(self, t: float) -> None:
        i = self.columns.index("t")
        kept = [ln for ln in self._lines if float(next(csv.reader([ln]))[i]) < t]
        if len(kept) != len(self._lines):
            log.info("%s: dropped %d rows at t >= %g", self.path, len(self._lines) - len(kept), t)
        self._lines = kept

    def append(self, row: Mapping[str, object]) -> None:
        """Add one row; the file is rewritten now or at the next `flush` (see the module docstring)."""
        extra = set(row) - set(self.columns) - self._ignored
        if extra:
            log.debug("%s: columns not in the header ignored: %s", self.path, sorted(extra))
            self._ignored |= extra
        if self._trim_on_next:
            self._trim(float(row.get("t", math.inf)))  # type: ignore[arg-type]
            self._trim_on_next = False
        self._lines.append(_join(format_float(row.get(c, math.nan)) for c in self.columns))
        self._pending = True
        if self._policy.due():
            self._flush()

    def flush(self) -> None:
        """Write the rows not on disk yet (if any)."""
        if self._pending:
            self._flush()

    def __len__(self) -> int:
        return len(self._lines)

    def _flush(self) -> None:
        started = time.monotonic()
        text = _join(self.columns) + "".join(self._lines)
        atomic_write_text(self.path, text)
        self._pending = False
        self._policy.flushed(started)


def _join(values: Iterable[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(list(values))
    return buf.getvalue()


def read_history(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """Read a history CSV into {column: float64 array} (empty arrays for a header-only file)."""
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None:
            raise ValueError(f"{path}: empty file, no CSV header")
        rows = [r for r in reader if r]
    cols: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        cols[name] = np.array([_parse(r[j]) if j < len(r) else math.nan for r in rows], dtype=float)
    return cols


def _parse(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return math.nan
