"""A plan as a subtree of ``action:`` nodes, with the plan's causal links kept.

Each step becomes exactly the ``action:`` node a hand-written tree would have (pre, checks,
run, verify, effects of the domain action), in one sequence: the steps run in order (no
parallel arms), but for every precondition the link to the step (or the initial state) that
supplied it is recorded, so a failure can say which later steps it invalidates.
"""

from __future__ import annotations

from dataclasses import dataclass

from adl_exec.grammar import Call
from adl_exec.planning.model import DomainModel
from adl_exec.planning.planner import PlannedStep
from adl_exec.spec import Loc, Node
from adl_exec.state import Atom, atom_str, ground

INIT = -1      # the supplier index of an atom that held when the plan was made


@dataclass(frozen=True)
class CausalLink:
    """Step ``consumer`` needs ``atom``, which step ``supplier`` (or INIT) made true."""

    supplier: int
    atom: Atom
    consumer: int

    def to_log(self) -> dict:
        return {"from": "init" if self.supplier == INIT else self.supplier,
                "atom": atom_str(self.atom), "to": self.consumer}


def _ground_all(calls: list[Call], step: PlannedStep, dm: DomainModel) -> list[tuple[bool, Atom]]:
    act = dm.domain.actions[step.action]
    mapping = act.mapping(step.args)
    return [(c.negated, ground(c, mapping)) for c in calls]


def causal_links(steps: list[PlannedStep], dm: DomainModel) -> list[CausalLink]:
    """For each positive precondition (incl. the planner's ``Known``) of each step, the last
    earlier step that added it, else INIT."""
    links: list[CausalLink] = []
    supplier: dict[Atom, int] = {}
    for i, step in enumerate(steps):
        am = dm.actions[step.action]
        for neg, atom in _ground_all(am.pre, step, dm):
            if not neg:
                links.append(CausalLink(supplier.get(atom, INIT), atom, i))
        for neg, atom in _ground_all(am.effects, step, dm):
            if neg:
                supplier.pop(atom, None)
            else:
                supplier[atom] = i
    return links


def invalidated_by(failed: int, links: list[CausalLink]) -> list[int]:
    """The later steps that depend, directly or through other steps, on step ``failed``."""
    out: set[int] = set()
    frontier = {failed}
    while frontier:
        nxt = {lk.consumer for lk in links if lk.supplier in frontier} - out - {failed}
        out |= nxt
        frontier = nxt
    return sorted(out)


def action_nodes(steps: list[PlannedStep], dm: DomainModel, loc: Loc) -> list[Node]:
    """One ``action:`` node per step, as the tree loader would make for ``action: call``."""
    nodes = []
    for step in steps:
        call = step.call
        nodes.append(Node("action", loc, str(call),
                          opts={"call": call, "action": dm.domain.actions[step.action],
                                "call_loc": loc}))
    return nodes
