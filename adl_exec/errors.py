"""Positioned spec errors: every problem in a YAML file points at file:line:col.

One error is one line, so an author can jump straight to it from a terminal or editor, and a
collector gathers all errors of a file so a single validate run reports everything at once.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """A ``did you mean 'x'?`` hint for a misspelt name, or "" when nothing is close."""
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else ""


@dataclass
class SpecError(Exception):
    """One problem in a spec file.  ``expected`` may be empty for free-form messages."""

    file: str
    line: int
    col: int
    found: str
    expected: str = ""
    hint: str = ""

    def __str__(self) -> str:
        text = f"found {self.found}, expected {self.expected}" if self.expected else self.found
        if self.hint:
            text += f" ({self.hint})"
        return f"{self.file}:{self.line}:{self.col}: error: {text}"


class SpecErrors(Exception):
    """All errors found while loading one or more files (raised when there is at least one)."""

    def __init__(self, errors: Iterable[SpecError] = ()) -> None:
        self.errors: list[SpecError] = list(errors)
        super().__init__()

    def add(self, error: SpecError) -> None:
        """Add an error; only the first one at a given position is kept."""
        at = (error.file, error.line, error.col)
        if all((e.file, e.line, e.col) != at for e in self.errors):
            self.errors.append(error)

    def extend(self, errors: Iterable[SpecError]) -> None:
        for e in errors:
            self.add(e)

    def __bool__(self) -> bool:
        return bool(self.errors)

    def __len__(self) -> int:
        return len(self.errors)

    def raise_if_any(self) -> None:
        if self.errors:
            raise SpecErrors(sorted(self.errors, key=lambda e: (e.file, e.line, e.col)))

    def __str__(self) -> str:
        return "\n".join(str(e) for e in self.errors)
