"""The world schema: pydantic models of every world section, checked before any simulator starts.

``validate_world(doc)`` returns the positioned errors of a loaded world document (empty when it
is valid).  The document's data is not changed: the backend reads the same dict, and the
schema's defaults are the builders' own, so what validates is what gets built.
"""

from __future__ import annotations

from pydantic import ValidationError

from adl_exec.errors import SpecError
from adl_exec.worlds.fields import short
from adl_exec.worlds.report import Translator
from adl_exec.worlds.world import NOT_READ, SCENES, World, scene_problems
from adl_exec.yamlpos import Doc


def validate_world(doc: Doc) -> list[SpecError]:
    """All problems of a world document, positioned (file:line:col)."""
    if not isinstance(doc.data, dict):
        return [doc.error((), short(doc.data), "a world mapping (world:, backend:, physics:, "
                                               "robot:, camera: and a scene section)")]
    try:
        World.model_validate(doc.data)
        found: list[SpecError] = []
    except ValidationError as exc:
        found = Translator(doc, World, NOT_READ).translate(exc)
    found += [doc.error(p.at, p.found, p.expected, p.hint, key=len(p.at) == 1 and
                        p.at[0] in SCENES) for p in scene_problems(doc.data)]
    return found


__all__ = ["SCENES", "World", "validate_world"]
