"""The robot's world model: typed entries that skills declare they read or write.

Some values outlive one port binding: the object held in the hand, the door as last perceived,
the turn just planned (what the sensors check the hand against), the contact marks.  They live
here, not in a free-form dict: each entry has a declared value type, each skill class declares
the entries it reads and writes (``Skill.reads`` / ``Skill.writes``), ``validate`` checks that
what a tree's skills read some skill of the tree writes, and a skill's view refuses any entry
it did not declare.  ``clear`` empties the model (a new task, ``reset``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Entry:
    """One world-model entry: its name, value type (a registered value type) and meaning."""

    name: str
    type: str
    description: str = ""


class UndeclaredEntry(KeyError):
    """A skill touched a world-model entry it did not declare (a programming error)."""

    def __init__(self, skill: str, entry: str, access: str) -> None:
        super().__init__(f"skill {skill!r} {access}s world-model entry {entry!r} without "
                         f"declaring it in its {access}s")
        self.skill, self.entry, self.access = skill, entry, access


class WorldModel:
    """Named values with declared types; one per run."""

    def __init__(self) -> None:
        self._values: dict[str, Any] = {}

    def get(self, name: str, default: Any = None) -> Any:
        return self._values.get(name, default)

    def set(self, name: str, value: Any) -> None:
        self._values[name] = value

    def pop(self, name: str) -> Any:
        return self._values.pop(name, None)

    def names(self) -> list[str]:
        return sorted(self._values)

    def clear(self) -> None:
        self._values.clear()

    def view(self, skill: str, reads: tuple[str, ...], writes: tuple[str, ...]) -> WorldView:
        return WorldView(self, skill, frozenset(reads) | frozenset(writes), frozenset(writes))


class WorldView:
    """What one skill may see of the world model: its declared reads and writes only."""

    def __init__(self, model: WorldModel, skill: str, readable: frozenset[str],
                 writable: frozenset[str]) -> None:
        self._model, self._skill = model, skill
        self._readable, self._writable = readable, writable

    def get(self, name: str, default: Any = None) -> Any:
        if name not in self._readable:
            raise UndeclaredEntry(self._skill, name, "read")
        return self._model.get(name, default)

    def set(self, name: str, value: Any) -> None:
        if name not in self._writable:
            raise UndeclaredEntry(self._skill, name, "write")
        self._model.set(name, value)

    def pop(self, name: str) -> Any:
        if name not in self._writable:
            raise UndeclaredEntry(self._skill, name, "write")
        return self._model.pop(name)
