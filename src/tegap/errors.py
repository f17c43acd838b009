"""Errors that reach the user as a message and an exit code, never as a traceback.

- `CaseError` (exit code 2): bad input: a file, YAML syntax, an unknown key, a wrong type or value.
- `RunFailure` (exit code 3): a run that could not continue (diverged, step size underflow, θ < 0,
  static yield): the message says when, where in the gap and which field.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_RUN_FAILED = 3


def nearest(word: str, choices: Iterable[str]) -> str | None:
    """The closest of `choices` to `word` (for "did you mean" hints), or None."""
    choices = list(choices)
    same_but_case = [c for c in choices if c.lower() == str(word).lower()]
    if same_but_case:  # 'k' for 'K', 'meso.d' for 'D' (difflib scores one-letter keys 0)
        return same_but_case[0]
    found = difflib.get_close_matches(str(word), choices, n=1, cutoff=0.5)
    return found[0] if found else None


class CaseError(Exception):
    """A bad case file or override: names the file, the key path, the value and what is allowed."""

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        path: str | None = None,
        value: object = None,
        allowed: str | None = None,
        suggestion: str | None = None,
        has_value: bool = False,
    ) -> None:
        self.file = file
        self.path = path
        self.value = value
        self.allowed = allowed
        self.suggestion = suggestion
        self.has_value = has_value
        self.reason = message
        super().__init__(self.render())

    def with_file(self, file: str) -> CaseError:
        if self.file is None:
            self.file = file
            self.args = (self.render(),)
        return self

    def render(self) -> str:
        where = self.file or "<case>"
        if self.path:
            where += f": {self.path}"
        parts = [f"{where}: {self.reason}"]
        if self.has_value:
            parts.append(f"found {_shown(self.value)}")
        if self.allowed:
            parts.append(f"allowed: {self.allowed}")
        if self.suggestion:
            parts.append(f"did you mean '{self.suggestion}'?")
        return "; ".join(parts)

    def __str__(self) -> str:
        return self.render()


def _shown(value: object, limit: int = 120) -> str:
    """repr of a found value, shortened: an integer of hundreds of digits as its magnitude, any
    other long repr cut (a 10 MB list must not become the message)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**20:
        digits = len(str(abs(value)))
        return f"{'-' if value < 0 else ''}~1e{digits - 1} (an integer of {digits} digits)"
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 1] + "…"


class RunFailure(Exception):
    """A run that stopped: when (t), where (y in the gap, or None for a uniform run) and which field."""

    def __init__(
        self,
        reason: str,
        *,
        t: float | None = None,
        y: float | None = None,
        field: str | None = None,
        kind: str = "diverged",
    ) -> None:
        self.reason = reason
        self.t = t
        self.y = y
        self.field = field
        self.kind = kind
        self.stats: dict = {}  # counters up to the failure (summary.json stats), where known
        self.extra: dict = {}  # further summary.json keys the solver knows (theta_min, ...)
        super().__init__(self.render())

    def render(self) -> str:
        bits = [self.reason]
        if self.t is not None:
            bits.append(f"at t = {self.t:.6g}")
        if self.y is not None:
            bits.append(f"y = {self.y:.6g}")
        if self.field is not None:
            bits.append(f"field {self.field}")
        return ", ".join(bits)

    def as_dict(self) -> dict:
        return {
            "reason": self.render(),
            "kind": self.kind,
            "t": self.t,
            "y": self.y,
            "field": self.field,
        }
