"""The world schema: pydantic models of every world section, checked before any simulator starts.

``validate_world(doc)`` returns the positioned errors of a loaded world document (empty when it
is valid).  The document's data is not changed: the backend reads the same dict, and the
schema's defaults are the builders' own, so what validates is what gets built.
"""

from __future__ import annotations

from pydantic import ValidationError

from adl_exec.errors import SpecError, SpecErrors
from adl_exec.worlds.fields import short
from adl_exec.worlds.report import Translator
from adl_exec.worlds.world import SCENES, World, scene_problems
from adl_exec.yamlpos import Doc


def _section_doc(doc: Doc, key: str) -> Doc:
    """The document of one top-level section, with its positions (for a nested checker)."""
    n = 1

    def sub(table: dict) -> dict:
        return {p[n:]: m for p, m in table.items() if p[:n] == (key,)}

    return Doc(doc.file, doc.data[key], sub(doc.values), sub(doc.keys))


def _fault_errors(doc: Doc) -> list[SpecError]:
    """A world's ``faults:`` section is a fault plan: checked by the fault file checker."""
    from adl_exec.faultspec import check_faults

    errors = SpecErrors()
    check_faults(_section_doc(doc, "faults"), errors)
    return errors.errors


def validate_world(doc: Doc) -> list[SpecError]:
    """All problems of a world document, positioned (file:line:col)."""
    if not isinstance(doc.data, dict):
        return [doc.error((), short(doc.data), "a world mapping (world:, backend:, physics:, "
                                               "robot:, camera: and a scene section)")]
    try:
        World.model_validate(doc.data)
        found: list[SpecError] = []
    except ValidationError as exc:
        found = Translator(doc, World).translate(exc)
    found += [doc.error(p.at, p.found, p.expected, p.hint, key=len(p.at) == 1 and
                        p.at[0] in SCENES) for p in scene_problems(doc.data)]
    if doc.data.get("faults") is not None:
        found += _fault_errors(doc)
    return found


__all__ = ["SCENES", "World", "validate_world"]
