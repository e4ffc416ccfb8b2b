"""A checked primitive plan as a task tree: each step's subtree included with its parameters,
in one sequence inside the cleanup scope every shipped tree has (the gripper opened, the held
object forgotten and the allowed contacts cleared whatever happens)."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import yaml

from adl_exec.errors import SpecError, SpecErrors
from adl_exec.primitives.check import Checked
from adl_exec.primitives.vocabulary import Vocabulary


def _param(c: Checked, value: Any, vocab: Vocabulary, source: str) -> Any:
    """A subtree parameter: literals as written; ``$name`` the object/surface a name stands
    for (a symbol), ``$name.select`` its detector selector (a literal)."""
    if not (isinstance(value, str) and value.startswith("$")):
        return value
    key, _, attr = value[1:].partition(".")
    name = c.next_target if key == "next_target" else c.names.get(key)
    if name is None:
        what = "a later move_to(surface)" if key == "next_target" else f"a value for {key}"
        raise SpecErrors([SpecError(source, c.step.line, c.step.col,
                                    f"step {c.step.index} {c.step} without {what}",
                                    "a plan that says where the object goes (move_to, then "
                                    "release)")])
    if attr != "select":
        return name
    kind = "surface" if name in vocab.names["surface"] else "object"
    return f"'{vocab.names[kind][name]}'"


def plan_tree(checked: list[Checked], vocab: Vocabulary, world: Path | None,
              source: str = "--plan") -> Path:
    """Write the tree for ``checked`` (in a fresh temporary folder); returns its path."""
    children = []
    for c in checked:
        prim = c.primitive
        if prim.subtree is None:
            continue
        params = {k: _param(c, v, vocab, source) for k, v in prim.params.items()}
        children.append({"include": {"file": str(prim.subtree), "name": f"{c.step.index} "
                                     f"{c.step}", "params": params}})
    text = ", ".join(str(c.step) for c in checked)
    data = {
        "task": "primitive_plan",
        "description": f"the primitive plan [{text}]",
        "domain": str(vocab.domain),
        "world": str((world or vocab.world).resolve()),
        "init": list(vocab.robot_init),
        "tree": {"cleanup": {
            "name": "the plan, safely",
            "child": {"sequence": {"name": "the plan", "children": children}},
            "finally": {"sequence": {"name": "reset gripper, held object and contacts",
                                     "children": [{"skill": "openGripper",
                                                   "in": {"gripper": "gripper"}},
                                                  {"skill": "forgetHeld"},
                                                  {"skill": "clearAllowedContacts"}]}}}},
    }
    out = Path(tempfile.mkdtemp(prefix="adl-exec-plan-")) / "primitive_plan.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out
