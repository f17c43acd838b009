"""Restart checkpoints: the integrator state (t, y, y′) plus a JSON metadata dict, as one .npz file."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from tegap.io.atomic import atomic_open
from tegap.io.summary import to_jsonable

CHECKPOINT_NAME = "checkpoint.npz"
FORMAT_VERSION = 1


class Checkpoint(NamedTuple):
    """A restart state; unpack as `t, y, yp, meta = ck`, or index by name (`ck["t"]`, `ck.y`)."""

    t: float
    y: np.ndarray
    yp: np.ndarray | None
    meta: dict[str, Any]

    def __getitem__(self, key: Any) -> Any:  # type: ignore[override]
        if isinstance(key, str):
            return getattr(self, key)
        return tuple.__getitem__(self, key)


def write_checkpoint(
    path: str | os.PathLike[str],
    t: float,
    y: np.ndarray,
    yp: np.ndarray | None = None,
    meta: dict[str, Any] | None = None,
) -> None:
    """Write (t, y, yp, meta) to `path` atomically; `meta` must be JSON-able (numpy scalars allowed)."""
    arrays: dict[str, np.ndarray] = {
        "t": np.array(float(t)),
        "y": np.asarray(y, dtype=float),
        "meta": np.array(json.dumps(to_jsonable(meta or {}), allow_nan=False)),
        "format": np.array(FORMAT_VERSION),
    }
    if yp is not None:
        arrays["yp"] = np.asarray(yp, dtype=float)
    with atomic_open(path, "wb") as fh:
        np.savez(fh, **arrays)


def read_checkpoint(path: str | os.PathLike[str]) -> Checkpoint:
    """Read a checkpoint written by `write_checkpoint` (no pickles)."""
    with np.load(Path(path), allow_pickle=False) as data:
        t = float(data["t"])
        y = np.array(data["y"])
        yp = np.array(data["yp"]) if "yp" in data.files else None
        meta = json.loads(str(data["meta"]))
    return Checkpoint(t=t, y=y, yp=yp, meta=meta)
