"""What every built entity offers the backend, and what a builder is given.

An entity is built once, in world order, by its kind's builder ``build(section, ctx)``; the
backend then calls ``before_step(t)`` before and ``after_step(t)`` after every physics step,
merges ``measures()`` into summary.json (evaluator side only) and lets the safety monitor
treat ``touchable()`` bodies as ones the gripper may touch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from adl_exec.geometry import Pose
from adl_exec.worlds.fields import draw, draw_all
from adl_exec.worlds.sections import Placement


@dataclass
class BuildContext:
    """The backend's state a builder may use: physics client, the seed's one random stream
    (draw in a fixed order), the step, the entities built so far (by name) and a folder for
    generated meshes."""

    client: int
    rng: np.random.Generator
    dt: float
    entities: dict[str, Any] = field(default_factory=dict)
    assets: Any = None
    world_dir: Path | None = None       # files named in the world are relative to it

    def the(self, name: str) -> Any:
        """The entity built under ``name`` (the schema checked it is listed earlier)."""
        return self.entities[name]

    def of_kind(self, kind: str) -> list[Any]:
        return [e for e in self.entities.values() if e.kind == kind]


class Entity:
    """Base of built entities: no per-step work, no measures, nothing to touch."""

    kind = ""

    def __init__(self, name: str) -> None:
        self.name = name

    def before_step(self, t: float) -> None:
        """Called before each physics step (springs, latches, controllers)."""

    def after_step(self, t: float) -> None:
        """Called after each physics step (sensors, the simulated user, scoring)."""

    def measures(self) -> dict[str, Any]:
        """Ground truth for the evaluator (never for skills)."""
        return {}

    def touchable(self) -> frozenset[int]:
        """Bodies the gripper may touch (handles, a held spoon): not collisions."""
        return frozenset()


def yaw_quat(yaw: float) -> list[float]:
    """Quaternion (xyzw) of a rotation by ``yaw`` rad about world z."""
    return [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]


def draw_placement(place: Placement, rng: np.random.Generator) -> Pose:
    """Draw a placement (position first x, y, z, then yaw) into a Pose."""
    position = np.array(draw_all(list(place.position), rng), float)
    yaw = draw(place.yaw_deg, rng, math.pi / 180.0)
    return Pose(position, np.array(yaw_quat(yaw)))


def build_entity(client: int, raw: dict[str, Any], rng: np.random.Generator,
                 dt: float = 1.0 / 240.0, entities: dict[str, Any] | None = None) -> Any:
    """Validate and build one raw entity section in ``client`` (tests, benchmarks)."""
    from adl_exec.worlds.kinds import world_kind

    kind = world_kind(raw["kind"])
    from skills.sim.objects import AssetDir

    ctx = BuildContext(client, rng, dt, entities if entities is not None else {}, AssetDir())
    return kind.builder()(kind.schema.model_validate(raw), ctx)
