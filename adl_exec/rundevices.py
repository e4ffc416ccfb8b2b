"""What a run hands to skills and what it keeps: the skills' context (devices, seed, tuning),
the evaluator, and bringing the arm to a standstill through the backend."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from adl_exec.skill import SkillContext
from adl_exec.skillcall import Runtime

STANDSTILL_SPEED = 0.01    # rad/s: every joint slower than this counts as standing still
SETTLE_LIMIT_S = 5.0       # s of sim time to reach a standstill after a brake


def skill_context(backend: Any, world: dict[str, Any], seed: int,
                  events: Any) -> SkillContext:
    """The skills' context: the devices the backend offers (``backend.devices()``), the run's
    seed and generator, per-skill parameters from the world's ``skill_params:``, the object
    models the devices bring (``devices.object_models``); never the backend itself, so no
    skill reaches the simulator's truth."""
    devices = backend.devices() if callable(getattr(backend, "devices", None)) else None
    return SkillContext(clock=getattr(devices, "clock", None), arm=getattr(devices, "arm", None),
                        gripper=getattr(devices, "gripper", None),
                        camera=getattr(devices, "camera", None),
                        model=getattr(devices, "model", None),
                        base=getattr(devices, "base", None),
                        params={str(k): dict(v) for k, v in
                                (world.get("skill_params") or {}).items()},
                        object_models=dict(getattr(devices, "object_models", None) or {}),
                        rng=np.random.default_rng(seed), seed=seed, events=events)


def skill_clock_reader(clock: Any) -> Callable[[], float]:
    """A reader of ``clock.time`` (s) for the event log."""
    return lambda: float(clock.time)


def evaluator_of(backend: Any) -> Any:
    """The backend's evaluator (ground truth, safety monitor, simulated user): its
    ``evaluator`` attribute, or the backend itself when it plays that part."""
    return getattr(backend, "evaluator", None) or backend


def settle(backend: Any, limit: float = SETTLE_LIMIT_S) -> float | None:
    """Step the sim until the arm stands still; the time it took (sim s), None if it did not."""
    speed = getattr(backend, "arm_speed", None)
    if not callable(speed):
        return None
    t0 = float(backend.time)
    step = float(getattr(backend, "dt", 0.02))
    while float(backend.time) - t0 <= limit:
        if speed() < STANDSTILL_SPEED:
            return round(float(backend.time) - t0, 4)
        backend.advance(step)
    return None


def come_to_rest(backend: Any, rt: Runtime) -> None:
    """However the tree ended (a failed motion may still be braking), the run ends with the
    arm at a standstill: brake if it still moves, then wait for the standstill."""
    speed = getattr(backend, "arm_speed", None)
    if callable(speed) and speed() >= STANDSTILL_SPEED:
        rt.brake()
        settle(backend)
