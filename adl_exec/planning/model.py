"""How a domain action looks to a PDDL planner: which params it chooses, which it creates.

A domain action mixes objects the planner must choose (``handle``, ``gripper``, the pose the
arm is at) with values that only a skill can compute at run time (the grasp pose that
``isGraspPossible`` binds, a trajectory, an angle).  Each param falls in one of four roles:

- ``choose``: no skill of the action binds it, and it appears in a ``pre`` or ``effects``
  atom or a skill reads it (``bowl`` of grabFood): a PDDL parameter over the objects;
- ``create``: a skill of the action binds it and it appears in an effect atom: a PDDL
  constant, named after the param when the action declares ``Known(param)`` (a perception
  action names the object it finds: ``handle``), else ``<action>_<param>`` (``grasp_p2``: the
  pose the grasp reaches), so re-running the action re-binds the same symbol;
- ``scratch``: a skill binds it and no atom mentions it (a trajectory): the run-time symbol
  ``<action>_<param>``, invisible to the planner;
- ``default``: in no atom, with a literal under the action's ``defaults`` (``angle``).

The planner also respects what the run time needs: a param a skill reads (not a ``Symbol``)
must be bound first, so when the domain declares ``Known(obj)`` the action gets a ``Known``
precondition for it, and an object is only chosen for a param whose skill input type it fits
(the validator's type rule), so a door estimate is never offered to ``isGraspPossible``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from adl_exec.grammar import Arg, Call, Lit, Sym
from adl_exec.registry import SkillRegistry
from adl_exec.spec import ActionDef, Domain

KNOWN = "Known"


class PlanningError(ValueError):
    """The domain or goal cannot be given to the planner (a message for the author)."""


@dataclass
class ActionModel:
    """One domain action as the planner sees it (see the module docstring for the roles)."""

    action: ActionDef
    choose: list[str] = field(default_factory=list)          # PDDL parameters, in order
    create: dict[str, str] = field(default_factory=dict)     # param -> constant name
    scratch: dict[str, str] = field(default_factory=dict)    # param -> run-time symbol
    defaults: dict[str, Any] = field(default_factory=dict)   # param -> literal value
    wants: dict[str, list[str]] = field(default_factory=dict)  # chosen param -> input types
    created_types: dict[str, str] = field(default_factory=dict)   # constant -> value type
    needs_known: list[str] = field(default_factory=list)     # chosen params read by skills
    pre: list[Call] = field(default_factory=list)            # with constants substituted
    effects: list[Call] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.action.name

    def call_args(self, chosen: dict[str, str]) -> tuple[Arg, ...]:
        """The full argument tuple of the domain action for the planner's choice."""
        out: list[Arg] = []
        for p in self.action.params:
            if p in chosen:
                out.append(Sym(chosen[p]))
            elif p in self.create:
                out.append(Sym(self.create[p]))
            elif p in self.scratch:
                out.append(Sym(self.scratch[p]))
            else:
                out.append(Lit(self.defaults[p]))
        return tuple(out)


@dataclass
class DomainModel:
    """Every plannable action of a domain, and the actions left out (with why)."""

    domain: Domain
    actions: dict[str, ActionModel]
    skipped: dict[str, str]
    has_known: bool

    def constants(self) -> dict[str, str]:
        """Constant name -> value type, over all actions."""
        out: dict[str, str] = {}
        for am in self.actions.values():
            out.update(am.created_types)
        return out


def _skill_uses(action: ActionDef, registry: SkillRegistry, domain: Domain
                ) -> list[tuple[str, str, str]]:
    """(param, direction, value type) for each arg of the action's skill calls, in order:
    checks, run, then the verify atoms' sensors (inputs only)."""
    uses: list[tuple[str, str, str]] = []
    for call in (*action.checks, *action.run):
        cls = registry.get(call.name)
        if cls is None:
            continue
        for p, a in zip(cls.params, call.args, strict=False):
            if isinstance(a, Sym):
                uses.append((a.name, p.direction, p.type))
    for atom in action.verify:
        pred = domain.predicates.get(atom.name)
        cls = registry.get(pred.sensor) if pred and pred.sensor else None
        if cls is None:
            continue
        for p, a in zip(cls.inputs(), atom.args, strict=False):
            if isinstance(a, Sym):
                uses.append((a.name, "in", p.type))
    return uses


def _atom_params(calls: tuple[Call, ...]) -> set[str]:
    return {a.name for c in calls for a in c.args if isinstance(a, Sym)}


def model_action(action: ActionDef, registry: SkillRegistry, domain: Domain,
                 defaults: dict[str, Any], has_known: bool) -> ActionModel:
    """The planner's view of one action; raises PlanningError when a param has no role."""
    am = ActionModel(action)
    uses = _skill_uses(action, registry, domain)
    in_pre = _atom_params(action.pre)
    in_atoms = in_pre | _atom_params(action.effects)
    known_effects = {a.name for c in action.effects if c.name == KNOWN and not c.negated
                     for a in c.args if isinstance(a, Sym)}
    bound: dict[str, str] = {}            # param -> the type of the first output binding it
    read_first: dict[str, list[str]] = {}  # param -> input types read before any binding
    for param, direction, type_name in uses:
        if direction == "out":
            bound.setdefault(param, type_name)
        elif param not in bound:
            read_first.setdefault(param, []).append(type_name)
    for p in action.params:
        # a param read before any skill binds it is chosen, even when a later skill rebinds
        # it (grabFood's held, which refineHeldSpoon replaces by the located estimate)
        if p in bound and p not in in_pre and p not in read_first:
            if p in in_atoms:
                const = p if p in known_effects else f"{action.name}_{p}"
                am.create[p] = const
                am.created_types[const] = bound[p]
            else:
                am.scratch[p] = f"{action.name}_{p}"
        elif p in defaults and p not in in_atoms:
            am.defaults[p] = defaults[p]
        elif p in in_atoms or p in read_first:     # a value a skill reads: chosen as well
            am.choose.append(p)
            if p in read_first:
                am.wants[p] = read_first[p]
                if has_known and any(t != "Symbol" for t in read_first[p]):
                    am.needs_known.append(p)
        else:
            raise PlanningError(
                f"action {action.name}: param '{p}' is in no atom and no skill binds it; "
                f"give it a value under the action's defaults: (e.g. defaults: {{{p}: ...}})")
    consts: dict[str, Arg] = {p: Sym(c) for p, c in am.create.items()}
    am.pre = [c.substitute(consts) for c in action.pre]
    am.effects = [c.substitute(consts) for c in action.effects]
    if has_known:
        am.pre += [Call(KNOWN, (Sym(p),)) for p in am.needs_known]
        am.effects += [Call(KNOWN, (Sym(c),)) for c in am.create.values()
                       if Call(KNOWN, (Sym(c),)) not in am.effects]
    return am


def model_domain(domain: Domain, registry: SkillRegistry) -> DomainModel:
    """The planner's view of every action; actions that cannot be modelled are skipped."""
    has_known = KNOWN in domain.predicates
    actions: dict[str, ActionModel] = {}
    skipped: dict[str, str] = {}
    for name, act in domain.actions.items():
        try:
            actions[name] = model_action(act, registry, domain,
                                         dict(getattr(act, "defaults", {}) or {}), has_known)
        except PlanningError as exc:
            skipped[name] = str(exc)
    return DomainModel(domain, actions, skipped, has_known)
