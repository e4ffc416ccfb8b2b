"""Leaf behaviours: domain actions (fixed lifecycle), skill leaves, conditions and waits.

An action runs: preconditions (symbolic) -> checks (skills binding outputs) -> run (skills,
RUNNING while the arm moves) -> verify (sensor skills) -> effects on the symbolic state.
Halting it halts the running skill and brakes the arm.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable
from typing import Any

import py_trees
from py_trees.common import Status as PT

from adl_exec.grammar import Arg, Call, Sym
from adl_exec.skill import Status
from adl_exec.skillcall import Runtime, SkillCall
from adl_exec.spec import ActionDef

_TO_PT = {Status.SUCCESS: PT.SUCCESS, Status.FAILURE: PT.FAILURE, Status.RUNNING: PT.RUNNING}


class _SkillDriver(py_trees.behaviour.Behaviour):
    """Base for leaves that start and tick skill calls, and halt them when interrupted."""

    def __init__(self, name: str, rt: Runtime) -> None:
        super().__init__(name=name)
        self.rt = rt
        self.current: SkillCall | None = None

    def _drive(self, make: Callable[[], SkillCall]) -> tuple[Status, str]:
        """Start the call made by ``make()`` or tick the one in progress."""
        if self.current is None:
            try:
                self.current = make()
            except Exception as exc:
                return Status.FAILURE, f"cannot call skill: {exc}"
            status, reason = self.current.start()
        else:
            status, reason = self.current.tick()
        if status != Status.RUNNING:
            self.current = None
        return status, reason

    def terminate(self, new_status: PT) -> None:
        if new_status == PT.INVALID and self.current is not None and self.current.running:
            self.current.halt()
            self.rt.brake()
            self.feedback_message = f"halted while running {self.current.label}"
            self.on_halt()
        self.current = None

    def on_halt(self) -> None:
        """Hook for subclasses (actions record their timing)."""


class ActionBehaviour(_SkillDriver):
    """A domain action called with actual args: ``grasp(handle, gripper, home, pose2, traj1)``."""

    def __init__(self, name: str, rt: Runtime, action: ActionDef, args: tuple[Arg, ...]) -> None:
        super().__init__(name, rt)
        self.action = action
        self.mapping = action.mapping(args)
        sub = [(part, c.substitute(self.mapping)) for part, calls in (
            ("pre", action.pre), ("check", action.checks), ("run", action.run),
            ("verify", action.verify)) for c in calls]
        self.steps: list[tuple[str, Call]] = sub
        self.effects = [c.substitute(self.mapping) for c in action.effects]
        self.index = 0
        self.t0 = (0.0, 0.0)

    def initialise(self) -> None:
        self.index = 0
        self.current = None
        self.t0 = (time.perf_counter(), self.rt.sim_time())
        self.feedback_message = ""
        self._note("start")

    def _note(self, status: str, **info: Any) -> None:
        """Tell the backend's evaluator (``note_action``, if it keeps per-action books) that
        the domain action started or ended; its bugs are logged, never break the tree."""
        note = getattr(self.rt.evaluator, "note_action", None)
        if not callable(note):
            return
        try:
            note(self.action.name, status, **info)
        except Exception as exc:
            self.rt.ctx.events.event("error", where="note_action", action=self.action.name,
                                     error=repr(exc), traceback=traceback.format_exc())

    def _record(self, status: str, reason: str) -> None:
        rec = {"name": self.name, "status": status,
               "sim_s": round(self.rt.sim_time() - self.t0[1], 4),
               "wall_s": round(time.perf_counter() - self.t0[0], 4), "reason": reason}
        self.rt.actions.append(rec)
        self.rt.ctx.events.event("action", **rec)
        self._note(status, sim_s=rec["sim_s"])

    def _fail(self, reason: str) -> PT:
        self.feedback_message = reason
        self._record("failure", reason)
        return PT.FAILURE

    def on_halt(self) -> None:
        self._record("halted", self.feedback_message)

    def update(self) -> PT:
        while self.index < len(self.steps):
            part, call = self.steps[self.index]
            if part == "pre":
                if not self.rt.state.holds(call):
                    return self._fail(f"precondition {call} does not hold")
                self.index += 1
                continue
            if part == "verify":
                pred = self.rt.domain.predicates.get(call.name)
                if pred is None or not pred.sensor:
                    self.rt.ctx.events.event("note", action=self.name,
                                             message=f"verify {call}: no sensor, skipped")
                    self.index += 1
                    continue
                # default args bind the loop's call: mypy cannot infer such a lambda
                status, reason = self._drive(
                    lambda c=call, s=pred.sensor: SkillCall.positional(  # type: ignore[misc]
                        self.rt, s, c.args, inputs_only=True, label=f"{s} for {c}"))
                if status == Status.RUNNING:
                    self.feedback_message = f"verify: {call} (sensing)"
                    return PT.RUNNING
                if (status == Status.SUCCESS) == call.negated:
                    why = reason or ("it holds" if call.negated else "it does not hold")
                    return self._fail(f"verify: {call} failed: {pred.sensor}: {why}")
            else:
                status, reason = self._drive(  # the lambda as above
                    lambda c=call: SkillCall.positional(  # type: ignore[misc]
                        self.rt, c.name, c.args, label=str(c)))
                if status == Status.RUNNING:
                    self.feedback_message = f"{part}: {call} running"
                    return PT.RUNNING
                if status != Status.SUCCESS:
                    return self._fail(f"{part}: {call} failed: {reason}")
            self.index += 1
        self.rt.state.apply(self.effects)
        self.feedback_message = ""
        self._record("success", "")
        return PT.SUCCESS


class SkillLeaf(_SkillDriver):
    """A ``skill:`` leaf: inputs from ``in:`` (default: the symbol named like the param),
    outputs bound per ``out:`` (default: under the param's own name)."""

    def __init__(self, name: str, rt: Runtime, skill: str, inputs: dict[str, Arg],
                 outputs: dict[str, str]) -> None:
        super().__init__(name, rt)
        self.skill = skill
        self.inputs = inputs
        self.outputs = outputs

    def _make(self) -> SkillCall:
        cls = self.rt.registry.get(self.skill)
        if cls is None:
            raise LookupError(f"unknown skill {self.skill!r}")
        args: list[tuple] = []
        for p in cls.params:
            arg = (self.inputs.get(p.name, Sym(p.name)) if p.direction == "in"
                   else Sym(self.outputs.get(p.name, p.name)))
            args.append((p, arg))
        return SkillCall(self.rt, cls, args, self.name)

    def update(self) -> PT:
        status, reason = self._drive(self._make)
        self.feedback_message = (f"{self.skill}: {reason}" if status == Status.FAILURE
                                 else "running" if status == Status.RUNNING else "")
        return _TO_PT[status]


class ConditionLeaf(_SkillDriver):
    """``condition: Atom(...)``: asks the predicate's sensor if it has one, else the state."""

    def __init__(self, name: str, rt: Runtime, call: Call) -> None:
        super().__init__(name, rt)
        self.call = call

    def update(self) -> PT:
        pred = self.rt.domain.predicates.get(self.call.name)
        if pred is None or not pred.sensor:
            ok = self.rt.state.holds(self.call)
            reason = "" if ok else "it is false in the symbolic state"
        else:
            sensor: str = pred.sensor      # checked above (a lambda would lose the narrowing)
            status, reason = self._drive(lambda: SkillCall.positional(
                self.rt, sensor, self.call.args, inputs_only=True, label=str(self.call)))
            if status == Status.RUNNING:
                return PT.RUNNING
            ok = (status == Status.SUCCESS) != self.call.negated
            reason = f"{pred.sensor}: {reason or 'it holds'}" if not ok else ""
        self.feedback_message = "" if ok else f"condition {self.call} does not hold: {reason}"
        return PT.SUCCESS if ok else PT.FAILURE


class WaitLeaf(py_trees.behaviour.Behaviour):
    """Wait for ``seconds`` of simulated time (the backend's clock, not the wall clock)."""

    def __init__(self, name: str, rt: Runtime, seconds: float) -> None:
        super().__init__(name=name)
        self.rt = rt
        self.seconds = seconds
        self.t0 = 0.0

    def initialise(self) -> None:
        self.t0 = self.rt.sim_time()

    def update(self) -> PT:
        left = self.seconds - (self.rt.sim_time() - self.t0)
        self.feedback_message = f"{max(left, 0.0):.2f}s left"
        return PT.SUCCESS if left <= 1e-9 else PT.RUNNING
