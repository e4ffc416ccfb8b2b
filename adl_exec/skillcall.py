"""One skill invocation from start to finish: bind inputs, start, tick, halt, bind outputs.

Action checks, action bodies, sensors in verify, ``skill:`` leaves and sensor conditions all run
a skill the same way, so they share this single runner (and its exception and log handling).
It is also the one place where skill-level faults are applied (keyed by skill name: replace a
result, perturb an output, raise, hang, delay) and where skill code runs under the watchdog's
wall-clock deadline, so neither trees nor skills know about either.
"""

from __future__ import annotations

import contextlib
import time
import traceback
from dataclasses import dataclass, field
from typing import Any

from adl_exec.faults import InjectedFault, perturb_outputs
from adl_exec.faultspec import Fault
from adl_exec.grammar import Arg, Lit, Sym
from adl_exec.reach import reach_record
from adl_exec.registry import SkillRegistry
from adl_exec.skill import Param, Skill, SkillContext, SkillResult, Status
from adl_exec.spec import Domain
from adl_exec.state import Bindings, WorldState, describe
from adl_exec.watchdog import DeadlineRunner


@dataclass
class Runtime:
    """What every behaviour of one run shares: skills, context, symbolic state, bindings."""

    registry: SkillRegistry
    ctx: SkillContext
    domain: Domain
    state: WorldState = field(default_factory=WorldState)
    bindings: Bindings = field(default_factory=Bindings)
    actions: list[dict[str, Any]] = field(default_factory=list)
    deadlines: DeadlineRunner | None = None     # None: call skills on the tick thread
    active: list[SkillCall] = field(default_factory=list)    # calls that answered RUNNING
    out_of_reach: list[dict[str, Any]] = field(default_factory=list)   # adl_exec/reach.py
    pending_cleanups: list[Any] = field(default_factory=list)  # Cleanup nodes not yet run
    # the runner's side, never handed to skills: the backend (brake) and its evaluator
    backend: Any = None
    evaluator: Any = None
    faults: Any = None          # the fault injector (it can reach the backend's sim faults)

    def sim_time(self) -> float:
        """The backend's clock (s) when the runner gave one, else the skills' clock."""
        try:
            return float(self.backend.time) if self.backend is not None else self.ctx.time
        except Exception:
            return 0.0

    def brake(self) -> None:
        """Stop the arm through the backend, when it can (halt must leave the robot safe)."""
        fn = getattr(self.backend, "brake", None)
        if callable(fn):
            try:
                fn()
            except Exception as exc:
                self.ctx.events.event("error", where="backend.brake", error=repr(exc))


class SkillCall:
    """A skill class applied to positional args (one per param, in declared order)."""

    def __init__(self, rt: Runtime, cls: type[Skill], args: list[tuple[Param, Arg]],
                 label: str = "") -> None:
        self.rt = rt
        self.cls = cls
        self.args = args
        self.label = label or cls.name
        self.skill: Skill | None = None
        self.running = False
        self.inputs: dict[str, Any] = {}
        self._t0 = (0.0, 0.0)
        self.fault: Fault | None = None
        self.delay_until: float | None = None
        self.control_error: Exception | None = None   # raised by pause/resume

    @staticmethod
    def positional(rt: Runtime, name: str, args: tuple[Arg, ...], inputs_only: bool = False,
                   label: str = "") -> SkillCall:
        """A call ``name(args...)``; ``inputs_only`` maps args onto inputs (sensors)."""
        cls = rt.registry.get(name)
        if cls is None:
            raise LookupError(f"unknown skill {name!r}")
        params = cls.inputs() if inputs_only else cls.params
        return SkillCall(rt, cls, list(zip(params, args, strict=False)), label)

    def _resolve(self) -> str:
        """Fill ``self.inputs``; returns a failure reason or ""."""
        self.inputs = {}
        for p, a in self.args:
            if p.direction != "in":
                continue
            if isinstance(a, Lit):
                self.inputs[p.name] = a.value
            elif p.type == "Symbol":
                self.inputs[p.name] = a.name
            elif a.name in self.rt.bindings:
                self.inputs[p.name] = self.rt.bindings.get(a.name)
            else:
                return (f"input '{p.name}' of {self.cls.name}: symbol '{a.name}' is not bound "
                        "(no earlier skill produced it)")
        return ""

    def _call(self, fn: Any, phase: str) -> Any:
        """Run skill code, under the watchdog's deadline when the run has one."""
        if self.rt.deadlines is None:
            return fn()
        return self.rt.deadlines.call(fn, self.cls.name, phase)

    def _set_running(self, running: bool) -> None:
        self.running = running
        if running and self not in self.rt.active:
            self.rt.active.append(self)
        elif not running and self in self.rt.active:
            self.rt.active.remove(self)

    def start(self) -> tuple[Status, str]:
        self._t0 = (time.perf_counter(), self.rt.sim_time())
        why = self._resolve()
        if why:
            return self._finish(SkillResult.failure(why))
        faults = self.rt.faults
        on_call = getattr(faults, "on_call", None)
        self.fault = on_call(self.cls.name, self.inputs, self.rt.sim_time()) if on_call else None
        fault: Any = self.fault        # not None below: every effect but "" comes from a fault
        effect = fault.type.effect if fault else ""
        if effect == "fail":
            return self._finish(SkillResult.failure(
                f"{fault.param('message')} (injected {fault.name})"))
        if effect == "delay_fail":
            self.delay_until = self.rt.sim_time() + float(fault.param("seconds"))
            self._set_running(True)
            return Status.RUNNING, ""
        try:
            if effect == "raise":
                raise InjectedFault(f"{fault.param('message')} ({fault.name})")
            if effect == "hang":
                self._call(faults.hang, "start")
            self.skill = self.cls(self.rt.ctx)
            result = self._call(lambda: self.skill.start(dict(self.inputs)), "start")
        except Exception as exc:
            return self._crash(exc)
        return self._handle(result)

    def tick(self) -> tuple[Status, str]:
        if self.delay_until is not None and self.running:
            if self.rt.sim_time() < self.delay_until - 1e-9:
                return Status.RUNNING, ""
            self.delay_until = None
            assert self.fault is not None
            return self._finish(SkillResult.failure(
                f"timed out after {float(self.fault.param('seconds')):g} s of planning "
                f"(injected {self.fault.name})"))
        if not self.running or self.skill is None:
            return Status.FAILURE, f"{self.cls.name} is not running"
        if self.control_error is not None:
            exc, self.control_error = self.control_error, None
            return self._crash(exc)
        try:
            result = self._call(self.skill.tick, "tick")
        except Exception as exc:
            return self._crash(exc)
        return self._handle(result)

    def halt(self) -> None:
        """Halt a running skill (it must brake the arm); logged as status 'halted'."""
        if not self.running:
            return
        self._set_running(False)
        self.delay_until = None
        if self.skill is not None:
            try:
                self._call(self.skill.halt, "halt")
            except Exception as exc:
                self.rt.ctx.events.event("error", where=f"{self.cls.name}.halt",
                                         error=repr(exc), traceback=traceback.format_exc())
        self._log("halted", "halted", {}, {})

    def pause(self) -> None:
        """Pause a running skill that supports it (``Skill.pause``); others just wait."""
        self._control("pause")

    def resume(self) -> None:
        self._control("resume")

    def _control(self, phase: str) -> None:
        """Call the skill's ``pause``/``resume``; if it raises, the skill is halted (the arm
        brakes) and its next tick fails with the error, as a raise in ``tick`` would."""
        fn = getattr(self.skill, phase, None)
        if not (self.running and callable(fn)):
            return
        try:
            self._call(fn, phase)
        except Exception as exc:
            self.control_error = exc
            with contextlib.suppress(Exception):
                self.skill.halt()  # type: ignore[union-attr]  # running: the skill was built

    def _crash(self, exc: Exception) -> tuple[Status, str]:
        self._set_running(False)
        reason = f"skill {self.cls.name} raised {type(exc).__name__}: {exc}"
        self._log("failure", reason, {}, {},
                  traceback="".join(traceback.format_exception(exc)))
        return Status.FAILURE, reason

    def _handle(self, result: Any) -> tuple[Status, str]:
        if not isinstance(result, SkillResult):
            return self._finish(SkillResult.failure(
                f"skill {self.cls.name} returned {type(result).__name__}, not a SkillResult"))
        if result.status == Status.RUNNING:
            self._set_running(True)
            return Status.RUNNING, ""
        if result.status == Status.SUCCESS and self.fault is not None and \
                self.fault.type.effect in ("offset", "noise", "phantom"):
            try:
                outputs, done = perturb_outputs(self.fault, result.outputs, self.rt.ctx.rng)
            except (KeyError, AttributeError, TypeError, ValueError) as exc:
                done = {"error": f"cannot perturb: {exc}"}
            else:
                result.outputs = outputs
            result.info = {**result.info, "injected": {"fault": self.fault.name, **done}}
        if result.status == Status.SUCCESS:
            for p, a in self.args:
                if p.direction != "out":
                    continue
                if p.name not in result.outputs:
                    return self._finish(SkillResult.failure(
                        f"skill {self.cls.name} succeeded without output '{p.name}'"))
                if isinstance(a, Sym):
                    self.rt.bindings.bind(a.name, result.outputs[p.name], p.type)
        return self._finish(result)

    def _finish(self, result: SkillResult) -> tuple[Status, str]:
        self._set_running(False)
        status = "success" if result.status == Status.SUCCESS else "failure"
        self._log(status, result.reason, result.outputs, result.info)
        reason = result.reason or ("" if result.status == Status.SUCCESS
                                   else f"{self.cls.name} failed without a reason")
        if result.status == Status.FAILURE:
            rec = reach_record(self.cls.name, self.label, reason, result.info,
                               self.rt.sim_time())
            if rec is not None:
                self.rt.out_of_reach.append(rec)
        return result.status, reason

    def _log(self, status: str, reason: str, outputs: dict[str, Any], info: dict[str, Any],
             **extra: Any) -> None:
        wall = time.perf_counter() - self._t0[0]
        sim = self.rt.sim_time() - self._t0[1]
        if self.fault is not None:
            extra = {"fault": self.fault.name, **extra}
        self.rt.ctx.events.event(
            "skill_call", skill=self.cls.name, call=self.label,
            inputs={k: describe(v) for k, v in self.inputs.items()},
            outputs={k: describe(v) for k, v in outputs.items()},
            info=describe(info), status=status, reason=reason,
            wall_s=round(wall, 6), sim_s=round(sim, 6), **extra)
