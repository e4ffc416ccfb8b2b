"""One skill invocation from start to finish: bind inputs, start, tick, halt, bind outputs.

Action checks, action bodies, sensors in verify, ``skill:`` leaves and sensor conditions all run
a skill the same way, so they share this single runner (and its exception and log handling).
"""

from __future__ import annotations

import time
import traceback
from dataclasses import dataclass, field
from typing import Any

from adl_exec.grammar import Arg, Lit, Sym
from adl_exec.registry import SkillRegistry
from adl_exec.skill import Param, Skill, SkillContext, SkillResult, Status
from adl_exec.spec import Domain
from adl_exec.state import Bindings, WorldState, describe


@dataclass
class Runtime:
    """What every behaviour of one run shares: skills, context, symbolic state, bindings."""

    registry: SkillRegistry
    ctx: SkillContext
    domain: Domain
    state: WorldState = field(default_factory=WorldState)
    bindings: Bindings = field(default_factory=Bindings)
    actions: list[dict[str, Any]] = field(default_factory=list)

    def sim_time(self) -> float:
        backend = self.ctx.backend
        try:
            return float(backend.time) if backend is not None else 0.0
        except Exception:
            return 0.0

    def brake(self) -> None:
        """Stop the arm through the backend, when it can (halt must leave the robot safe)."""
        fn = getattr(self.ctx.backend, "brake", None)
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

    def start(self) -> tuple[Status, str]:
        self._t0 = (time.perf_counter(), self.rt.sim_time())
        why = self._resolve()
        if why:
            return self._finish(SkillResult.failure(why))
        try:
            self.skill = self.cls(self.rt.ctx)
            result = self.skill.start(dict(self.inputs))
        except Exception as exc:
            return self._crash(exc)
        return self._handle(result)

    def tick(self) -> tuple[Status, str]:
        if not self.running or self.skill is None:
            return Status.FAILURE, f"{self.cls.name} is not running"
        try:
            result = self.skill.tick()
        except Exception as exc:
            return self._crash(exc)
        return self._handle(result)

    def halt(self) -> None:
        """Halt a running skill (it must brake the arm); logged as status 'halted'."""
        if not self.running or self.skill is None:
            return
        self.running = False
        try:
            self.skill.halt()
        except Exception as exc:
            self.rt.ctx.events.event("error", where=f"{self.cls.name}.halt", error=repr(exc),
                                     traceback=traceback.format_exc())
        self._log("halted", "halted", {}, {})

    def _crash(self, exc: Exception) -> tuple[Status, str]:
        self.running = False
        reason = f"skill {self.cls.name} raised {type(exc).__name__}: {exc}"
        self._log("failure", reason, {}, {}, traceback=traceback.format_exc())
        return Status.FAILURE, reason

    def _handle(self, result: Any) -> tuple[Status, str]:
        if not isinstance(result, SkillResult):
            return self._finish(SkillResult.failure(
                f"skill {self.cls.name} returned {type(result).__name__}, not a SkillResult"))
        if result.status == Status.RUNNING:
            self.running = True
            return Status.RUNNING, ""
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
        self.running = False
        status = "success" if result.status == Status.SUCCESS else "failure"
        self._log(status, result.reason, result.outputs, result.info)
        reason = result.reason or ("" if result.status == Status.SUCCESS
                                   else f"{self.cls.name} failed without a reason")
        return result.status, reason

    def _log(self, status: str, reason: str, outputs: dict[str, Any], info: dict[str, Any],
             **extra: Any) -> None:
        wall = time.perf_counter() - self._t0[0]
        sim = self.rt.sim_time() - self._t0[1]
        self.rt.ctx.events.event(
            "skill_call", skill=self.cls.name, call=self.label,
            inputs={k: describe(v) for k, v in self.inputs.items()},
            outputs={k: describe(v) for k, v in outputs.items()},
            info=describe(info), status=status, reason=reason,
            wall_s=round(wall, 6), sim_s=round(sim, 6), **extra)
