"""Helpers for tests on the real simulator: build the door world, run skills to completion."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml

from adl_exec.skill import Skill, SkillContext, SkillResult, Status
from skills.sim.backend import PybulletBackend

ROOT = Path(__file__).resolve().parents[1]


def door_world() -> dict:
    return yaml.safe_load((ROOT / "worlds" / "door.yaml").read_text())


def make_backend(seed: int, world: dict | None = None) -> tuple[PybulletBackend, SkillContext]:
    world = world or door_world()
    backend = PybulletBackend(world, seed)
    return backend, SkillContext(backend, world, np.random.default_rng(seed))


def run_skill(cls: type[Skill], ctx: SkillContext, max_sim_s: float = 60.0,
              **inputs: Any) -> SkillResult:
    """Start a skill and tick it (advancing the sim 20 ms a tick) until it finishes."""
    skill = cls(ctx)
    result = skill.start(inputs)
    t0 = ctx.backend.time
    while result.status == Status.RUNNING:
        assert ctx.backend.time - t0 < max_sim_s, f"{cls.name} still running after {max_sim_s} s"
        ctx.backend.advance(0.02)
        result = skill.tick()
    return result
