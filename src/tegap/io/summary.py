"""`summary.json`: the run's scalar results (INTERFACE.md), strict JSON, written atomically.

JSON has no NaN or infinity: such values are written as `null` and listed under the top-level key
`"non_finite"` ({"analysis.moduli.G1": "nan", ...}) so a reader can tell a missing value from a bad one.
numpy scalars and arrays become Python numbers and lists.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from tegap.io.atomic import atomic_write_text

log = logging.getLogger(__name__)

NON_FINITE_KEY = "non_finite"


def to_jsonable(value: Any, path: str = "", notes: dict[str, str] | None = None) -> Any:
    """Plain JSON data from `value`; non-finite floats → None, recorded in `notes[path]`."""
    if notes is None:
        notes = {}
    if isinstance(value, Mapping):
        return {
            str(k): to_jsonable(v, f"{path}.{k}" if path else str(k), notes)
            for k, v in value.items()
        }
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v, f"{path}[{i}]", notes) for i, v in enumerate(value)]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist(), path, notes)
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isfinite(v):
            return v
        notes[path] = "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
        return None
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return to_jsonable(dataclasses.asdict(value), path, notes)
    return str(value)


def summary_text(summary: Mapping[str, Any]) -> str:
    """The JSON text `write_summary` writes (sorted as given, 2-space indent, trailing newline)."""
    notes: dict[str, str] = {}
    data = to_jsonable(dict(summary), "", notes)
    if notes:
        log.warning("summary: non-finite values written as null: %s", notes)
        previous = data.get(NON_FINITE_KEY) or {}
        data[NON_FINITE_KEY] = {**previous, **notes} if isinstance(previous, dict) else notes
    return json.dumps(data, indent=2, allow_nan=False, ensure_ascii=False) + "\n"


def write_summary(path: str | os.PathLike[str], summary: Mapping[str, Any]) -> None:
    """Write `summary` as strict JSON to `path`, atomically."""
    atomic_write_text(path, summary_text(summary))


def read_summary(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a summary.json back (nulls stay None)."""
    return json.loads(Path(path).read_text(encoding="utf-8"))


def make_summary(
    *,
    case: str,
    solver: str,
    status: str,
    t_end: float,
    final: Mapping[str, Any] | None = None,
    analysis: Mapping[str, Any] | None = None,
    energy: Mapping[str, Any] | None = None,
    stats: Mapping[str, Any] | None = None,
    reason: str | None = None,
    version: str | None = None,
    **extra: Any,
) -> dict[str, Any]:
    """The INTERFACE.md summary shape, keys in contract order; `extra` keys follow."""
    if status not in ("ok", "failed"):
        raise ValueError(f"status must be 'ok' or 'failed', not {status!r}")
    out: dict[str, Any] = {
        "case": case,
        "solver": solver,
        "status": status,
        "t_end": t_end,
        "final": dict(final or {}),
        "analysis": dict(analysis or {}),
        "energy": {"residual": None, **dict(energy or {})},  # null: failed before a frame
        "stats": {
            "steps": None,
            "rhs_evals": None,
            "jac_evals": None,
            "wall_time_s": None,
            **dict(stats or {}),
        },
    }
    if status == "failed":
        out["reason"] = reason or "unknown failure"
    elif reason:
        out["reason"] = reason
    if version is not None:
        out["tegap_version"] = version
    for k, v in extra.items():
        out.setdefault(k, v)
    return out
