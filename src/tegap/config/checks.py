"""Cross-field rules of the case schema (which keys a law needs, exclusive options, bounds in the gap)."""

from __future__ import annotations

from typing import Any

from tegap.config import schema as s
from tegap.errors import CaseError

_RELAX_NEEDS = {
    "constant": ("tau",),
    "power": ("n", "lambda_"),
    "hybrid": ("lambda1", "T0"),
    "herschel_bulkley": ("lambda1", "T0", "n"),
}
_ELASTIC_NEEDS = {"linear": (), "quartic": ("K2",), "aging": ("Delta", "alpha", "T1")}
_PROFILE_NEEDS = {
    "uniform": ("value",),
    "step": ("y0", "left", "right"),
    "band": ("y1", "y2", "inside", "outside"),
    "tanh": ("y0", "left", "right", "width"),
    "table": ("y", "values"),
}
_YAML = {"lambda_": "lambda", "values": "value"}


def _j(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _needs(obj: Any, kind: str, needs: dict, path: str) -> None:
    required = needs[kind]
    for name in required:
        if getattr(obj, name) is None:
            raise CaseError(
                f"'{kind}' needs this key",
                path=_j(path, _YAML.get(name, name)),
                allowed=", ".join(_YAML.get(n, n) for n in required),
            )
    for name, default in _optional_fields(obj, needs):
        if name not in required and getattr(obj, name) is not None and default is None:
            raise CaseError(
                f"not used by '{kind}'",
                path=_j(path, _YAML.get(name, name)),
                value=getattr(obj, name),
                has_value=True,
                allowed=", ".join(_YAML.get(n, n) for n in required) or "no parameters",
            )


def _optional_fields(obj: Any, needs: dict) -> list[tuple[str, Any]]:
    names = {n for v in needs.values() for n in v}
    return [(n, None) for n in sorted(names)]


def _check_relaxation(r: s.Relaxation, path: str) -> None:
    _needs(r, r.law, _RELAX_NEEDS, path)


def _check_elasticity(e: s.Elasticity, path: str) -> None:
    _needs(e, e.law, _ELASTIC_NEEDS, path)


def _check_profile(p: s.Profile, path: str) -> None:
    _needs(p, p.type, _PROFILE_NEEDS, path)
    if p.type == "band" and not p.y1 < p.y2:
        raise CaseError(
            "band needs y1 < y2",
            path=_j(path, "y2"),
            value=p.y2,
            has_value=True,
            allowed=f"> y1 = {p.y1:g}",
        )
    if p.type == "table":
        if len(p.y) != len(p.values) or len(p.y) < 2:
            raise CaseError(
                "table needs y and value lists of the same length (≥ 2): "
                f"{len(p.y)} y and {len(p.values)} values given",
                path=_j(path, "value"),
            )
        bad = [i for i in range(1, len(p.y)) if p.y[i] <= p.y[i - 1]]
        if bad:
            i = bad[0]
            raise CaseError(
                f"table positions y must increase: y[{i}] = {p.y[i]:g} follows "
                f"y[{i - 1}] = {p.y[i - 1]:g} (indices from 0)",
                path=_j(path, f"y[{i}]"),
                value=p.y[i],
                has_value=True,
                allowed=f"> {p.y[i - 1]:g}",
            )


def _check_segment(g: s.Segment, path: str) -> None:
    if (g.value is None) == (g.ramp_to is None):
        raise CaseError(
            "a protocol segment needs exactly one of value, ramp_to",
            path=path,
            allowed="{until, value} or {until, ramp_to}",
        )


def _check_drive(d: s.Drive, path: str) -> None:
    given = [k for k in ("value", "protocol", "oscillation") if getattr(d, k) is not None]
    if len(given) != 1:
        raise CaseError(
            "needs exactly one of value, protocol, oscillation",
            path=path or "drive",
            value=given,
            has_value=True,
            allowed="one of value | protocol | oscillation",
        )
    if d.protocol is not None:
        if not d.protocol:
            raise CaseError("protocol must not be empty", path=_j(path, "protocol"))
        prev = 0.0
        for i, seg in enumerate(d.protocol):
            if not seg.until > prev:
                raise CaseError(
                    "protocol times must increase (and start after t = 0)",
                    path=f"{path}.protocol[{i}].until",
                    value=seg.until,
                    has_value=True,
                    allowed=f"> {prev:g}",
                )
            prev = seg.until


def _check_times(o: s.OutputTimes, path: str) -> None:
    given = [k for k in ("every", "list", "log", "count") if getattr(o, k) is not None]
    if len(given) != 1:
        raise CaseError(
            "needs exactly one of every, list, log, count",
            path=path,
            value=given,
            has_value=True,
            allowed="one of every | list | log | count",
        )
    if o.list is not None:
        if not o.list or any(b <= a for a, b in zip(o.list, o.list[1:])) or o.list[0] < 0:
            raise CaseError(
                "list must be non-empty, non-negative and increasing",
                path=_j(path, "list"),
                value=list(o.list),
                has_value=True,
                allowed="[t0, t1, ...] with 0 ≤ t0 < t1 < ...",
            )


def _check_decay(d: s.DecayLength, path: str) -> None:
    if d.window is not None and not (0 <= d.window[0] < d.window[1]):
        raise CaseError(
            "window must be [start, end] with 0 ≤ start < end",
            path=_j(path, "window"),
            value=list(d.window),
            has_value=True,
            allowed="[start, end], 0 ≤ start < end",
        )


def _check_density_law(d: s.DensityLaw, path: str) -> None:
    if d.law == "table" and d.table is None:
        raise CaseError("'table' needs values {rho2: value}", path=_j(path, "values"))
    if d.law != "table" and d.table is not None:
        raise CaseError(f"values are not used by '{d.law}'", path=_j(path, "values"))


_CHECKS = {
    s.Relaxation: _check_relaxation,
    s.Elasticity: _check_elasticity,
    s.Profile: _check_profile,
    s.Segment: _check_segment,
    s.Drive: _check_drive,
    s.OutputTimes: _check_times,
    s.DecayLength: _check_decay,
    s.DensityLaw: _check_density_law,
}


def check(obj: Any, path: str) -> None:
    """Per-class rules, run right after a dataclass is built."""
    fn = _CHECKS.get(type(obj))
    if fn is not None:
        fn(obj, path)
