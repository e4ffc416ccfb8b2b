"""Write a domain (and a task's planning problem) as PDDL files a standard planner accepts.

The text comes from unified-planning's ``PDDLWriter`` over the same ``Problem`` the
in-process planner solves, so the files and the executive's plans cannot drift apart.  The
domain alone (no task) is written with an empty initial state and no goal.
"""

from __future__ import annotations

from pathlib import Path

from unified_planning.io import PDDLWriter

from adl_exec.grammar import Call
from adl_exec.planning.model import model_domain
from adl_exec.planning.problem import PlanTask, build_problem
from adl_exec.registry import SkillRegistry
from adl_exec.spec import Domain, Node, TaskSpec
from adl_exec.state import ground


def find_plan_nodes(node: Node) -> list[Node]:
    """The ``plan:`` nodes of a tree, in order."""
    found = [node] if node.kind == "plan" else []
    for child in node.children:
        found += find_plan_nodes(child)
    return found


def task_for(spec: TaskSpec, goal: list[Call] | None = None) -> PlanTask | None:
    """The planning task of a tree: its ``init``, the goal given or that of its first
    ``plan:`` node, and the world's named configurations as bound symbols."""
    objects: list[str] = []
    if goal is None:
        nodes = find_plan_nodes(spec.root)
        if not nodes:
            return None
        goal = nodes[0].opts["plan"].goal
        objects = list(nodes[0].opts["plan"].objects)
    bound = {n: "JointConfig" for n in (spec.world.named_configs if spec.world else {})}
    return PlanTask({ground(c) for c in spec.init}, list(goal), bound, objects)


def _with_preconditions(text: str) -> str:
    """Give every action a ``:precondition`` (an empty ``(and)`` when it has none): the PDDL
    grammar allows leaving it out, but some parsers (the ``pddl`` package) require it."""
    out: list[str] = []
    lines = text.splitlines()
    for i, line in enumerate(lines):
        out.append(line)
        nxt = lines[i + 1].strip() if i + 1 < len(lines) else ""
        if line.strip().startswith(":parameters") and nxt.startswith(":effect"):
            out.append("  :precondition (and )")
    return "\n".join(out) + "\n"


def write_pddl(domain: Domain, registry: SkillRegistry, out_dir: str | Path,
               spec: TaskSpec | None = None, goal: list[Call] | None = None) -> list[Path]:
    """Write ``domain.pddl`` and, when a task (a tree with a goal) is given, ``problem.pddl``;
    returns the paths written."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    dm = model_domain(domain, registry)
    task = task_for(spec, goal) if spec is not None else None
    built = build_problem(dm, task or PlanTask(set(), []), name=spec.task if spec else domain.name)
    writer = PDDLWriter(built.problem)
    paths = [out / "domain.pddl"]
    paths[0].write_text(_with_preconditions(writer.get_domain()))
    if task is not None:
        paths.append(out / "problem.pddl")
        paths[1].write_text(writer.get_problem())
    return paths
