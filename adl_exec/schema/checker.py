"""The ``Checker``: positioned validation helpers bound to one YAML document.

Every problem goes to a shared ``SpecErrors`` collector (not raised), with the file:line:col of
the offending node, so an author fixes a file in one pass.
"""

from __future__ import annotations

import re
from typing import Any

from adl_exec.errors import SpecErrors, did_you_mean
from adl_exec.grammar import Call, GrammarError, parse_call
from adl_exec.spec import Loc
from adl_exec.yamlpos import Doc, PathKey

IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def tname(value: Any) -> str:
    """How a message names the YAML type of ``value`` ("a mapping", "text", ...)."""
    if value is None:
        return "nothing"
    return {dict: "a mapping", list: "a list", str: "text", bool: "true/false",
            int: "an integer", float: "a number"}.get(type(value), type(value).__name__)


def show(value: Any) -> str:
    """A found value for a message: scalars quoted, containers by their type."""
    if isinstance(value, dict | list):
        return tname(value)
    return f"{value!r}"


class Checker:
    """Validation helpers bound to one document and a shared error collector."""

    def __init__(self, doc: Doc, errors: SpecErrors) -> None:
        self.doc = doc
        self.errors = errors

    def err(self, path: PathKey, found: str, expected: str = "", hint: str = "",
            key: bool = False, offset: int = 0) -> None:
        self.errors.add(self.doc.error(path, found, expected, hint, key, offset))

    def loc(self, path: PathKey, key: bool = False) -> Loc:
        m = self.doc.mark(path, key)
        return Loc(self.doc.file, m.line, m.col + (1 if m.quoted and not key else 0))

    def mapping(self, path: PathKey, value: Any, what: str, required: tuple[str, ...] = (),
                optional: tuple[str, ...] = (), strict: bool = True) -> dict[str, Any] | None:
        """Check that ``value`` is a mapping with the required keys and (if strict) no others."""
        if not isinstance(value, dict):
            self.err(path, show(value), f"a mapping for {what}")
            return None
        allowed = (*required, *optional)
        suggested: set[str] = set()
        if strict:
            for k in value:
                if k not in allowed:
                    hint = did_you_mean(k, allowed)
                    if hint:
                        suggested.add(hint.split("'")[1])
                    self.err(path + (k,), f"unknown key {k!r} in {what}",
                             "one of " + ", ".join(allowed), hint, key=True)
        for k in required:
            if k not in value and k not in suggested:
                self.err(path, f"{what} without '{k}'", f"a '{k}:' key")
        return value

    def string(self, path: PathKey, value: Any, what: str) -> str | None:
        if not isinstance(value, str) or not value.strip():
            self.err(path, show(value), f"text for {what}")
            return None
        return value

    def str_list(self, path: PathKey, value: Any, what: str, ident: bool = False) -> list[str]:
        if not isinstance(value, list):
            self.err(path, show(value), f"a list for {what}")
            return []
        out = []
        for i, v in enumerate(value):
            if not isinstance(v, str) or (ident and not IDENT.match(v)):
                self.err(path + (i,), show(v), "a name" if ident else "text")
            else:
                out.append(v)
        return out

    def pos_int(self, path: PathKey, value: Any, what: str) -> int | None:
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            self.err(path, show(value), f"a positive integer for {what}")
            return None
        return value

    def number(self, path: PathKey, value: Any, what: str, positive: bool = False,
               nonneg: bool = False) -> float | None:
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.err(path, show(value), f"a number for {what}")
            return None
        if (positive and value <= 0) or (nonneg and value < 0):
            self.err(path, show(value), f"a {'positive' if positive else 'non-negative'} "
                                         f"number for {what}")
            return None
        return float(value)

    def call(self, path: PathKey, value: Any, what: str) -> Call | None:
        """Parse a call/atom string, reporting grammar errors at their column."""
        if not isinstance(value, str):
            self.err(path, show(value), f"{what} written as text, e.g. \"In(obj, gripper)\"")
            return None
        try:
            return parse_call(value)
        except GrammarError as exc:
            self.err(path, f"{exc.message} in {what} {value!r}", offset=exc.col)
            return None

    def calls(self, path: PathKey, value: Any, what: str) -> list[tuple[PathKey, Call]]:
        """Parse a list of calls; returns (path of the item, call) for the good ones."""
        if value is None:
            return []
        if not isinstance(value, list):
            self.err(path, show(value), f"a list of {what}s")
            return []
        out = []
        for i, v in enumerate(value):
            c = self.call(path + (i,), v, what)
            if c is not None:
                out.append((path + (i,), c))
        return out
