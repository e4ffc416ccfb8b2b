"""Typed, validated forms of the three file kinds: domain, tree (task) and world.

These are what the builder and runner consume; ``schema`` produces them from YAML.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from adl_exec.grammar import Arg, Call


@dataclass(frozen=True)
class Loc:
    """A position in a file (1-based line and column)."""

    file: str
    line: int
    col: int

    def at(self, offset: int) -> Loc:
        return Loc(self.file, self.line, self.col + offset)


@dataclass
class Predicate:
    name: str
    params: tuple[str, ...]
    sensor: str | None = None


@dataclass
class ActionDef:
    """A PDDL-style action: pre -> checks -> run -> verify -> effects."""

    name: str
    params: tuple[str, ...]
    pre: tuple[Call, ...] = ()
    checks: tuple[Call, ...] = ()
    run: tuple[Call, ...] = ()
    verify: tuple[Call, ...] = ()
    effects: tuple[Call, ...] = ()
    defaults: dict[str, Any] = field(default_factory=dict)  # param -> literal, for planning

    def mapping(self, args: tuple[Arg, ...]) -> dict[str, Arg]:
        """Formal params -> actual args of one call."""
        return dict(zip(self.params, args, strict=True))


@dataclass
class Domain:
    name: str
    file: str
    predicates: dict[str, Predicate] = field(default_factory=dict)
    actions: dict[str, ActionDef] = field(default_factory=dict)


@dataclass
class WorldSpec:
    """A validated world: ``data`` is the whole dict, passed unchanged to the backend."""

    name: str
    backend: str
    file: str
    data: dict[str, Any]

    @property
    def named_configs(self) -> dict[str, list[float]]:
        from adl_exec.worlds.kinds import named_configs

        return named_configs(self.data)


@dataclass
class Node:
    """One behaviour-tree node of a task.  ``opts`` depends on ``kind``:

    retry/repeat: times; timeout/wait: seconds; parallel: policy; guard/condition: call;
    action: call; skill: skill, inputs {param: Arg}, outputs {param: symbol}, in_locs.
    """

    kind: str
    loc: Loc
    name: str = ""
    children: list[Node] = field(default_factory=list)
    opts: dict[str, Any] = field(default_factory=dict)


@dataclass
class TaskSpec:
    task: str
    file: str
    domain: Domain
    root: Node
    description: str = ""
    triggers: list[str] = field(default_factory=list)
    world_path: Path | None = None
    world: WorldSpec | None = None
    init: list[Call] = field(default_factory=list)
