"""The world schema: a world file is ``world:``, ``backend:``, ``physics:`` and ``entities:``,
each entity validated by its kind (found through the ``adl_exec.world_kinds`` entry points),
before any simulator starts.

``validate_world(doc)`` returns the positioned errors of a loaded world document (empty when it
is valid).  The document's data is not changed: the backend builds the same dict, each kind
reading its section through the same schema, so its defaults are stated once.
"""

from __future__ import annotations

from pydantic import ValidationError

from adl_exec.errors import SpecError
from adl_exec.worlds.fields import short
from adl_exec.worlds.kinds import (
    EntitySection,
    WorldKind,
    entities_of,
    entity,
    named_configs,
    world_kind,
    world_kinds,
)
from adl_exec.worlds.report import Translator
from adl_exec.worlds.world import NOT_READ, World, entity_problems
from adl_exec.yamlpos import Doc


def validate_world(doc: Doc) -> list[SpecError]:
    """All problems of a world document, positioned (file:line:col)."""
    if not isinstance(doc.data, dict):
        return [doc.error((), short(doc.data), "a world mapping (world:, backend:, physics: "
                                               "and entities:)")]
    try:
        World.model_validate(doc.data)
        found: list[SpecError] = []
    except ValidationError as exc:
        found = Translator(doc, World, NOT_READ).translate(exc)
    return found + entity_problems(doc)


__all__ = ["EntitySection", "World", "WorldKind", "entities_of", "entity", "named_configs",
           "validate_world", "world_kind", "world_kinds"]
