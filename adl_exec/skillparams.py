"""Per-skill tuning parameters: a frozen dataclass per skill, overridable from YAML.

A skill declares its tuning constants as a frozen dataclass whose field names carry their
units (``depth_m``, ``pitch_deg``, ``speed_frac``) and whose defaults are the tuned values::

    @dataclass(frozen=True)
    class ScoopParams:
        pitch_deg: float = 25.0     # tip down while dipping and dragging

declares it on the skill class (``tuning = ScoopParams``) and builds it with
``params_for(ScoopParams, self.ctx, self.name)``.  The overrides come from
``ctx.params[skill name]`` (the world file's optional ``skill_params:`` section): a mapping of
field name to value; a field that is itself a parameter dataclass takes a nested mapping.  An
unknown field is a ``UnknownSkillParam`` naming the skill, the field and the known fields; a
value of the wrong kind (text for a number, a number for a list) is a ``BadSkillParam``.
``check_params_table`` checks a whole table up front (before a run), from the skills' declared
``tuning`` classes.
"""

from __future__ import annotations

import dataclasses
import difflib
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

T = TypeVar("T")


class SkillParamError(ValueError):
    """A ``skill_params`` override that does not fit the skill's parameter dataclass."""

    def __init__(self, message: str, skill: str, field: str) -> None:
        super().__init__(message)
        self.skill, self.field = skill, field


class UnknownSkillParam(SkillParamError):
    """An override names a field the skill's parameters do not have."""


class BadSkillParam(SkillParamError):
    """An override's value has the wrong kind for its field."""


def params_for(cls: type[T], ctx: Any, skill: str) -> T:
    """``cls`` (a frozen parameter dataclass) with the overrides of ``ctx.params[skill]``.

    ``ctx`` is anything with a ``params`` mapping (a SkillContext); a context without one, or
    without an entry for ``skill``, gives the defaults."""
    table = getattr(ctx, "params", None) or {}
    overrides = table.get(skill) if isinstance(table, Mapping) else None
    return build_params(cls, overrides or {}, skill)


def build_params(cls: type[T], overrides: Mapping[str, Any], skill: str,
                 prefix: str = "") -> T:
    """``cls()`` with ``overrides`` applied (nested mappings for nested parameter dataclasses);
    ``skill`` and ``prefix`` only name the place in error messages."""
    if not (dataclasses.is_dataclass(cls) and isinstance(cls, type)):
        raise TypeError(f"{cls!r} is not a parameter dataclass")
    if not isinstance(overrides, Mapping):
        raise BadSkillParam(f"skill_params.{skill}{prefix}: expected a mapping of parameter "
                            f"names to values, got {overrides!r}", skill, prefix.lstrip("."))
    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    defaults = cls()
    values: dict[str, Any] = {}
    for name, value in overrides.items():
        where = f"{prefix}.{name}"
        if name not in fields:
            near = difflib.get_close_matches(str(name), list(fields), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise UnknownSkillParam(
                f"skill_params.{skill}{where}: {cls.__name__} has no parameter {name!r}{hint}; "
                f"known: {', '.join(sorted(fields))}", skill, where.lstrip("."))
        current = getattr(defaults, name)
        values[name] = _coerce(current, hints.get(name), value, skill, where)
    return dataclasses.replace(defaults, **values)


def _coerce(current: Any, hint: Any, value: Any, skill: str, where: str) -> Any:
    """``value`` as the kind of ``current`` (the default): numbers stay numbers, tuples tuples,
    nested parameter dataclasses are built from mappings."""
    def bad(kind: str) -> BadSkillParam:
        return BadSkillParam(f"skill_params.{skill}{where}: expected {kind}, got {value!r}",
                             skill, where.lstrip("."))

    if dataclasses.is_dataclass(current) and not isinstance(current, type):
        if not isinstance(value, Mapping):
            raise bad(f"a mapping for {type(current).__name__}")
        nested = build_params(type(current), value, skill, where)
        return nested
    if isinstance(current, bool):
        if not isinstance(value, bool):
            raise bad("true or false")
        return value
    if isinstance(current, int) and hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad("an integer")
        return value
    if isinstance(current, float | int):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise bad("a number")
        return float(value)
    if isinstance(current, tuple):
        if not isinstance(value, list | tuple):
            raise bad("a list")
        items = list(value)
        if current and all(isinstance(v, float | int) and not isinstance(v, bool)
                           for v in current):
            if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in items):
                raise bad("a list of numbers")
            return tuple(float(v) for v in items)
        return tuple(items)
    if isinstance(current, str):
        if not isinstance(value, str):
            raise bad("text")
        return value
    return value


def tuning_of(skill_cls: Any) -> type | None:
    """The parameter dataclass a skill class declares as ``tuning`` (None: it has none)."""
    cls = getattr(skill_cls, "tuning", None)
    return cls if dataclasses.is_dataclass(cls) and isinstance(cls, type) else None


def check_params_table(table: Mapping[str, Any], classes: Mapping[str, type]) -> None:
    """Check a whole ``skill_params`` table before a run: each key names a known parameter
    set (``classes``: skill name -> its parameter dataclass, e.g. from the registry's skill
    classes' ``tuning``), each override fits it.  Raises the first error found."""
    for skill, overrides in table.items():
        cls = classes.get(str(skill))
        if cls is None:
            near = difflib.get_close_matches(str(skill), list(classes), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise UnknownSkillParam(f"skill_params.{skill}: no skill with tuning parameters is "
                                    f"called {skill!r}{hint}", str(skill), "")
        build_params(cls, overrides or {}, str(skill))


def describe_params(obj: Any) -> dict[str, Any]:
    """A parameter dataclass as plain data (for the event log)."""
    return dataclasses.asdict(obj)
