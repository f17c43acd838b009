"""Rules on the raw YAML mapping, said before the schema builds the case: defaults derived from other
keys (`fill_time`) and checks whose schema-level message would mislead (`check_raw`): keys a kind
ignores although they have defaults, `critical: true` beside explicit values, a gap without L."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

from tegap.config import schema as s
from tegap.errors import CaseError


def _j(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def fill_time(raw: dict) -> dict:
    """`time.t_end` defaults to `drive.oscillation.periods`·2π/ω, or to the flow-curve dwell."""
    drive = raw.get("drive")
    time = raw.get("time")
    osc = drive.get("oscillation") if isinstance(drive, dict) else None
    if isinstance(osc, dict) and osc.get("periods") is not None:
        if time is None:
            time = raw["time"] = {}
        if isinstance(time, dict) and "t_end" not in time:
            try:
                time["t_end"] = float(osc["periods"]) * 2 * math.pi / float(osc["omega"])
            except (TypeError, ValueError, KeyError, ZeroDivisionError, OverflowError):
                pass  # the schema reports the bad oscillation keys
    fc = raw.get("flow_curve")
    if isinstance(fc, dict) and (time is None or (isinstance(time, dict) and "t_end" not in time)):
        time = raw.setdefault("time", {})
        if isinstance(time, dict):
            time["t_end"] = fc.get("dwell") or 1.0
    raw.pop("tegap_version", None)
    return raw


# keys that only one kind uses but that have defaults (so the built dataclass cannot tell whether
# they were given): refused in the raw case when the kind does not use them
_DENSITY_MOBILE_ONLY = ("M", "k_rho", "A_slope", "w0")
_W0_KEYS = {"quadratic": ("a", "rho_bar"), "double_well": ("b", "rho_a", "rho_b")}


def _is_default(cls: type, key: str, value: Any) -> bool:
    """The raw value equals the field's default (a resolved case.yaml, as `tegap check` prints it,
    writes every default: those must load again)."""
    default = {f.name: f.default for f in dataclasses.fields(cls)}.get(key)
    if dataclasses.is_dataclass(default):
        if not isinstance(value, dict):
            return False
        return all(_is_default(type(default), k, v) for k, v in value.items())
    try:
        return value == default or float(value) == float(default)
    except (TypeError, ValueError):
        return False


def _not_used(path: str, key: str, value: Any, kind: str, used: Sequence[str]) -> CaseError:
    return CaseError(
        f"not used by '{kind}'",
        path=_j(path, key),
        value=value,
        has_value=True,
        allowed=", ".join(used) if used else "no such key here",
    )


def _check_raw_density(dens: Any) -> None:
    """A frozen density (the default mode) ignores the mobile keys; the quadratic w₀ (the default
    type) ignores the double well's (QA 7b: deleting `mode: mobile` silently froze the density and
    dropped M, k_rho and the double well; w0 without `type` became quadratic with a = 1)."""
    if not isinstance(dens, dict):
        return
    path = "material.density"
    mode = dens.get("mode", "frozen")
    if mode == "frozen":
        for key in _DENSITY_MOBILE_ONLY:
            if key in dens and not _is_default(s.Density, key, dens[key]):
                raise _not_used(path, key, dens[key], "mode: frozen", ("mode: mobile uses it",))
    w0 = dens.get("w0")
    if isinstance(w0, dict):
        kind = w0.get("type", "quadratic")
        for other, keys in _W0_KEYS.items():
            if other == kind or kind not in _W0_KEYS:
                continue
            for key in keys:
                if key in w0 and not _is_default(s.W0, key, w0[key]):
                    raise _not_used(f"{path}.w0", key, w0[key], kind, _W0_KEYS[kind])


def _check_raw_critical(ini: Any) -> None:
    """`critical: true` sets ε, ε_d and T_m to the drive's steady state: given values would be
    ignored (QA 7b: T_m: 0.3 was shown by check and the history started at T_m = 0)."""
    if not isinstance(ini, dict) or ini.get("critical") is not True:
        return
    for key in ("eps_e", "eps_d", "T_m"):
        if key in ini and not _is_default(s.Initial, key, ini[key]):
            raise CaseError(
                "critical: true starts in the steady state of the drive before t = 0 (Eq. (5)); "
                "this value would be ignored",
                path=f"initial.{key}",
                value=ini[key],
                has_value=True,
                allowed="critical: true alone, or the values without critical",
            )


def check_raw(raw: dict) -> None:
    """Rules best said before the schema sees the case (its generic message would mislead)."""
    mat = raw.get("material")
    if isinstance(mat, dict):
        _check_raw_density(mat.get("density"))
    _check_raw_critical(raw.get("initial"))
    gap = raw.get("gap")
    known = {f.name for f in dataclasses.fields(s.Gap)}
    if isinstance(gap, dict) and "L" not in gap and set(gap) <= known:
        raise CaseError(
            "a gap: section needs the gap width L. Without a gap: section a uniform-form case runs "
            f"on the gap (solver: gap) with L = {UNIFORM_GAP_L:g} and {UNIFORM_GAP_ELEMENTS} elements and "
            "drive.value is γ̇; with one, drive.value under rate control is the wall velocity "
            "V = 2γ̇L (MODEL.md §1)",
            path="gap.L",
            allowed="a finite number > 0 (e.g. gap.L=0.5 keeps V = γ̇)",
        )


UNIFORM_GAP_L = (
    1.0  # tegap.gap.problem.UNIFORM_L / UNIFORM_ELEMENTS (the config does not import the gap)
)
UNIFORM_GAP_ELEMENTS = 16
