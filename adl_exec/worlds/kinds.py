"""World entity kinds: found through the ``adl_exec.world_kinds`` entry-point group, like skills.

A kind is a ``WorldKind``: its name, the pydantic schema of an entity's section (an
``EntitySection``: ``kind:``, ``name:`` and the kind's own keys, unknown keys refused), the
entities it refers to (``refs``: field -> the kinds it may name, which must be listed before
it) and where its builder lives (``"module:function"``, imported only when a world is built, so
``adl-exec validate`` needs no simulator).  A builder takes ``(section, ctx)``, the validated
section and the backend's build context (physics client, seeded rng, the entities built so
far), and returns the entity: an object with ``name``, ``kind`` and optional ``before_step(t)``,
``after_step(t)``, ``measures()`` hooks (skills/sim/kinds/base.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache
from importlib import import_module
from importlib.metadata import entry_points
from typing import Any

from adl_exec.worlds.fields import Ident, Problem, Section

KIND_GROUP = "adl_exec.world_kinds"


class EntitySection(Section):
    """What every entity has: its kind and a name the others (and the evaluator) use."""

    kind: str
    name: Ident
    settle_s: float = 0.0      # s of physics stepped right after this entity is built


@dataclass(frozen=True)
class WorldKind:
    """One kind of world entity (see the module docstring)."""

    name: str
    schema: type[EntitySection]
    build: str
    refs: dict[str, tuple[str, ...]] = field(default_factory=dict)
    doc: str = ""
    # rules against the entities it names: (its section, earlier sections by name) -> problems
    relate: Callable[[Any, dict[str, Any]], list[Problem]] | None = None

    def builder(self) -> Callable[[Any, Any], Any]:
        module, _, func = self.build.partition(":")
        return getattr(import_module(module), func)   # type: ignore[no-any-return]


@dataclass(frozen=True)
class KindProblem:
    name: str
    target: str
    problem: str

    def __str__(self) -> str:
        return f"warning: world kind {self.name!r} ({self.target}): {self.problem}"


@cache
def _discover() -> tuple[dict[str, WorldKind], tuple[KindProblem, ...]]:
    kinds: dict[str, WorldKind] = {}
    problems: list[KindProblem] = []
    for ep in sorted(entry_points(group=KIND_GROUP), key=lambda e: e.name):
        try:
            kind = ep.load()
        except Exception as exc:   # a broken plug-in must not take validation down
            problems.append(KindProblem(ep.name, ep.value,
                                        f"failed to import: {type(exc).__name__}: {exc}"))
            continue
        if not isinstance(kind, WorldKind) or kind.name != ep.name:
            problems.append(KindProblem(ep.name, ep.value,
                                        f"{kind!r} is not a WorldKind named {ep.name!r}"))
            continue
        kinds[ep.name] = kind
    return kinds, tuple(problems)


def world_kinds() -> dict[str, WorldKind]:
    """Every registered kind by name."""
    return dict(_discover()[0])


def kind_problems() -> tuple[KindProblem, ...]:
    """Entry points of the group that could not be used (shown as warnings)."""
    return _discover()[1]


def world_kind(name: str) -> WorldKind:
    """The kind registered as ``name`` (KeyError naming the known kinds when there is none)."""
    kinds = world_kinds()
    if name not in kinds:
        raise KeyError(f"no world kind {name!r} (known: {', '.join(sorted(kinds))})")
    return kinds[name]


def entity(world: dict[str, Any], name: str) -> dict[str, Any]:
    """The raw section of the entity called ``name`` in a world document (KeyError if none);
    for tests and benchmarks that vary one entity of a shipped world."""
    for section in world.get("entities", []) or []:
        if isinstance(section, dict) and section.get("name") == name:
            return section
    raise KeyError(f"no entity named {name!r} in world {world.get('world')!r}")


def entities_of(world: dict[str, Any], kind: str) -> list[dict[str, Any]]:
    """The raw sections of every entity of ``kind``, in order."""
    return [s for s in world.get("entities", []) or []
            if isinstance(s, dict) and s.get("kind") == kind]


def named_configs(world: dict[str, Any]) -> dict[str, list[float]]:
    """The robot entity's named joint configurations (rad) of a world document."""
    robots = entities_of(world, "robot")
    return dict(robots[0].get("named_configs", {}) or {}) if robots else {}
