"""Kind ``primitive``: one box, cylinder or sphere, static or free (with a mass), placed with a
(possibly randomised) pose."""

from __future__ import annotations

from typing import Any

from pydantic import Field, model_validator

from adl_exec.worlds.fields import Problem, problems
from adl_exec.worlds.kinds import EntitySection, WorldKind
from adl_exec.worlds.sections import Placement
from skills.sim.kinds.base import Entity, draw_placement
from skills.sim.kinds.shapes import ShapeSpec


class PrimitiveSection(EntitySection):
    """A single shape: ``shape`` (its geometry and colour), ``pose``, ``static`` or free."""

    shape: ShapeSpec
    pose: Placement
    static: bool = True
    mass: float = Field(0.0, ge=0.0, le=1000.0)          # kg; > 0 when not static
    friction: float = Field(0.5, ge=0.0, le=10.0)        # lateral friction

    @model_validator(mode="after")
    def _mass(self) -> PrimitiveSection:
        if not self.static and self.mass <= 0:
            raise problems([Problem(("mass",), f"mass {self.mass:g} for a free primitive",
                                    "a mass > 0 (kg), or static: true")])
        return self


class Primitive(Entity):
    """``body`` and its drawn ``pose``; a free one may be touched by the gripper."""

    kind = "primitive"

    def __init__(self, section: PrimitiveSection, ctx: Any) -> None:
        import pybullet as p

        from skills.sim.kinds.shapes import to_shape
        from skills.sim.urdf import static_shapes

        super().__init__(section.name)
        self.client = ctx.client
        self.pose = draw_placement(section.pose, ctx.rng)
        shape = to_shape(section.shape, ctx.rng)
        mass = 0.0 if section.static else section.mass
        self.body = static_shapes(ctx.client, [shape], self.pose.position, self.pose.quat,
                                  mass=mass)[0]
        p.changeDynamics(self.body, -1, lateralFriction=section.friction,
                         physicsClientId=ctx.client)
        self.static = section.static

    def measures(self) -> dict[str, Any]:
        import pybullet as p

        pos, quat = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        return {f"{self.name}_position_m": [round(v, 4) for v in pos]} if not self.static \
            else {}

    def touchable(self) -> frozenset[int]:
        return frozenset() if self.static else frozenset({self.body})


def build(section: PrimitiveSection, ctx: Any) -> Primitive:
    return Primitive(section, ctx)


KIND = WorldKind("primitive", PrimitiveSection, "skills.sim.kinds.primitive:build",
                 doc="a box, cylinder or sphere, static or free")
