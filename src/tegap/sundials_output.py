"""SUNDIALS' messages as log records instead of stdout.

scikit-sundae's error handler `print`s every SUNDIALS error (e.g. "[IDAHandleFailure, Error: -3] At
t = 0 and h = 1.9e-09, the error test failed repeatedly ...") to stdout, past `--quiet` and into a
user's piped output, also where the solver recovers (the gap stepper's first-step retry) or reports
the failure itself (RunFailure); SUNDIALS' own C logger writes its warnings ("[WARNING] ... idaLsPerf
... poor iterative algorithm performance") with C stdio to file descriptor 1. Both solvers run their
integration inside `captured`, which takes Python's stdout and, where the process has a real one, the
descriptor too (flushing C's buffers before handing it back), and hands the lines to a logger at INFO.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import logging
import os
import sys
import tempfile
from collections.abc import Iterator


def _flush_c_stdio() -> None:
    with contextlib.suppress(Exception):  # no libc (another platform): nothing buffered to lose
        ctypes.CDLL(None).fflush(None)


def _stdout_fd() -> int:
    """1 when Python's original stdout is descriptor 1 (a real process stdout), else -1."""
    try:
        return 1 if sys.__stdout__ is not None and sys.__stdout__.fileno() == 1 else -1
    except (AttributeError, OSError, ValueError):
        return -1


@contextlib.contextmanager
def captured(logger: logging.Logger) -> Iterator[None]:
    """Redirect stdout (Python's and descriptor 1) for the block; log what was printed at INFO."""
    buf = io.StringIO()
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        saved = -1
        if _stdout_fd() == 1:
            with contextlib.suppress(Exception):
                sys.__stdout__.flush()
            _flush_c_stdio()
            saved = os.dup(1)
            os.dup2(tmp.fileno(), 1)
        try:
            with contextlib.redirect_stdout(buf):
                yield
        finally:
            c_text = ""
            if saved >= 0:
                _flush_c_stdio()
                os.dup2(saved, 1)
                os.close(saved)
                tmp.seek(0)
                c_text = tmp.read().decode("utf-8", "replace")
            for line in (buf.getvalue() + "\n" + c_text).splitlines():
                if line.strip():
                    logger.info("SUNDIALS: %s", line.strip())
