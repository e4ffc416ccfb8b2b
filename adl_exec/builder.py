"""Build the py_trees tree from a validated TaskSpec (no backend needed to build)."""

from __future__ import annotations

import py_trees
from py_trees.common import ParallelPolicy

from adl_exec.action import ActionBehaviour, ConditionLeaf, SkillLeaf, WaitLeaf
from adl_exec.decorators import Guard, Repeat, Retry, SimTimeout
from adl_exec.scopes import Cleanup, ResetState
from adl_exec.skillcall import Runtime
from adl_exec.spec import Node


def _secs(s: float) -> str:
    return f"{s:g}s"


def node_label(node: Node) -> str:
    """A readable default name: ``grasp(handle, ...)``, ``retry×3``, ``timeout 30s``."""
    o = node.opts
    return {
        "retry": lambda: f"retry×{o.get('times')}",
        "repeat": lambda: f"repeat×{o.get('times')}",
        "timeout": lambda: f"timeout {_secs(o.get('seconds') or 0)}",
        "guard": lambda: f"guard {o.get('call')}",
        "action": lambda: str(o.get("call")),
        "skill": lambda: str(o.get("skill")),
        "condition": lambda: f"{o.get('call')}?",
        "wait": lambda: f"wait {_secs(o.get('seconds') or 0)}",
        "reset_state": lambda: "reset state: " + ", ".join(str(a) for a in o.get("atoms", [])),
    }.get(node.kind, lambda: node.kind)()


def build(node: Node, rt: Runtime) -> py_trees.behaviour.Behaviour:
    """The behaviour for ``node`` and its children."""
    name = node.name or node_label(node)
    o = node.opts
    kids = [build(c, rt) for c in node.children]
    k = node.kind
    if k in ("sequence", "reactive_sequence"):
        return py_trees.composites.Sequence(name, memory=(k == "sequence"), children=kids)
    if k in ("fallback", "reactive_fallback"):
        return py_trees.composites.Selector(name, memory=(k == "fallback"), children=kids)
    if k == "parallel":
        policy = (ParallelPolicy.SuccessOnOne() if o.get("policy") == "one"
                  else ParallelPolicy.SuccessOnAll(synchronise=True))
        return py_trees.composites.Parallel(name, policy=policy, children=kids)
    if k == "retry":
        return Retry(name, kids[0], num_failures=o["times"])
    if k == "repeat":
        return Repeat(name, kids[0], num_success=o["times"])
    if k == "timeout":
        return SimTimeout(name, kids[0], o["seconds"], rt.sim_time)
    if k == "guard":
        return Guard(name, kids[0], o["call"], rt.state)
    if k == "cleanup":
        return Cleanup(name, kids[0], kids[1], rt.pending_cleanups)
    if k == "reset_state":
        return ResetState(name, rt, o["atoms"])
    if k == "include":
        return py_trees.decorators.PassThrough(name, kids[0])
    if k == "action":
        return ActionBehaviour(name, rt, o["action"], o["call"].args)
    if k == "skill":
        return SkillLeaf(name, rt, o["skill"], o["inputs"], o["outputs"])
    if k == "condition":
        return ConditionLeaf(name, rt, o["call"])
    if k == "wait":
        return WaitLeaf(name, rt, o["seconds"])
    if k == "plan":
        from adl_exec.planning.replan import PlanBehaviour
        return PlanBehaviour(name, rt, o["plan"])
    raise ValueError(f"unknown node kind {k!r}")
