"""A planning task (state + goal) as a unified-planning ``Problem``.

Objects are the symbols of the state, the goal, the run's bound symbols, the tree's declared
``objects`` and the constants actions create.  ``Known(x)`` holds for every bound symbol (the
run's bindings are the truth about what perception found).  An action param whose skill input
type an object does not fit gets a static ``Fits_<action>_<param>`` precondition (true only for
the objects that fit), so the planner offers each skill only values of its declared type.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import unified_planning.model as upm
from unified_planning.shortcuts import (
    BoolType,
    Fluent,
    InstantaneousAction,
    Not,
    Object,
    Problem,
    UserType,
    get_environment,
)

from adl_exec.grammar import Call, Sym
from adl_exec.planning.model import KNOWN, ActionModel, DomainModel, PlanningError
from adl_exec.skill import types_compatible
from adl_exec.state import Atom, atom_str

get_environment().credits_stream = None      # no banner on stdout for every planner call
UNTYPED = "Symbol"      # an object no skill binds (``gripper``): usable only as a name


@dataclass
class PlanTask:
    """What to plan: the current atoms, the goal, and which symbols hold values of which type."""

    atoms: set[Atom]
    goal: list[Call]
    bound: dict[str, str] = field(default_factory=dict)     # symbol -> value type
    objects: list[str] = field(default_factory=list)         # extra names (the tree's)


@dataclass
class BuiltProblem:
    """The UP problem with the maps back to our names."""

    problem: upm.Problem
    objects: dict[str, upm.Object]
    models: dict[str, ActionModel]          # UP action name -> model
    unreachable: list[str] = field(default_factory=list)   # goal atoms no step can reach


def _ident(name: str) -> str:
    if not name.replace("_", "a").isalnum():
        raise PlanningError(f"{name!r} cannot be a planning object (use a plain name)")
    return name


def _atom_names(atoms: Iterable[Atom]) -> list[str]:
    out = []
    for _, args in atoms:
        for a in args:
            if not isinstance(a, str):
                raise PlanningError(f"literal {a!r} in an atom: planning needs object names")
            out.append(a)
    return out


def build_problem(dm: DomainModel, task: PlanTask, name: str = "task") -> BuiltProblem:
    """The UP problem for ``task`` over the domain model ``dm``."""
    thing = UserType("thing")
    scratch = {s for am in dm.actions.values() for s in am.scratch.values()}
    bound = {s: t for s, t in task.bound.items() if s not in scratch}   # never objects
    task = PlanTask(task.atoms, task.goal, bound, task.objects)
    types: dict[str, str] = {c: t for c, t in dm.constants().items()}
    types.update(task.bound)
    goal_atoms = [(c.name, tuple(a.name if isinstance(a, Sym) else a for a in c.args))
                  for c in task.goal]
    names = [*_atom_names(task.atoms), *_atom_names(goal_atoms), *task.bound, *task.objects,
             *types]
    for am in dm.actions.values():
        names += [a.name for c in (*am.pre, *am.effects) for a in c.args
                  if isinstance(a, Sym) and a.name not in am.action.params]
    objects = {n: Object(_ident(n), thing) for n in dict.fromkeys(names)}
    fluents = {p.name: Fluent(p.name, BoolType(), **{f"a{i}": thing for i in range(len(p.params))})
               for p in dm.domain.predicates.values()}
    pb = Problem(name)
    pb.add_objects(list(objects.values()))
    for f in fluents.values():
        pb.add_fluent(f, default_initial_value=False)
    models: dict[str, ActionModel] = {}
    domains, reach = param_domains(dm, objects, task, types)
    for am in dm.actions.values():
        act = InstantaneousAction(am.name, **{p: thing for p in am.choose})
        params = {p: act.parameter(p) for p in am.choose}

        def term(c: Call, params: dict = params) -> Any:
            args = [params[a.name] if a.name in params else objects[a.name] for a in c.args
                    if isinstance(a, Sym)]
            return fluents[c.name](*args)
        for c in am.pre:
            act.add_precondition(Not(term(c)) if c.negated else term(c))
        for p in am.choose:
            fitting = domains[am.name, p]
            if len(fitting) < len(objects):
                fits = Fluent(f"Fits_{am.name}_{p}", BoolType(), a0=thing)
                pb.add_fluent(fits, default_initial_value=False)
                for o in sorted(fitting):
                    pb.set_initial_value(fits(objects[o]), True)
                act.add_precondition(fits(params[p]))
        for c in am.effects:       # deletes, then adds: an add wins as in STRIPS
            if c.negated:
                act.add_effect(term(c), False)
        for c in am.effects:
            if not c.negated:
                act.add_effect(term(c), True)
        pb.add_action(act)
        models[am.name] = am
    for pred, args in task.atoms:
        if pred in fluents:
            pb.set_initial_value(fluents[pred](*[objects[a] for a in args]), True)
    if dm.has_known:
        for sym in task.bound:
            pb.set_initial_value(fluents[KNOWN](objects[sym]), True)
    for c, (pred, args) in zip(task.goal, goal_atoms, strict=True):
        if pred not in fluents:
            raise PlanningError(f"goal {c}: {pred} is not a predicate of domain "
                                f"{dm.domain.name!r}")
        atom = fluents[pred](*[objects[a] for a in args])  # type: ignore[index]  # goals name objects
        pb.add_goal(Not(atom) if c.negated else atom)
    unreachable = [str(c) for c, (pred, args) in zip(task.goal, goal_atoms, strict=True)
                   if not c.negated and (pred, args) not in task.atoms
                   and any(a not in reach.get((pred, i), set()) for i, a in enumerate(args))]
    return BuiltProblem(pb, objects, models, unreachable)


def _fits(type_name: str | None, wants: list[str] | None) -> bool:
    """Whether an object of value type ``type_name`` (None: a bare name) may feed every skill
    input that reads the param (types ``wants``; None: no skill reads it)."""
    for want in wants or ():
        if want == "Symbol":
            if type_name is not None:
                return False
        elif type_name is None or not types_compatible(type_name, want):
            return False
    return True


def param_domains(dm: DomainModel, objects: dict[str, Any], task: PlanTask,
                  types: dict[str, str]
                  ) -> tuple[dict[tuple[str, str], set[str]], dict[tuple[str, int], set[str]]]:
    """The objects each chosen param may take: those of a fitting value type that can ever
    stand at the param's place in its precondition atoms (a relaxed reachability from the
    initial atoms through the effects, to a fixpoint).  It keeps the grounding small.  Also
    returns, per (predicate, argument place), the objects that can ever stand there."""
    reach: dict[tuple[str, int], set[str]] = {}
    init = set(task.atoms) | ({(KNOWN, (b,)) for b in task.bound} if dm.has_known else set())
    for pred, args in init:
        for i, a in enumerate(args):
            reach.setdefault((pred, i), set()).add(a)
    doms: dict[tuple[str, str], set[str]] = {}
    changed = True
    while changed:
        changed = False
        for am in dm.actions.values():
            for p in am.choose:
                d = {o for o in objects if _fits(types.get(o), am.wants.get(p))}
                for c in am.pre:
                    for i, a in enumerate(c.args):
                        if not c.negated and isinstance(a, Sym) and a.name == p:
                            d &= reach.get((c.name, i), set())
                only_deleted = [(c.name, i) for c in am.effects for i, a in enumerate(c.args)
                                if isinstance(a, Sym) and a.name == p]
                if only_deleted and all(c.negated for c in am.effects
                                        if any(isinstance(a, Sym) and a.name == p
                                               for a in c.args)) and \
                        not any(isinstance(a, Sym) and a.name == p for c in am.pre
                                for a in c.args):
                    for key in only_deleted:        # deleting what never holds is a no-op
                        d &= reach.get(key, set())
                doms[am.name, p] = d
            for c in am.effects:
                if c.negated:
                    continue
                for i, a in enumerate(c.args):
                    if not isinstance(a, Sym):
                        continue
                    new = doms[am.name, a.name] if a.name in am.choose else {a.name}
                    have = reach.setdefault((c.name, i), set())
                    if not new <= have:
                        have |= new
                        changed = True
    return doms, reach


def atoms_text(atoms: Iterable[Atom]) -> list[str]:
    return sorted(atom_str(a) for a in atoms)
