"""The built tree as data for the event log: one record per node, ids shared with tick_status.

The runner logs ``tree`` once, after building, so a monitor (live or replaying events.jsonl)
can draw the graph and match every ``tick_status`` (which carries the node's ``id``) to its
node even when names repeat (an included subtree appears several times).
"""

from __future__ import annotations

from typing import Any

import py_trees


def node_id(node: py_trees.behaviour.Behaviour) -> str:
    """The node's stable id in this run (py_trees' uuid, as text)."""
    return str(node.id)


def leaf_skills(node: py_trees.behaviour.Behaviour) -> list[str] | None:
    """The skills a leaf may call (its own skill, an action's checks/run/verify sensors, a
    condition's sensor); None when it may call any (a plan: node) or is not a skill leaf."""
    skill = getattr(node, "skill", None)
    if isinstance(skill, str):
        return [skill]
    steps = getattr(node, "steps", None)
    rt = getattr(node, "rt", None)
    if steps is not None and rt is not None:
        out: list[str] = []
        for part, call in steps:
            if part in ("check", "run"):
                out.append(call.name)
            elif part == "verify":
                pred = rt.domain.predicates.get(call.name)
                if pred is not None and pred.sensor:
                    out.append(pred.sensor)
        return sorted(set(out))
    call = getattr(node, "call", None)
    if call is not None and rt is not None and hasattr(call, "name"):
        pred = rt.domain.predicates.get(call.name)
        return [pred.sensor] if pred is not None and pred.sensor else []
    return None if type(node).__name__ == "PlanBehaviour" else []


def tree_nodes(root: py_trees.behaviour.Behaviour) -> list[dict[str, Any]]:
    """Every node in depth-first order: id, name, kind (behaviour class), parent id, depth,
    child ids and, for leaves, the skills it may call."""
    out: list[dict[str, Any]] = []

    def visit(node: py_trees.behaviour.Behaviour, parent: str | None, depth: int) -> None:
        rec: dict[str, Any] = {"id": node_id(node), "name": node.name,
                               "kind": type(node).__name__, "parent": parent, "depth": depth,
                               "children": [node_id(c) for c in node.children]}
        if not node.children:
            rec["skills"] = leaf_skills(node)
        out.append(rec)
        for c in node.children:
            visit(c, rec["id"], depth + 1)

    visit(root, None, 0)
    return out
