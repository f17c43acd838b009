"""Atomic file writes: a killed run never leaves a truncated file under its final name.

Every writer in `tegap.io` goes through here: data are written to a temporary file in the same
directory (`.NAME.tmp-<pid>-<n>`), flushed and fsync'ed, then `os.replace`d onto the final name
(atomic on POSIX and Windows within one file system). On error the temporary file is removed.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import time
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

_counter = itertools.count()


def temp_path(path: str | os.PathLike[str]) -> Path:
    """A fresh temporary name next to `path` (same directory, hidden, unique per process and call)."""
    p = Path(path)
    return p.with_name(f".{p.name}.tmp-{os.getpid()}-{next(_counter)}")


def _fsync_dir(directory: Path) -> None:
    """Make the rename durable (best effort: not every platform can open a directory)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def commit(tmp: str | os.PathLike[str], path: str | os.PathLike[str]) -> None:
    """fsync `tmp` and rename it onto `path` (for writers that create `tmp` themselves)."""
    tmp, path = Path(tmp), Path(path)
    with open(tmp, "rb+") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def discard(tmp: str | os.PathLike[str]) -> None:
    """Remove a temporary file if it exists."""
    with contextlib.suppress(FileNotFoundError):
        os.unlink(tmp)


@contextlib.contextmanager
def atomic_open(
    path: str | os.PathLike[str], mode: str = "w", encoding: str | None = "utf-8", **kwargs: Any
) -> Iterator[IO[Any]]:
    """Open a temporary file for writing; on a clean exit it replaces `path`, on error it is removed.

    `mode` is "w" (text, default) or "wb" (binary); "x"/"a"/"r" modes are refused because the file
    is always written whole.
    """
    if mode not in ("w", "wt", "wb"):
        raise ValueError(f"atomic_open writes whole files: mode must be 'w' or 'wb', not {mode!r}")
    path = Path(path)
    tmp = temp_path(path)
    if "b" in mode:
        encoding = None
    else:
        kwargs.setdefault("newline", "")
    try:
        with open(tmp, mode, encoding=encoding, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        discard(tmp)
        raise
    _fsync_dir(path.parent)


def atomic_write_text(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> None:
    """Write `text` to `path` atomically (newlines written as given, no translation)."""
    with atomic_open(path, "w", encoding=encoding) as fh:
        fh.write(text)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write `data` to `path` atomically."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)


class FlushPolicy:
    """When a file that grows by one entry per output time is rewritten whole (history.csv, the .pvd).

    Rewriting atomically at every output made N outputs cost O(N²) bytes and N fsyncs (QA 8b: 5 000
    outputs 11 s, 20 000 outputs 97 s on a 3 s run). The first `eager` entries are written at once
    (what a user watching a run sees); after that a rewrite waits until `min_interval` seconds or four
    times the last rewrite's own duration have passed, whichever is longer, so rewriting costs at most
    a fifth of the run. The owner flushes whatever is pending when the run ends, fails or is
    interrupted, and before a checkpoint; only a hard kill can lose the entries of the last interval.
    """

    def __init__(self, eager: int = 100, min_interval: float = 0.5) -> None:
        self.eager = eager
        self.min_interval = min_interval
        self.count = 0
        self.last = -math.inf
        self.cost = 0.0

    def due(self) -> bool:
        """Count one new entry; True when the file should be rewritten now."""
        self.count += 1
        if self.count <= self.eager:
            return True
        return time.monotonic() - self.last >= max(self.min_interval, 4.0 * self.cost)

    def flushed(self, started: float) -> None:
        """Record a rewrite that began at `started` (time.monotonic())."""
        now = time.monotonic()
        self.cost = now - started
        self.last = now
