"""The ``plan:`` node: plan from the goal, run the plan as action leaves, re-sense and replan.

On entry it plans from the symbolic state and the run's bindings (what perception found).
No plan: it fails at once, before anything moves, naming the goal and the state.  Otherwise
its child becomes a sequence of the plan's ``action:`` leaves (the same behaviours a
hand-written tree gets).  When a step fails (a check, the body, a precondition, or a verified
effect not observed), the atoms that step relied on or expected (its ``pre`` and ``verify``
atoms) are sensed again through their predicates' sensor skills and the state corrected
(after a failure in the body, what the step deletes and no sensor can confirm is unknown:
``At(gripper, somewhere)``); then it replans from there, up to ``replans`` times,
and finally fails with a report (the runner then brakes and brings the arm to a
standstill).  Every plan, failure, re-sensing and replan goes to the event log; the plan's
sequence is named after its steps, so the console shows each plan as it starts.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import py_trees
from py_trees.common import Status as PT

from adl_exec.action import ActionBehaviour, _SkillDriver
from adl_exec.decorators import failure_reason
from adl_exec.grammar import Call, Sym
from adl_exec.planning.model import DomainModel, PlanningError, model_domain
from adl_exec.planning.plan_tree import causal_links, invalidated_by
from adl_exec.planning.planner import PlannedStep, solve
from adl_exec.planning.problem import PlanTask, atoms_text
from adl_exec.skill import Status
from adl_exec.skillcall import Runtime, SkillCall
from adl_exec.state import atom_str, ground


@dataclass
class PlanOptions:
    """What a ``plan:`` node asks for."""

    goal: list[Call]
    replans: int = 3
    objects: list[str] = field(default_factory=list)
    engine: str = "pyperplan"


class _Verdict(py_trees.behaviour.Behaviour):
    """A leaf that answers at once: no plan (FAILURE) or nothing to do (SUCCESS)."""

    def __init__(self, name: str, ok: bool, message: str) -> None:
        super().__init__(name=name)
        self.ok = ok
        self.message = message

    def update(self) -> PT:
        self.feedback_message = "" if self.ok else self.message
        return PT.SUCCESS if self.ok else PT.FAILURE


class Resense(_SkillDriver):
    """Ask the sensor of each atom whether it holds, and correct the symbolic state."""

    def __init__(self, name: str, rt: Runtime, atoms: list[Call]) -> None:
        super().__init__(name, rt)
        self.atoms = atoms
        self.index = 0
        self.changes: list[dict[str, Any]] = []

    def initialise(self) -> None:
        self.index = 0
        self.current = None
        self.changes = []

    def _sensable(self, call: Call) -> str | None:
        """The sensor skill, when every value input of the atom is bound (else None)."""
        pred = self.rt.domain.predicates.get(call.name)
        cls = self.rt.registry.get(pred.sensor) if pred and pred.sensor else None
        if cls is None:
            return None
        for p, a in zip(cls.inputs(), call.args, strict=False):
            if p.type != "Symbol" and isinstance(a, Sym) and a.name not in self.rt.bindings:
                return None
        return cls.name

    def update(self) -> PT:
        while self.index < len(self.atoms):
            call = self.atoms[self.index]
            sensor = self._sensable(call)
            if sensor is None:
                self.index += 1
                continue
            # default args bind the loop's call: mypy cannot infer such a lambda
            status, reason = self._drive(
                lambda c=call, s=sensor: SkillCall.positional(  # type: ignore[misc]
                    self.rt, s, c.args, inputs_only=True, label=f"re-sense {c}"))
            if status == Status.RUNNING:
                return PT.RUNNING
            atom = ground(call)
            holds = status == Status.SUCCESS
            was = atom in self.rt.state.atoms
            if holds != was:
                (self.rt.state.atoms.add if holds else self.rt.state.atoms.discard)(atom)
                self.changes.append({"atom": atom_str(atom), "now": holds, "sensor": sensor,
                                     "reason": reason})
            self.index += 1
        return PT.SUCCESS


def _sense_list(step: PlannedStep, rt: Runtime) -> list[Call]:
    """The positive atoms the failed step relied on (pre) or expected (verify), grounded."""
    act = rt.domain.actions[step.action]
    mapping = act.mapping(step.args)
    out: list[Call] = []
    for c in (*act.pre, *act.verify):
        g = Call(c.name, c.substitute(mapping).args)
        if g not in out:
            out.append(g)
    return out


UNKNOWN = "somewhere"     # the value of a fluent a failed body left half-way (never bound)


def _moved_away(step: PlannedStep, reason: str, rt: Runtime) -> list[str]:
    """When a step failed after its body started (in ``run`` or ``verify``), the atoms its
    effects delete may no longer hold and no sensor can say.  An atom the step moves (it
    deletes ``At(gripper, p1)`` and adds ``At(gripper, p2)``) now has an unknown value:
    ``At(gripper, somewhere)``, which nothing can start from but a step that reads no
    value of it (letGo); any other such atom is dropped (``Empty(gripper)``)."""
    if not reason.startswith(("run:", "verify:")):
        return []
    act = rt.domain.actions[step.action]
    mapping = act.mapping(step.args)
    added = {c.name for c in act.effects if not c.negated}
    changed = []
    for c in act.effects:
        pred = rt.domain.predicates.get(c.name)
        atom = ground(c, mapping)
        if not c.negated or (pred and pred.sensor) or atom not in rt.state.atoms:
            continue
        rt.state.atoms.discard(atom)
        if c.name in added:
            adds = [ground(e, mapping) for e in act.effects if e.name == c.name and not e.negated]
            new = (atom[0], tuple(UNKNOWN if a != b else a for a, b in zip(atom[1], adds[0][1],
                                                                         strict=True)))
            rt.state.atoms.add(new)
            changed.append(f"{atom_str(atom)} -> {atom_str(new)}")
        else:
            changed.append(f"{atom_str(atom)} dropped")
    return changed


class PlanBehaviour(py_trees.decorators.Decorator):
    """Plans on entry, runs the plan, replans on failure (see the module docstring)."""

    def __init__(self, name: str, rt: Runtime, options: PlanOptions) -> None:
        super().__init__(name, _Verdict("plan pending", True, ""))
        self.rt = rt
        self.options = options
        self.dm: DomainModel | None = None
        self.steps: list[PlannedStep] = []
        self.links: list = []
        self.replans = 0
        self.plans = 0
        self.pending_why = ""
        self.seen: set[str] = set()

    # -- child management
    def _swap(self, child: py_trees.behaviour.Behaviour) -> None:
        self.children = [child]
        self.decorated = child
        child.parent = self

    def _log(self, kind: str, **fields: Any) -> None:
        self.rt.ctx.events.event(kind, node=self.name, **fields)

    def _goal_holds(self) -> bool:
        return all(self.rt.state.holds(g) for g in self.options.goal)

    def _task(self) -> PlanTask:
        """The planning task now; objects once named in the state stay objects (a dropped
        ``At(gripper, p)`` must not make the gripper vanish)."""
        b = self.rt.bindings
        for _, args in self.rt.state.atoms:
            self.seen.update(a for a in args if isinstance(a, str))
        return PlanTask(set(self.rt.state.atoms), list(self.options.goal),
                        {s: b.type_of(s) or "Any" for s in b.names()},
                        [*self.options.objects, *sorted(self.seen)])

    def _make_plan(self, why: str) -> bool:
        """Plan from the current state; the child becomes the plan (or a verdict leaf)."""
        self.plans += 1
        goal = ", ".join(str(g) for g in self.options.goal)
        state = atoms_text(self.rt.state.atoms)
        if self._goal_holds():
            self._log("plan", attempt=self.plans, why=why, goal=goal, state=state, steps=[],
                      status="goal holds")
            self._swap(_Verdict(f"goal holds: {goal}", True, ""))
            return True
        try:
            if self.dm is None:
                self.dm = model_domain(self.rt.domain, self.rt.registry)
                if self.dm.skipped:
                    self._log("note", message="actions left out of planning",
                              skipped=self.dm.skipped)
            result = solve(self.dm, self._task(), engine=self.options.engine)
        except PlanningError as exc:
            msg = f"cannot plan for {goal}: {exc}"
            self._log("plan", attempt=self.plans, why=why, goal=goal, state=state, steps=[],
                      status="error", error=str(exc))
            self._swap(_Verdict("no plan", False, msg))
            return False
        steps = result.steps or []
        self.links = causal_links(steps, self.dm) if result.found else []
        self._log("plan", attempt=self.plans, why=why, goal=goal, state=state,
                  status=result.status, engine=result.engine, steps=[str(s) for s in steps],
                  plan_s=round(result.plan_s, 4), solve_s=round(result.solve_s, 4),
                  links=[lk.to_log() for lk in self.links])
        if not result.found:
            msg = (f"goal {goal} is unreachable from [{', '.join(state)}]: the planner "
                   f"({result.engine}) found no plan ({result.status})")
            self._swap(_Verdict("no plan", False, msg))
            return False
        self.steps = steps
        label = "plan" if self.plans == 1 else f"replan {self.replans}/{self.options.replans}"
        names = " → ".join(s.action for s in steps)
        behaviours = [ActionBehaviour(str(s), self.rt, self.rt.domain.actions[s.action], s.args)
                      for s in steps]
        self._swap(py_trees.composites.Sequence(f"{label}: {names}", memory=True,
                                                children=behaviours))
        return True

    # -- py_trees hooks
    def initialise(self) -> None:
        self.replans = 0
        self.plans = 0
        self._make_plan("initial plan")

    def update(self) -> PT:
        child = self.decorated
        if child.status == PT.RUNNING:
            return PT.RUNNING
        if isinstance(child, _Verdict):
            self.feedback_message = child.message if not child.ok else ""
            if not child.ok:
                self._log("plan_stop", reason=child.message, replans=self.replans)
            return PT.SUCCESS if child.ok else PT.FAILURE
        if isinstance(child, Resense):
            self._log("resensed", changes=child.changes, state=atoms_text(self.rt.state.atoms))
            self._make_plan(self.pending_why)
            return self._after_replan()
        if child.status == PT.SUCCESS:
            if self._goal_holds():
                self.feedback_message = ""
                self._log("plan_done", replans=self.replans, steps=[str(s) for s in self.steps])
                return PT.SUCCESS
            missing = [str(g) for g in self.options.goal if not self.rt.state.holds(g)]
            return self._failed(len(self.steps) - 1, f"the plan ran but {', '.join(missing)} "
                                "does not hold")
        index = next((i for i, c in enumerate(child.children) if c.status == PT.FAILURE),
                     len(self.steps) - 1)
        return self._failed(index, failure_reason(child) or "a step failed")

    def _after_replan(self) -> PT:
        if isinstance(self.decorated, _Verdict) and not self.decorated.ok:
            self.feedback_message = (f"{self.decorated.message} (after {self.replans} "
                                     "replan(s))")
            self._log("plan_stop", reason=self.feedback_message, replans=self.replans)
            return PT.FAILURE
        return PT.RUNNING

    def _failed(self, index: int, reason: str) -> PT:
        step = self.steps[index]
        invalid = [str(self.steps[i]) for i in invalidated_by(index, self.links)]
        self._log("plan_step_failed", step=str(step), index=index, reason=reason,
                  invalidates=invalid, replans=self.replans)
        if self.replans >= self.options.replans:
            self.feedback_message = (f"{step} failed: {reason}; gave up after "
                                     f"{self.replans} replan(s)")
            self._log("plan_stop", reason=self.feedback_message, replans=self.replans)
            return PT.FAILURE
        self.replans += 1
        self.pending_why = f"{step} failed: {reason}"
        atoms = _sense_list(step, self.rt)
        dropped = _moved_away(step, reason, self.rt)
        self._log("replan", replan=self.replans, of=self.options.replans, why=self.pending_why,
                  sensing=[str(a) for a in atoms], dropped=dropped)
        self._swap(Resense(f"re-sense after {step.action} failed: "
                           + ", ".join(str(a) for a in atoms), self.rt, atoms))
        return PT.RUNNING

