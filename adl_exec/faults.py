"""The fault injector of one run: counts calls at the named points, fires faults, logs them.

Points are skill names (every skill call passes through ``SkillCall``, which asks
``on_call``) and the sim clock (the run loop asks ``on_tick``).  A fired fault of layer
``skill`` is applied by ``SkillCall`` (replace, perturb, raise, hang, delay); one of layer
``sim`` is handed to ``backend.inject``; one of layer ``user`` becomes a run command.  Every
firing is written to the event log.  All randomness comes from one generator seeded by the
run's seed, so a run with faults replays exactly.
"""

from __future__ import annotations

import copy
import threading
from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np

from adl_exec.faultspec import FAULT_TYPES, Fault, Trigger
from adl_exec.skill import EventSink, NullEvents


class InjectedFault(RuntimeError):
    """The exception a ``skill.raise`` fault throws inside a skill call."""


@dataclass
class _Armed:
    fault: Fault
    calls: int = 0
    fired: int = 0

    def due(self, now: float, rng: np.random.Generator) -> bool:
        """Does this call (already counted) fire the fault?"""
        if self.fired >= self.fault.times:
            return False
        trig = self.fault.trigger
        if trig.probability is not None:
            return bool(rng.random() < trig.probability)
        if trig.sim_time is not None:
            return now >= trig.sim_time - 1e-9
        return self.calls == (trig.call or 1) + self.fired


def _kind_matches(fault: Fault, inputs: dict[str, Any]) -> bool:
    """Sim faults on ``execute`` may name the trajectory kind they strike (turn, free, ...)."""
    want = fault.param("kind") or ""
    if not want:
        return True
    traj = inputs.get("traj")
    return want in str(getattr(traj, "kind", "")).split("+")


class FaultInjector:
    """Implements ``SkillContext.faults``: ``on_call`` at skill starts, ``on_tick`` per tick."""

    def __init__(self, faults: list[Fault], seed: int = 0, events: EventSink | None = None,
                 backend: Any = None) -> None:
        self.armed = [_Armed(f) for f in faults]
        self.rng = np.random.default_rng([int(seed), 104729])
        self.events = events or NullEvents()
        self.backend = backend
        self.fired: list[dict[str, Any]] = []
        self._release = threading.Event()

    # --- compatibility with the NoFaults placeholder -------------------------------------------
    def check(self, point: str, **info: Any) -> None:
        return None

    @property
    def configured(self) -> list[dict[str, Any]]:
        return [a.fault.to_log() for a in self.armed]

    def _fire(self, armed: _Armed, point: str, now: float, **extra: Any) -> None:
        armed.fired += 1
        record = {"fault": armed.fault.name, "point": point, "sim_time": round(now, 4),
                  "call": armed.calls, "trigger": armed.fault.trigger.describe(),
                  "params": {**armed.fault.type.params, **armed.fault.params}, **extra}
        self.fired.append(record)
        self.events.event("fault", **record)

    def _inject(self, armed: _Armed, point: str, now: float) -> None:
        inject = getattr(self.backend, "inject", None)
        if not callable(inject):
            self._fire(armed, point, now, applied=False, note="the backend takes no sim faults")
            return
        try:
            note = inject(armed.fault.type.effect, {**armed.fault.type.params,
                                                    **armed.fault.params})
        except Exception as exc:   # a broken injection must not take the run down
            self._fire(armed, point, now, applied=False, note=f"inject failed: {exc!r}")
            return
        self._fire(armed, point, now, applied=True, note=str(note or ""))

    def on_call(self, skill: str, inputs: dict[str, Any], now: float) -> Fault | None:
        """Count a call of ``skill``; fire due faults.  Returns the skill-layer fault that
        ``SkillCall`` must apply to this call (sim faults are injected here already)."""
        apply: Fault | None = None
        for a in self.armed:
            f = a.fault
            if f.type.layer not in ("skill", "sim") or skill not in f.targets:
                continue
            if f.type.layer == "sim" and f.trigger.sim_time is not None:
                continue      # sim faults at a sim time fire from on_tick
            if not _kind_matches(f, inputs):
                continue
            a.calls += 1
            if not a.due(now, self.rng):
                continue
            if f.type.layer == "sim":
                self._inject(a, skill, now)
            elif apply is None:
                self._fire(a, skill, now)
                apply = f
        return apply

    def on_tick(self, now: float) -> list[str]:
        """Fire faults due at sim time ``now``; returns user commands (stop, pause, resume)."""
        commands = []
        for a in self.armed:
            f = a.fault
            if f.trigger.sim_time is None or a.fired >= f.times or now < f.trigger.sim_time - 1e-9:
                continue
            if f.type.layer == "user":
                a.calls += 1
                self._fire(a, "user", now)
                commands.append(f.type.effect)
                later = float(f.param("resume_after") or 0.0)
                if f.type.effect == "pause" and later > 0:
                    self.armed.append(_Armed(Fault(FAULT_TYPES["user.resume"],
                                                   Trigger(sim_time=now + later))))
            elif f.type.layer == "sim":
                a.calls += 1
                self._inject(a, "sim_time", now)
        return commands

    # --- hangs --------------------------------------------------------------------------------
    def hang(self) -> None:
        """Block like a skill that never returns (until the run ends and ``release`` is called,
        so the stuck worker thread can finish)."""
        self._release.wait()

    def release(self) -> None:
        self._release.set()

    def counts(self) -> dict[str, int]:
        return dict(Counter(r["fault"] for r in self.fired))


# ------------------------------------------------------------------ output perturbations


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-12 else v


def _replace_field(outputs: dict[str, Any], field: str, fn: Any) -> dict[str, Any]:
    name, _, attr = field.partition(".")
    if name not in outputs:
        raise KeyError(f"the skill has no output {name!r}")
    obj = copy.copy(outputs[name])
    if attr:
        setattr(obj, attr, fn(np.asarray(getattr(obj, attr), float)))
    else:
        obj = fn(np.asarray(obj, float))
    return {**outputs, name: obj}


def perturb_outputs(fault: Fault, outputs: dict[str, Any],
                    rng: np.random.Generator) -> tuple[dict[str, Any], dict[str, Any]]:
    """Apply an output fault (offset, noise, phantom); returns (outputs, what was done)."""
    effect = fault.type.effect
    if effect == "offset":
        delta = np.asarray(fault.param("offset"), float)
        return _replace_field(outputs, fault.param("field"), lambda v: v + delta), \
            {"field": fault.param("field"), "delta": delta.round(4).tolist()}
    if effect == "noise":
        sigma = float(fault.param("sigma"))
        out = _replace_field(outputs, fault.param("field"),
                             lambda v: v + rng.normal(0.0, sigma, v.shape))
        return out, {"field": fault.param("field"), "sigma": sigma}
    if effect == "phantom":
        handle, door = outputs.get("handle"), outputs.get("door")
        if handle is None:
            raise KeyError("a false positive needs a 'handle' output")
        along = _unit(np.cross([0.0, 0.0, 1.0], np.asarray(handle.axis, float)))
        if door is not None and along @ (np.asarray(door.hinge_point) - handle.pivot) < 0:
            along = -along
        shift = along * float(fault.param("shift"))
        out = _replace_field(outputs, "handle.pivot", lambda v: v + shift)
        return out, {"field": "handle.pivot", "delta": shift.round(4).tolist(),
                     "note": "a handle reported where there is none"}
    return outputs, {}
