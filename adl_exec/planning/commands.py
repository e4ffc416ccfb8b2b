"""The command-line side of planning: ``adl-exec pddl`` and ``adl-exec run --goal``.

``run --goal "DoorOpen(door)"`` takes the domain, world and ``init`` of a task tree (the one
the command text names, or else the one whose world is ``--world``) and runs, instead of its
hand-written tree, a generated tree with a single ``plan:`` node for the goal.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import yaml

from adl_exec.errors import SpecError, SpecErrors
from adl_exec.grammar import Call, GrammarError, parse_call
from adl_exec.registry import SkillRegistry
from adl_exec.spec import Domain

GOAL_ARG = "--goal"


def split_atoms(text: str) -> list[tuple[str, int]]:
    """``"A(x, y), not B(z)"`` -> [("A(x, y)", 0), ("not B(z)", 9)]: commas at depth 0 split."""
    out, depth, start = [], 0, 0
    for i, ch in enumerate(text + ","):
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        elif ch == "," and depth == 0:
            piece = text[start:i]
            if piece.strip():
                out.append((piece.strip(), start + len(piece) - len(piece.lstrip())))
            start = i + 1
    return out


def parse_goal(texts: list[str], domain: Domain) -> list[Call]:
    """The goal atoms given on the command line, checked against the domain's predicates
    (errors as ``--goal:1:col: error: ...``, exit 2)."""
    errors = SpecErrors()
    goal: list[Call] = []
    for text in texts:
        for piece, col in split_atoms(text):
            try:
                call = parse_call(piece)
            except GrammarError as exc:
                errors.add(SpecError(GOAL_ARG, 1, col + exc.col + 1, f"{exc.message} in "
                                     f"{piece!r}", "an atom such as DoorOpen(door)"))
                continue
            pred = domain.predicates.get(call.name)
            if pred is None:
                errors.add(SpecError(GOAL_ARG, 1, col + 1, f"unknown predicate {call.name!r}",
                                     "a predicate of domain " + repr(domain.name)))
            elif len(pred.params) != len(call.args):
                errors.add(SpecError(GOAL_ARG, 1, col + 1, f"{call} with {len(call.args)} "
                                     "argument(s)", f"{len(pred.params)} for {pred.name}"))
            else:
                goal.append(call)
    if not goal and not errors:
        errors.add(SpecError(GOAL_ARG, 1, 1, "an empty goal", "at least one atom"))
    errors.raise_if_any()
    return goal


def _same_file(a: str | Path, b: str | Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def task_for_world(tasks: list, world: str | None):
    """The task tree whose default world is ``world`` (for ``run --goal`` without a command)."""
    from adl_exec.triggers import NoTaskMatch
    if world:
        for entry in tasks:
            data = yaml.safe_load(Path(entry.path).read_text()) or {}
            rel = data.get("world") if isinstance(data, dict) else None
            if isinstance(rel, str) and _same_file(Path(entry.path).parent / rel, world):
                return entry
    raise NoTaskMatch(f"{GOAL_ARG} needs a task (a command, task name or tree file) or a "
                      "--world that a task tree uses, to take its domain and init from", [])


def goal_tree(tree_path: str | Path, goals: list[str], replans: int,
              registry: SkillRegistry) -> Path:
    """Write a tree that plans for ``goals`` with the domain, world and init of
    ``tree_path``; returns its path (in a fresh temporary folder)."""
    from adl_exec.schema import load_task
    spec = load_task(tree_path, registry, check_types=False)
    goal = parse_goal(goals, spec.domain)
    data = {
        "task": f"{spec.task}_goal",
        "description": f"plan for {', '.join(str(g) for g in goal)} (from {spec.task})",
        "domain": str(Path(spec.domain.file).resolve()),
        "world": str(Path(spec.world_path).resolve()) if spec.world_path else None,
        "init": [str(c) for c in spec.init],
        "tree": {"plan": {"goal": [str(g) for g in goal], "replans": replans}},
    }
    if data["world"] is None:
        del data["world"]
    out = Path(tempfile.mkdtemp(prefix="adl-exec-goal-")) / f"{spec.task}_goal.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


def add_pddl_parser(sub: argparse._SubParsersAction) -> None:
    ap = sub.add_parser("pddl", help="write a domain (and a tree's goal) as PDDL files")
    ap.add_argument("domain", help="domain file (YAML)")
    ap.add_argument("--tree", help="a tree with init and a plan: node (or --goal) for "
                    "problem.pddl")
    ap.add_argument("--goal", action="append", default=[],
                    help='goal atoms, e.g. "DoorOpen(door), Empty(gripper)" (with --tree)')
    ap.add_argument("-o", "--out", default=".", help="output folder (default: here)")


def cmd_pddl(args: argparse.Namespace, registry: SkillRegistry) -> int:
    from adl_exec.planning.pddl_writer import write_pddl
    from adl_exec.schema import load_domain, load_task
    domain = load_domain(args.domain, registry)
    spec = load_task(args.tree, registry, check_types=False) if args.tree else None
    goal = parse_goal(args.goal, domain) if args.goal else None
    paths = write_pddl(domain, registry, args.out, spec, goal)
    for p in paths:
        print(f"wrote {p}")
    if spec is not None and len(paths) == 1:
        print(f"note: {args.tree} has no plan: node and no --goal was given: no problem.pddl")
    return 0
