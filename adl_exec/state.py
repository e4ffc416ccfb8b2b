"""The symbolic world state (ground atoms) and the run's symbol bindings.

Actions check preconditions and apply effects on ``WorldState``; skill outputs are stored in
``Bindings`` under the tree's symbols so later calls can use them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from typing import Any

import numpy as np

from adl_exec.grammar import Arg, Call, Sym

Atom = tuple[str, tuple[Any, ...]]


def ground(call: Call, mapping: dict[str, Arg] | None = None) -> Atom:
    """The ground atom of ``call``: symbols become their names, literals their values."""
    c = call.substitute(mapping) if mapping else call
    return c.name, tuple(a.name if isinstance(a, Sym) else a.value for a in c.args)


def atom_str(atom: Atom) -> str:
    return f"{atom[0]}({', '.join(str(a) for a in atom[1])})"


class WorldState:
    """A set of ground atoms; anything not in the set is false (closed world)."""

    def __init__(self, atoms: Iterable[Atom] = ()) -> None:
        self.atoms: set[Atom] = set(atoms)

    def holds(self, call: Call, mapping: dict[str, Arg] | None = None) -> bool:
        """True when the (possibly negated) atom holds."""
        return (ground(call, mapping) in self.atoms) != call.negated

    def apply(self, effects: Iterable[Call], mapping: dict[str, Arg] | None = None) -> None:
        """Add positive effects and remove negated ones (deletes first, as in STRIPS)."""
        effects = list(effects)
        for e in effects:
            if e.negated:
                self.atoms.discard(ground(e, mapping))
        for e in effects:
            if not e.negated:
                self.atoms.add(ground(e, mapping))

    def copy(self) -> WorldState:
        return WorldState(self.atoms)

    def describe(self) -> list[str]:
        return sorted(atom_str(a) for a in self.atoms)


def jsonable(value: Any) -> Any:
    """``value`` as JSON data, in full (numpy arrays and scalars become lists and numbers);
    for results such as the evaluator's measures, which ``describe`` would cut short."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | set):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        f = float(value)
        return round(f, 6) if np.isfinite(f) else str(f)
    if value is None or isinstance(value, bool | int | str):
        return value
    return str(value)


def describe(value: Any, depth: int = 0) -> Any:
    """A short JSON-able summary of ``value`` for the event log (never the full data)."""
    if depth > 3:
        return f"<{type(value).__name__}>"
    if value is None or isinstance(value, bool | int | str):
        return value if not isinstance(value, str) or len(value) <= 200 else value[:200] + "…"
    if isinstance(value, float | np.floating):
        return round(float(value), 5)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.ndarray):
        if value.size > 24:
            return {"shape": list(value.shape), "dtype": str(value.dtype),
                    "min": round(float(value.min()), 5), "max": round(float(value.max()), 5)}
        return np.round(value.astype(float), 5).tolist()
    for method in ("to_log", "to_dict"):
        fn = getattr(value, method, None)
        if callable(fn):
            try:
                return describe(fn(), depth + 1)
            except Exception as exc:  # a summary must never break the run
                return f"<{type(value).__name__}: {method} failed: {exc}>"
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: describe(getattr(value, f.name), depth + 1)
                for f in dataclasses.fields(value)[:12]}
    if isinstance(value, dict):
        items = list(value.items())[:12]
        return {str(k): describe(v, depth + 1) for k, v in items}
    if isinstance(value, list | tuple | set):
        seq = list(value)
        out = [describe(v, depth + 1) for v in seq[:12]]
        return out + [f"… {len(seq) - 12} more"] if len(seq) > 12 else out
    return f"<{type(value).__name__}>"


class Bindings:
    """Symbol -> (value, type) for the run; unbound symbols stay bare names."""

    def __init__(self) -> None:
        self._values: dict[str, tuple[Any, str]] = {}

    def bind(self, symbol: str, value: Any, type_name: str = "Any") -> None:
        self._values[symbol] = (value, type_name)

    def __contains__(self, symbol: object) -> bool:
        return symbol in self._values

    def get(self, symbol: str) -> Any:
        return self._values[symbol][0]

    def type_of(self, symbol: str) -> str | None:
        entry = self._values.get(symbol)
        return entry[1] if entry else None

    def names(self) -> list[str]:
        return sorted(self._values)

    def summary(self) -> dict[str, Any]:
        return {k: {"type": t, "value": describe(v)} for k, (v, t) in self._values.items()}
