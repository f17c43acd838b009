"""SUNDIALS' messages as log records instead of stdout.

scikit-sundae's error handler `print`s every SUNDIALS error (e.g. "[IDAHandleFailure, Error: -3] At
t = 0 and h = 1.9e-09, the error test failed repeatedly ...") to stdout, past `--quiet` and into a
user's piped output, also where the solver recovers (the gap stepper's first-step retry) or reports
the failure itself (RunFailure). Both solvers run their integration inside `captured`, which hands
those lines to a logger at INFO. (SUNDIALS' own C logger writes a few warnings straight to stderr;
those are beyond Python's reach.)
"""

from __future__ import annotations

import contextlib
import io
import logging
from collections.abc import Iterator


@contextlib.contextmanager
def captured(logger: logging.Logger) -> Iterator[None]:
    """Redirect stdout for the block; log what was printed, line by line, at INFO."""
    buf = io.StringIO()
    try:
        with contextlib.redirect_stdout(buf):
            yield
    finally:
        for line in buf.getvalue().splitlines():
            if line.strip():
                logger.info("SUNDIALS: %s", line.strip())
