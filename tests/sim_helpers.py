"""Helpers for tests on the real simulator: build the door world, run skills to completion."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import yaml

from adl_exec.rundevices import skill_context
from adl_exec.skill import NullEvents, Skill, SkillContext, SkillResult, Status
from skills.sim.backend import PybulletBackend

ROOT = Path(__file__).resolve().parents[1]


def door_world() -> dict:
    return yaml.safe_load((ROOT / "worlds" / "door.yaml").read_text())


# the backend behind each context made here: tests step the sim, skills cannot reach it
_BACKENDS: dict[int, PybulletBackend] = {}


def make_backend(seed: int, world: dict | None = None) -> tuple[PybulletBackend, SkillContext]:
    """A simulated world and the skill context the runner would give its skills."""
    world = world or door_world()
    backend = PybulletBackend(world, seed)
    ctx = skill_context(backend, world, seed, NullEvents())
    _BACKENDS[id(ctx)] = backend
    return backend, ctx


def run_skill(cls: type[Skill], ctx: SkillContext, max_sim_s: float = 60.0,
              **inputs: Any) -> SkillResult:
    """Start a skill and tick it (advancing the sim 20 ms a tick) until it finishes."""
    backend = _BACKENDS[id(ctx)]
    skill = cls(ctx)
    result = skill.start(inputs)
    t0 = backend.time
    while result.status == Status.RUNNING:
        assert backend.time - t0 < max_sim_s, f"{cls.name} still running after {max_sim_s} s"
        backend.advance(0.02)
        result = skill.tick()
    return result


def entity(world: dict, name: str) -> dict:
    """The world file's entity section called ``name`` (worlds are lists of entities)."""
    for section in world["entities"]:
        if section.get("name") == name:
            return section
    raise KeyError(f"no entity {name!r} in the world (has "
                   f"{[s.get('name') for s in world['entities']]})")


def run_task(phrase: str, seed: int, out: Path) -> dict:
    """``adl-exec run PHRASE --seed SEED`` in a fresh process: its summary.json, which must
    say success (else the assertion shows the reason and the run's stderr)."""
    proc = subprocess.run(
        [sys.executable, "-m", "adl_exec.cli", "run", phrase, "--seed", str(seed), "--out",
         str(out), "--quiet"], capture_output=True, text=True, timeout=600, cwd=ROOT)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "success", (summary.get("reason"), proc.stderr[-2000:])
    return summary
