"""The whole world file: which sections exist, which are required, and which scene it builds.

The pybullet backend builds a door when the world has ``door:`` and a feeding scene when it has
``feeding:`` (skills/sim/backend.py), so a world carries at most one of them, and a world named
after a scene (``world: door``) must carry that scene's section.
"""

from __future__ import annotations

from typing import Any

from adl_exec.errors import did_you_mean
from adl_exec.worlds.fields import Name, Problem, Section
from adl_exec.worlds.scenes import Door, Feeding
from adl_exec.worlds.sections import Camera, Physics, Robot

SCENES = ("door", "feeding")   # the scene sections; the backend picks its builder by key
# Top-level sections a world once allowed that nothing reads: an error, with where they belong.
NOT_READ = {"faults": "a world's faults are not read: give a fault file to run, campaign or "
                      "serve with --faults FILE",
            "objects": "no builder reads an objects section"}


class World(Section):
    """A world file (``adl-exec validate`` and every run check it before building anything)."""

    world: Name
    backend: Name
    description: str = ""
    physics: Physics
    robot: Robot
    camera: Camera
    door: Door | None = None
    feeding: Feeding | None = None


def scene_problems(data: dict[str, Any]) -> list[Problem]:
    """Which scene the world builds, checked on the raw mapping (so it is reported even when a
    section has errors of its own): at most one scene section, and the one its name promises.
    A misspelt scene key (``doro:``) is reported once, as an unknown key."""
    present = [s for s in SCENES if s in data]
    found: list[Problem] = []
    if len(present) > 1:
        found.append(Problem((present[1],), f"both {' and '.join(present)} sections",
                             "at most one scene section: the backend builds one scene"))
    name = data.get("world")
    if name in SCENES and name not in present and not any(
            did_you_mean(str(k), [name]) for k in data if k not in World.model_fields):
        found.append(Problem(("world",), f"world {name!r} without a '{name}:' section",
                             f"a '{name}:' section describing the {name} scene"))
    return found
