"""`--set key.path=value` overrides (and a sweep's keys): parsed as YAML, set into the raw case dict
before the schema sees it, so they pass the same checks as the file."""

from __future__ import annotations

import re
from typing import Any

import yaml

from tegap.errors import CaseError


def parse_override(text: str) -> tuple[str, Any]:
    """'a.b.c=value' → ('a.b.c', parsed YAML scalar or list)."""
    if "=" not in text:
        raise CaseError(
            "an override must read key.path=value", path="--set", value=text, has_value=True
        )
    key, _, rhs = text.partition("=")
    key = key.strip()
    if not key:
        raise CaseError("an override needs a key path", path="--set", value=text, has_value=True)
    try:
        value = yaml.safe_load(rhs) if rhs.strip() else None
    except yaml.YAMLError as exc:
        raise CaseError(
            f"cannot parse the value ({exc.__class__.__name__})",
            path=key,
            value=rhs,
            has_value=True,
        ) from None
    return key, value


_INDEXED = re.compile(r"^(?P<key>[^\[\]]+)\[(?P<index>-?\d+)\]$")


def _path_steps(parts: list[str]) -> list[tuple[str, int | None]]:
    """'protocol[1]' → ('protocol', 1): the indexed form the error messages name a list item by
    (`drive.protocol[1].until`), so a path copied from a message can be set (QA 16)."""
    steps = []
    for part in parts:
        m = _INDEXED.match(part)
        steps.append((m["key"], int(m["index"])) if m else (part, None))
    return steps


def _list_item(items: Any, index: int, path: str) -> Any:
    if not isinstance(items, list):
        raise CaseError(
            "an index [i] needs a list here",
            path=path,
            value=items,
            has_value=items is not None,
            allowed="a list",
        )
    if not 0 <= index < len(items):
        raise CaseError(
            f"no item {index} in a list of {len(items)} (indices from 0)",
            path=path,
            allowed=f"0 … {len(items) - 1}" if items else "none (the list is empty)",
        )
    return items


def apply_override(raw: dict, key: str, value: Any) -> None:
    """Set raw[key.path] = value, creating mappings on the way; a non-mapping on the way is an error.
    A list item is named as in the error messages, `drive.protocol[1].value` (indices from 0).
    Below `sweep` the rest of the path is one key (a sweep's keys are key paths themselves):
    `sweep.drive.value=[1, 2]` sets raw["sweep"]["drive.value"]."""
    parts = key.split(".")
    if parts[0] == "sweep" and len(parts) > 2 and parts[1] != "zip":
        parts = ["sweep", ".".join(parts[1:])]
    steps = _path_steps(parts) if parts[0] != "sweep" else [(p, None) for p in parts]
    node = raw
    done = []
    for i, (part, index) in enumerate(steps):
        last = i == len(steps) - 1
        done.append(part if index is None else f"{part}[{index}]")
        if index is not None:
            items = _list_item(node.get(part), index, ".".join(done))
            if last:
                items[index] = value
                return
            nxt = items[index]
        elif last:
            node[part] = value
            return
        else:
            nxt = node.get(part)
            if nxt is None:
                nxt = node[part] = {}
        if not isinstance(nxt, dict):
            raise CaseError(
                "cannot set a key below a value that is not a mapping",
                path=".".join(done),
                value=nxt,
                has_value=True,
            )
        node = nxt
