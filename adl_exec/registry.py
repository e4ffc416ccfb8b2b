"""Find skills and backends through entry points, like any third-party plug-in.

A plug-in that fails to import must not take the executive down: the problem is kept and
shown by ``adl-exec skills``, and only trees that use the missing skill fail validation.  A
skill whose parameters use a value type nobody registered (adl_exec/values.py, entry-point
group ``adl_exec.value_types``) is refused the same way, its problem naming the type.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any

from adl_exec import values
from adl_exec.skill import Skill
from adl_exec.values import TypeProblem, unknown_types

SKILL_GROUP = "adl_exec.skills"
BACKEND_GROUP = "adl_exec.backends"


@dataclass(frozen=True)
class PluginProblem:
    """A warning-level problem with one entry point (import error, wrong class, bad name)."""

    name: str
    target: str
    problem: str
    unknown_type: str = ""   # the unregistered value type the problem is about, if any

    def __str__(self) -> str:
        return f"warning: skill plug-in {self.name!r} ({self.target}): {self.problem}"


def _unknown_type(obj: type[Skill]) -> tuple[str, str] | None:
    """(why, type) for the first parameter of an unregistered value type (world-model entries'
    types are checked by ``validate``, positioned at the tree's call)."""
    for p in obj.params:
        for t in unknown_types(p.type):
            return f"parameter {p.name!r} has unknown type {t!r}", t
    return None


def _check_class(name: str, obj: Any) -> PluginProblem | None:
    """Why ``obj`` is not a usable skill class registered as ``name`` (None when it is);
    ``target`` is left empty for the caller to fill."""
    if not (isinstance(obj, type) and issubclass(obj, Skill)):
        return PluginProblem(name, "", f"{obj!r} is not a subclass of adl_exec.skill.Skill")
    if obj.name != name:
        return PluginProblem(name, "", f"entry point name {name!r} differs from the class's "
                                       f"name {obj.name!r}")
    for p in obj.params:
        if p.direction not in ("in", "out"):
            return PluginProblem(name, "", f"parameter {p.name!r} has direction "
                                           f"{p.direction!r} (expected in/out)")
    unknown = _unknown_type(obj)
    if unknown is not None:
        return PluginProblem(name, "", unknown[0], unknown_type=unknown[1])
    return None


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
        """Skill plug-ins refused (import errors, bad classes, unregistered types)."""
        self._discover()
        return self._problems

    @property
    def type_problems(self) -> list[TypeProblem]:
        """Value-type plug-ins refused (adl_exec/values.py)."""
        return values.VALUE_TYPES.problems

    def problem(self, name: str) -> PluginProblem | None:
        """Why the skill plug-in ``name`` was refused, if it was."""
        return next((p for p in self.problems if p.name == name), None)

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
            bad = _check_class(ep.name, cls)
            if bad is not None:
                self._problems.append(PluginProblem(ep.name, ep.value, bad.problem,
                                                    bad.unknown_type))
            elif ep.name not in self._skills:  # programmatic extras win
                self._skills[ep.name] = cls

    def add(self, cls: type[Skill]) -> None:
        """Register a class directly (tests, embedded use); replaces one of the same name."""
        bad = _check_class(cls.name, cls)
        if bad is not None:
            raise ValueError(bad.problem)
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
