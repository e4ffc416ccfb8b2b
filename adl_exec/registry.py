"""Find skills and backends through entry points, like any third-party plug-in.

A plug-in that fails to import must not take the executive down: the problem is kept and
shown by ``adl-exec skills``, and only trees that use the missing skill fail validation.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any

from adl_exec.skill import Skill, known_type

SKILL_GROUP = "adl_exec.skills"
BACKEND_GROUP = "adl_exec.backends"


@dataclass(frozen=True)
class PluginProblem:
    """A warning-level problem with one entry point (import error, wrong class, bad name)."""

    name: str
    target: str
    problem: str

    def __str__(self) -> str:
        return f"warning: skill plug-in {self.name!r} ({self.target}): {self.problem}"


def _check_class(name: str, obj: Any) -> str:
    """Why ``obj`` is not a usable skill class registered as ``name`` ("" when it is)."""
    if not (isinstance(obj, type) and issubclass(obj, Skill)):
        return f"{obj!r} is not a subclass of adl_exec.skill.Skill"
    if obj.name != name:
        return f"entry point name {name!r} differs from the class's name {obj.name!r}"
    for p in obj.params:
        if not known_type(p.type):
            return f"parameter {p.name!r} has unknown type {p.type!r}"
        if p.direction not in ("in", "out"):
            return f"parameter {p.name!r} has direction {p.direction!r} (expected in/out)"
    return ""


class SkillRegistry:
    """Skill classes by name: entry points of ``adl_exec.skills`` plus programmatic extras."""

    def __init__(self, extra: Iterable[type[Skill]] = (), discover: bool = True) -> None:
        self._skills: dict[str, type[Skill]] = {}
        self._problems: list[PluginProblem] = []
        self._pending = discover  # discovery is lazy: importing plug-ins can be slow
        for cls in extra:
            self.add(cls)

    @property
    def problems(self) -> list[PluginProblem]:
        self._discover()
        return self._problems

    def _discover(self) -> None:
        if not self._pending:
            return
        self._pending = False
        for ep in sorted(entry_points(group=SKILL_GROUP), key=lambda e: e.name):
            try:
                cls = ep.load()
            except Exception as exc:  # any import-time failure of a plug-in
                why = f"failed to import: {type(exc).__name__}: {exc}"
                self._problems.append(PluginProblem(ep.name, ep.value, why))
                continue
            why = _check_class(ep.name, cls)
            if why:
                self._problems.append(PluginProblem(ep.name, ep.value, why))
            elif ep.name not in self._skills:  # programmatic extras win
                self._skills[ep.name] = cls

    def add(self, cls: type[Skill]) -> None:
        """Register a class directly (tests, embedded use); replaces one of the same name."""
        why = _check_class(cls.name, cls)
        if why:
            raise ValueError(why)
        self._skills[cls.name] = cls

    def get(self, name: str) -> type[Skill] | None:
        self._discover()
        return self._skills.get(name)

    def __contains__(self, name: object) -> bool:
        self._discover()
        return name in self._skills

    def names(self) -> list[str]:
        self._discover()
        return sorted(self._skills)


def signature(cls: type[Skill]) -> str:
    """``name(out traj: Trajectory, in start: Any) — description`` for listings."""
    params = ", ".join(f"{p.direction} {p.name}: {p.type}" for p in cls.params)
    return f"{cls.name}({params}) — {cls.description}"


def load_backend_factory(name: str) -> Callable[..., Any]:
    """The ``build_backend`` callable registered under ``name`` in ``adl_exec.backends``."""
    found = [ep for ep in entry_points(group=BACKEND_GROUP) if ep.name == name]
    if not found:
        known = sorted({ep.name for ep in entry_points(group=BACKEND_GROUP)})
        raise LookupError(f"no backend named {name!r} (known: {', '.join(known) or 'none'})")
    try:
        return found[0].load()
    except Exception as exc:
        raise LookupError(f"backend {name!r} failed to import: {type(exc).__name__}: {exc}") \
            from exc
