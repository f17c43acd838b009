"""Graceful stops: SIGINT (Ctrl-C) and SIGTERM set a flag that solvers check at output times.

A solver that sees `requested()` writes its checkpoint and raises `Interrupted`; the driver then keeps the
outputs written so far (summary `status: failed`, reason "interrupted") and `--resume` continues.
Raising from inside a signal handler could land in the middle of a SUNDIALS callback, so the handler only
sets the flag; a second Ctrl-C stops at once.
"""

from __future__ import annotations

import signal
import threading

from tegap.errors import RunFailure

_flag = threading.Event()


class Interrupted(RunFailure):
    """The run was stopped by SIGINT/SIGTERM after writing a checkpoint."""

    def __init__(self, t: float | None = None) -> None:
        super().__init__("interrupted by a signal; resume with --resume", t=t, kind="interrupted")


def requested() -> bool:
    return _flag.is_set()


def request() -> None:
    _flag.set()


def clear() -> None:
    _flag.clear()


def _handler(signum, frame) -> None:  # pragma: no cover - exercised by a subprocess test
    if _flag.is_set():
        raise KeyboardInterrupt
    _flag.set()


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
