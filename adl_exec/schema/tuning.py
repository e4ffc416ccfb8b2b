"""A world's ``skill_params:`` checked against the skills' tuning dataclasses before a run.

Each key names a skill whose class declares ``tuning`` (a frozen parameter dataclass,
adl_exec/skillparams.py), or a key a skill class lists in ``tuning_tables()`` (e.g. a grasp
strategy's set, ``isGraspPossible.spoon``); each override must fit its field.  A wrong name or
value is a positioned error in the world file, not a failure halfway through a run.
"""

from __future__ import annotations

from typing import Any

from adl_exec.errors import SpecErrors
from adl_exec.registry import SkillRegistry
from adl_exec.schema.checker import Checker
from adl_exec.skillparams import SkillParamError, UnknownSkillParam, check_params_table
from adl_exec.yamlpos import Doc


def tuning_classes(registry: SkillRegistry) -> dict[str, type]:
    """Parameter dataclass by ``skill_params`` key, from the registry's skill classes."""
    out: dict[str, type] = {}
    for name in registry.names():
        cls = registry.get(name)
        if cls is None:
            continue
        tuning = getattr(cls, "tuning", None)
        if isinstance(tuning, type):
            out[name] = tuning
        tables = getattr(cls, "tuning_tables", None)
        if callable(tables):
            out.update(tables())
    return out


def check_tuning(doc: Doc, registry: SkillRegistry, errors: SpecErrors) -> None:
    """Positioned errors for every ``skill_params`` entry that fits no skill's tuning."""
    top: Any = doc.data
    table = top.get("skill_params") if isinstance(top, dict) else None
    if not isinstance(table, dict) or not table:
        return
    ck, classes = Checker(doc, errors), tuning_classes(registry)
    for skill, overrides in table.items():
        try:
            check_params_table({skill: overrides}, classes)
        except SkillParamError as exc:
            path: tuple[Any, ...] = ("skill_params", skill)
            field = exc.field.split(".")[0] if exc.field else ""
            if field and isinstance(overrides, dict) and field in overrides:
                path = path + (field,)
            unknown_skill = isinstance(exc, UnknownSkillParam) and not exc.field
            ck.err(path, str(exc).split(": ", 1)[-1],
                   "a skill that declares tuning" if unknown_skill
                   else "a parameter of the skill's tuning, of its kind")
