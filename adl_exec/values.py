"""Value types that skill ports and world-model entries carry, and the registry plug-ins extend.

The core knows only the generic types (``Any``, ``Symbol``, numbers, text, ``Pose``,
``JointConfig``).  A plug-in package adds its own (a perceived handle, a grasp, a trajectory)
through the entry-point group ``adl_exec.value_types``: each entry point names a mapping
``type name -> one-line description``, or a callable returning one.  Discovery is lazy (on
first use) and a broken entry point does not take the executive down: its problem is kept
(``VALUE_TYPES.problems``) and shown by ``adl-exec skills``, and only skills using the types it
would have brought are refused.

A parameter may accept alternatives, written ``"A|B"`` (each one a registered name).
"""

from __future__ import annotations

import re
import threading
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any

VALUE_TYPE_GROUP = "adl_exec.value_types"
IDENT_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

# The core's own types; "Any" matches everything, "Symbol" is a bare name from the tree.
CORE_TYPES: dict[str, str] = {
    "Any": "anything",
    "Symbol": "a symbolic object name from the tree (e.g. gripper, handle)",
    "float": "a number",
    "int": "an integer",
    "bool": "true or false",
    "str": "text",
    "Pose": "an end-effector / object pose (adl_exec.geometry.Pose)",
    "JointConfig": "a joint configuration of the arm (numpy array, radians)",
}


@dataclass(frozen=True)
class TypeProblem:
    """A warning-level problem with one ``adl_exec.value_types`` entry point."""

    name: str      # the entry point's name
    target: str    # what it points at (module:attribute)
    problem: str

    def __str__(self) -> str:
        return f"warning: value-type plug-in {self.name!r} ({self.target}): {self.problem}"


def _mapping_problem(obj: Any) -> str:
    """Why ``obj`` is not a mapping of type name -> description ("" when it is)."""
    if not isinstance(obj, Mapping):
        return f"{type(obj).__name__} is not a mapping of type name -> description"
    for name, text in obj.items():
        if not isinstance(name, str) or not IDENT_RE.match(name):
            return f"type name {name!r} is not an identifier"
        if not isinstance(text, str):
            return f"description of {name!r} is {type(text).__name__}, not text"
    return ""


class ValueTypes(Mapping[str, str]):
    """Type name -> description: the core types, then entry points, then ``register``-ed ones.

    A name is registered once: a plug-in that brings a core type or another plug-in's type
    again with another description is a problem, and the first registration stays.
    """

    def __init__(self, core: Mapping[str, str] = CORE_TYPES, discover: bool = True) -> None:
        self._types: dict[str, str] = dict(core)
        self._source: dict[str, str] = dict.fromkeys(core, "adl_exec")
        self._problems: list[TypeProblem] = []
        self._pending = discover
        self._lock = threading.RLock()   # serve's threads may look up types at once
        self._loading = False

    def _discover(self) -> None:
        if not self._pending:
            return
        with self._lock:   # other threads wait; a plug-in's own import may look types up
            if self._pending and not self._loading:
                self._loading = True
                try:
                    self._load_entry_points()
                finally:
                    self._loading, self._pending = False, False

    def _load_entry_points(self) -> None:
        for ep in sorted(entry_points(group=VALUE_TYPE_GROUP), key=lambda e: e.name):
            try:
                obj = ep.load()
                if callable(obj) and not isinstance(obj, Mapping):
                    obj = obj()
            except Exception as exc:  # any import-time failure of a plug-in
                self._problems.append(TypeProblem(ep.name, ep.value, "failed to load: "
                                                  f"{type(exc).__name__}: {exc}"))
                continue
            why = _mapping_problem(obj)
            if why:
                self._problems.append(TypeProblem(ep.name, ep.value, why))
                continue
            for name, text in obj.items():
                clash = self._add(name, text, ep.value)
                if clash:
                    self._problems.append(TypeProblem(ep.name, ep.value, clash))

    def _add(self, name: str, description: str, source: str) -> str:
        """Add one type; the clash with an earlier registration ("" when none)."""
        old = self._types.get(name)
        if old is not None and old != description:
            return (f"type {name!r} is already registered by {self._source[name]} "
                    f"as {old!r}")
        self._types.setdefault(name, description)
        self._source.setdefault(name, source)
        return ""

    def register(self, name: str, description: str, source: str = "programmatic") -> None:
        """Register one type directly (tests, embedded use); raises ValueError on a clash."""
        self._discover()
        why = _mapping_problem({name: description}) or self._add(name, description, source)
        if why:
            raise ValueError(why)

    @property
    def problems(self) -> list[TypeProblem]:
        self._discover()
        return list(self._problems)

    def source(self, name: str) -> str | None:
        """Who registered ``name`` (``adl_exec``, an entry point's target, ``programmatic``)."""
        self._discover()
        return self._source.get(name)

    def __getitem__(self, name: str) -> str:
        self._discover()
        return self._types[name]

    def __iter__(self) -> Iterator[str]:
        self._discover()
        return iter(self._types)

    def __len__(self) -> int:
        self._discover()
        return len(self._types)

    def __contains__(self, name: object) -> bool:
        self._discover()
        return name in self._types


# The process-wide registry every check uses (skills' params, world-model entries).
VALUE_TYPES = ValueTypes()


def alternatives(type_name: str) -> tuple[str, ...]:
    """The types a (possibly union) type name stands for: ``"A|B"`` -> ("A", "B")."""
    return tuple(t.strip() for t in type_name.split("|"))


def unknown_types(type_name: str, types: Mapping[str, str] | None = None) -> list[str]:
    """The alternatives of ``type_name`` that are not registered value types."""
    known = VALUE_TYPES if types is None else types
    return [t for t in alternatives(type_name) if t not in known]


def known_type(type_name: str) -> bool:
    """True when every alternative of ``type_name`` is a registered value type."""
    return not unknown_types(type_name)


def types_compatible(produced: str, expected: str) -> bool:
    """True when a value of type ``produced`` may feed a parameter of type ``expected``.

    ``expected`` may be a union "A|B": any alternative will do.  A union ``produced`` fits only
    when each of its alternatives does, since the value may turn out to be any of them.
    """
    wanted = alternatives(expected)
    if produced == expected or "Any" in wanted:
        return True
    return all(p == "Any" or p in wanted for p in alternatives(produced))


def describe(types: Mapping[str, str] | None = None) -> list[str]:
    """``name — description`` lines of the registered types, sorted by name, for listings."""
    known = VALUE_TYPES if types is None else types
    return [f"{name} — {known[name]}" for name in sorted(known)]

