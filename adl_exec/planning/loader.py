"""The ``plan:`` node in a tree file: ``plan: {goal: [DoorOpen(door)], replans: 3}``.

``goal`` is a list of (possibly negated) atoms of the domain, naming objects; ``replans``
(default 3) how often the node may replan after a failure; ``objects`` extra object names
the planner may use besides those of the state, the goal and the domain's perception
actions; ``engine`` the planner (``pyperplan``, default, or ``fast-downward``).
"""

from __future__ import annotations

from typing import Any

from adl_exec.errors import did_you_mean
from adl_exec.grammar import Arg, Lit
from adl_exec.planning.planner import ENGINES
from adl_exec.planning.replan import PlanOptions
from adl_exec.spec import Node

DEFAULT_REPLANS = 3


def plan_node(loader: Any, ck: Any, kpath: tuple, body: Any, node: Node,
              params: dict[str, Arg]) -> Node | None:
    """Parse the body of a ``plan:`` node into ``node.opts['plan']`` (a PlanOptions);
    ``loader`` is the schema's TreeLoader, ``ck`` its Checker (errors are positioned)."""
    from adl_exec.schema import _check_atom
    m = ck.mapping(kpath, body, "plan", ("goal",), ("replans", "objects", "name", "engine"))
    if m is None:
        return None
    if isinstance(m.get("name"), str):
        node.name = m["name"]
    goal = []
    for ipath, c in ck.calls(kpath + ("goal",), m.get("goal"), "atom"):
        if loader.domain is not None and not _check_atom(ck, ipath, c, loader.domain.predicates):
            continue
        if any(isinstance(a, Lit) for a in c.args):
            ck.err(ipath, f"literal argument in goal {c}", "object names")
            continue
        goal.append(c.substitute(params))
    if "goal" in m and not goal and not ck.errors:
        ck.err(kpath + ("goal",), "an empty goal", "at least one atom")
    replans = DEFAULT_REPLANS
    if "replans" in m:
        v = loader._option(ck, kpath + ("replans",), m["replans"])
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            ck.err(kpath + ("replans",), repr(v), "a number of replans (0 or more)")
        else:
            replans = v
    objects = ck.str_list(kpath + ("objects",), m.get("objects", []), "objects", ident=True)
    engine = m.get("engine", ENGINES[0])
    if engine not in ENGINES:
        ck.err(kpath + ("engine",), repr(engine), " or ".join(ENGINES),
               did_you_mean(str(engine), ENGINES))
        engine = ENGINES[0]
    node.opts["plan"] = PlanOptions(goal, replans, objects, engine)
    if not node.name:
        node.name = "plan: " + ", ".join(str(g) for g in goal)
    return node
