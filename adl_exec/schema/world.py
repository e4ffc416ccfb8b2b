"""World files: validated by the world schema (``adl_exec.worlds``) into a ``WorldSpec``."""

from __future__ import annotations

from pathlib import Path

from adl_exec.confine import AllowedRoots, current_roots
from adl_exec.errors import SpecErrors
from adl_exec.spec import WorldSpec
from adl_exec.yamlpos import Doc, load_yaml


def check_world(doc: Doc, errors: SpecErrors) -> WorldSpec | None:
    """Validate a world document against the world schema (``adl_exec.worlds``); the data is
    passed unchanged to the backend, whose defaults the schema shares."""
    from adl_exec.worlds import validate_world

    errors.extend(validate_world(doc))
    top = doc.data
    if not isinstance(top, dict):
        return None
    name, backend = top.get("world"), top.get("backend")
    return WorldSpec(name if isinstance(name, str) else "?",
                     backend if isinstance(backend, str) else "?", doc.file, top)



def load_world(path: str | Path, roots: AllowedRoots | None = None) -> WorldSpec:
    """Load and validate a world file (raises SpecErrors); ``roots``: allowed folders."""
    errors = SpecErrors()
    world = check_world(load_yaml(path, roots or current_roots([path])), errors)
    errors.raise_if_any()
    assert world is not None
    return world
