"""The whole world file: ``world:``, ``backend:``, ``physics:``, ``limits:`` and ``entities:``,
a list of sections each validated by its own kind (adl_exec/worlds/kinds.py).

Rules across entities: names are unique, there is exactly one ``robot`` (the backend's arm),
at most one ``camera``, and an entity names only entities listed before it (they are built in
order).
"""

from __future__ import annotations

from typing import Any

from pydantic import Field, ValidationError

from adl_exec.errors import SpecError, did_you_mean
from adl_exec.worlds.fields import DottedIdent, Ident, Name, Section, short
from adl_exec.worlds.kinds import kind_problems, world_kinds
from adl_exec.worlds.report import Translator
from adl_exec.worlds.sections import Limits, Physics
from adl_exec.yamlpos import Doc

MAX_ENTITIES = 200
# Top-level sections a world once had: an error, with where they went.
NOT_READ = {"faults": "a world's faults are not read: give a fault file to run, campaign or "
                      "serve with --faults FILE",
            "objects": "no builder reads an objects section: list objects under entities:",
            **{k: f"worlds are lists of entities now: write it as '- kind: {v}' under "
                  "entities:" for k, v in (("robot", "robot"), ("camera", "camera"),
                                           ("door", "articulated"), ("feeding", "bowl"))}}
COUNTS = {"robot": (1, 1), "camera": (0, 1)}   # kind -> (at least, at most)


class World(Section):
    """A world file (``adl-exec validate`` and every run check it before building anything)."""

    world: Name
    backend: Name
    description: str = ""
    physics: Physics
    limits: Limits | None = None   # absent: 300 s sim, 600 s wall (Limits)
    entities: list[dict[str, Any]] = Field(min_length=1, max_length=MAX_ENTITIES)
    # per-skill tuning overrides, checked against each skill's parameter dataclass when the
    # skill builds them (adl_exec/skillparams.py)
    skill_params: dict[DottedIdent, dict[Ident, Any]] = {}


def _entity_errors(doc: Doc, i: int, data: Any, seen: dict[str, str],
                   models: dict[str, Any]) -> list[SpecError]:
    at: tuple[Any, ...] = ("entities", i)
    kinds = world_kinds()
    kind = data.get("kind")
    if "kind" not in data:
        return [doc.error(at, f"entities[{i}] without 'kind'",
                          "a 'kind:' key, one of " + ", ".join(sorted(kinds)))]
    if not isinstance(kind, str) or kind not in kinds:
        broken = [p for p in kind_problems() if p.name == kind]
        hint = str(broken[0]) if broken else did_you_mean(str(kind), list(kinds))
        return [doc.error(at + ("kind",), f"unknown world kind {short(kind)}",
                          "one of " + ", ".join(sorted(kinds)), hint)]
    spec = kinds[kind]
    title = str(data.get("name")) if isinstance(data.get("name"), str) else f"entities[{i}]"
    found: list[SpecError] = []
    try:
        model = spec.schema.model_validate(data)
    except ValidationError as exc:
        found += Translator(doc, spec.schema, base=at, title=title).translate(exc)
        model = None
    for key, allowed in spec.refs.items():
        ref = data.get(key)
        if ref is None or not isinstance(ref, str):
            continue
        if ref not in seen:
            found.append(doc.error(at + (key,), f"{key} {ref!r}, no entity listed before "
                                   f"{title}", f"the name of an earlier "
                                   f"{' or '.join(allowed)} entity",
                                   did_you_mean(ref, list(seen))))
        elif allowed and seen[ref] not in allowed:
            found.append(doc.error(at + (key,), f"{key} {ref!r} is a {seen[ref]}",
                                   f"a {' or '.join(allowed)} entity"))
    if model is not None and not found:
        models[str(data.get("name"))] = model
        if spec.relate is not None:
            found += [doc.error(at + tuple(p.at), p.found, p.expected.replace("{for}", ""),
                                p.hint) for p in spec.relate(model, models)]
    return found


def entity_problems(doc: Doc) -> list[SpecError]:
    """Each entity validated by its kind, and the rules across entities."""
    found: list[SpecError] = []
    entities = doc.data.get("entities")
    if not isinstance(entities, list):
        return found
    seen: dict[str, str] = {}
    models: dict[str, Any] = {}          # the valid sections so far, by name
    counts: dict[str, list[int]] = {}
    for i, data in enumerate(entities):
        if not isinstance(data, dict):
            continue
        found += _entity_errors(doc, i, data, seen, models)
        name, kind = data.get("name"), data.get("kind")
        if isinstance(name, str):
            if name in seen:
                found.append(doc.error(("entities", i, "name"), f"a second entity {name!r}",
                                       "a name no other entity has"))
            seen[name] = str(kind)
        counts.setdefault(str(kind), []).append(i)
    for kind, (least, most) in COUNTS.items():
        where = counts.get(kind, [])
        if len(where) < least:
            found.append(doc.error(("entities",), f"a world without a {kind} entity",
                                   f"one '- kind: {kind}' entity"))
        elif len(where) > most:
            found.append(doc.error(("entities", where[most], "kind"),
                                   f"{len(where)} {kind} entities",
                                   f"at most {most}: the backend drives one"))
    return found
