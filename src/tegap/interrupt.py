"""Graceful stops: SIGINT (Ctrl-C) and SIGTERM set a flag that solvers check at output times.

A solver that sees `requested()` writes its checkpoint and raises `Interrupted`; the driver then keeps the
outputs written so far (summary `status: failed`, reason "interrupted") and `--resume` continues.
Raising from inside a signal handler could land in the middle of a SUNDIALS callback, so the handler only
sets the flag; a second Ctrl-C stops at once. A run whose next output time is far away (slow steps)
does not wait for it: `overdue()` turns true GRACE_S (or $TEGAP_STOP_GRACE) seconds after the
request, and the gap stepper then stops at its next step, from the last checkpoint (QA 13a: a SIGTERM
of `timeout` was followed by 13 more minutes of integration towards the next output time).
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time

from tegap.errors import RunFailure

log = logging.getLogger(__name__)

_flag = threading.Event()
_since: list[float] = []  # monotonic time of the first request
GRACE_S = 10.0  # how long a request waits for the next output time (and its checkpoint)
# seconds, overrides GRACE_S (e.g. below a batch system's SIGTERM-to-SIGKILL time)
GRACE_ENV = "TEGAP_STOP_GRACE"
_warned: set[str] = set()  # TEGAP_STOP_GRACE values already said to be invalid


def grace_s() -> float:
    """GRACE_S, or the environment's TEGAP_STOP_GRACE when it is a number ≥ 0 (anything else is
    said once, and the default kept)."""
    raw = os.environ.get(GRACE_ENV)
    if raw is None:
        return GRACE_S
    try:
        value = float(raw)
    except ValueError:
        value = float("nan")
    if value >= 0:
        return value
    if raw not in _warned:
        _warned.add(raw)
        log.warning("%s = %r is not a number of seconds ≥ 0: using %g s", GRACE_ENV, raw, GRACE_S)
    return GRACE_S


class Interrupted(RunFailure):
    """The run was stopped by SIGINT/SIGTERM after writing a checkpoint."""

    def __init__(self, t: float | None = None) -> None:
        super().__init__("interrupted by a signal; resume with --resume", t=t, kind="interrupted")


def requested() -> bool:
    return _flag.is_set()


def overdue() -> bool:
    """A stop was requested more than GRACE_S ago: stop at the next step, not the next output."""
    return _flag.is_set() and bool(_since) and time.monotonic() - _since[0] > grace_s()


def request() -> None:
    if not _flag.is_set():
        _since[:] = [time.monotonic()]
    _flag.set()


def clear() -> None:
    _flag.clear()
    _since.clear()


def _handler(signum, frame) -> None:  # pragma: no cover - exercised by a subprocess test
    if _flag.is_set():
        raise KeyboardInterrupt
    request()


def install():
    """Install the handlers (main thread only; a no-op elsewhere, e.g. in Dask worker threads) and clear
    the flag. Returns a function that restores the previous handlers."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    clear()
    previous = {sig: signal.signal(sig, _handler) for sig in (signal.SIGINT, signal.SIGTERM)}

    def restore() -> None:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        clear()

    return restore
