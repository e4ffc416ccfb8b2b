"""Kind ``placeable``: a free upright object to pick and place -- a cylinder (a mug, a bottle,
a can) or an open bowl (``shape: bowl``: the wall of skills/sim/kinds/bowl.py, ``radius`` its
rim's) -- with a seeded radius and height and the soft-finger grip model of
skills/sim/kinds/grip.py, and -- when it names a ``target_on`` entity -- the evaluator's
placement measures: where it ended up against a spot on that entity's top.

Measures (evaluator only, never seen by skills): ``<name>_position_m`` and ``<name>_tilt_deg``
for every placeable; for the one with a target also ``target_error_m`` (m, its base centre to
the spot), ``tilt_deg`` (its axis from vertical), ``released`` (no contact with the robot),
``knocked_over`` (the other placeables, built before it, tilted beyond ``knocked_deg``) and
``placed`` (within ``success_m`` and ``upright_deg``, released, nothing knocked over).  For
every placeable too (a pick's): ``<name>_start_m`` (its base centre at the first physics
step), ``<name>_size_m`` ([radius, height] as drawn), ``<name>_max_lift_m`` (its base's
greatest rise above its start while the hand held it) and ``<name>_released``.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import Field

from adl_exec.worlds.fields import Ident, draw, drawn, vector
from adl_exec.worlds.kinds import EntitySection, WorldKind
from adl_exec.worlds.sections import Placement
from skills.sim.kinds.base import Entity, draw_placement


class PlaceableSection(EntitySection):
    """An upright cylinder or bowl standing with its base centre at ``pose``; optionally a
    target."""

    shape: Literal["cylinder", "bowl"] = "cylinder"
    radius: drawn(gt=0.005, le=0.5)                       # m (a bowl: its rim)
    height: drawn(gt=0.01, le=1.0)                        # m
    pose: Placement                                       # base centre, on its support
    mass: float = Field(0.25, gt=0.0, le=20.0)            # kg
    friction: float = Field(0.9, ge=0.0, le=10.0)         # lateral
    colour: vector(4, ge=0.0, le=1.0) = [0.85, 0.25, 0.2, 1.0]
    target_on: Ident | None = None          # the entity whose top holds the target spot
    target_at: vector(2) = [0.0, 0.0]       # m, the spot from that top's centre (world x, y)
    success_m: float = Field(0.03, gt=0.0, le=1.0)
    upright_deg: float = Field(10.0, gt=0.0, le=90.0)
    knocked_deg: float = Field(30.0, gt=0.0, le=90.0)


def tilt_deg(client: int, body: int) -> float:
    """The body's z axis from world vertical, deg."""
    import pybullet as p

    _, quat = p.getBasePositionAndOrientation(body, physicsClientId=client)
    R = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
    return float(np.degrees(np.arccos(np.clip(R[2, 2], -1.0, 1.0))))


class Placeable(Entity):
    """``body``, drawn ``radius`` and ``height``; ``target`` (world point) or None."""

    kind = "placeable"

    def __init__(self, section: PlaceableSection, ctx: Any) -> None:
        import pybullet as p

        super().__init__(section.name)
        self.client = ctx.client
        self.radius = draw(section.radius, ctx.rng)
        self.height = draw(section.height, ctx.rng)
        pose = draw_placement(section.pose, ctx.rng)
        self.body, self.com_height = self._build(section, ctx, pose)
        p.changeDynamics(self.body, -1, lateralFriction=section.friction,
                         spinningFriction=0.002, rollingFriction=0.0005,
                         physicsClientId=ctx.client)
        self.section = section
        robots = ctx.of_kind("robot")
        self.robot_body = robots[0].robot.body if robots else None
        from skills.sim.kinds.grip import SoftGrip

        # the pads' friction patch on the held object (as on the spoon's handle): pybullet's
        # few point contacts of flat pads on a cylinder let it pivot about the finger axis
        # as the hand moves (24-32 deg measured in a 1 s carry); rubber pads do not
        self.grip = SoftGrip(ctx.client, robots[0].robot, self.body, -1) if robots else None
        self.others = list(ctx.of_kind("placeable"))
        self.target: np.ndarray | None = None
        self.start: np.ndarray | None = None       # base centre at the first step, world m
        self.max_lift = 0.0                        # m, the base's greatest rise while held
        if section.target_on is not None:
            on = ctx.the(section.target_on)
            bodies = [on.body] if hasattr(on, "body") else list(getattr(on, "bodies", []))
            lo, hi = zip(*(p.getAABB(b, physicsClientId=ctx.client) for b in bodies),
                         strict=True)
            lo_xyz, hi_xyz = np.min(np.array(lo), axis=0), np.max(np.array(hi), axis=0)
            self.target = np.array([(lo_xyz[0] + hi_xyz[0]) / 2 + section.target_at[0],
                                    (lo_xyz[1] + hi_xyz[1]) / 2 + section.target_at[1],
                                    hi_xyz[2]])

    def _build(self, section: PlaceableSection, ctx: Any, pose: Any) -> tuple[int, float]:
        """The body, and its centre of mass's height above its base (pybullet reports a
        body's pose at its centre of mass)."""
        import pybullet as p

        if section.shape == "bowl":
            from skills.sim.kinds.bowl import bowl_shapes
            from skills.sim.urdf import Link, Robot, inertial_of, load

            shapes = bowl_shapes(ctx, self.radius, self.height, tuple(section.colour))
            inertial = inertial_of(shapes, section.mass)
            body = load(ctx.client, Robot(self.name, [Link(self.name, shapes, inertial)]),
                        pose.position.tolist(), pose.quat.tolist(), fixed=False)
            return body, float(inertial.com[2])
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=self.radius, height=self.height,
                                     physicsClientId=ctx.client)
        vis = p.createVisualShape(p.GEOM_CYLINDER, radius=self.radius, length=self.height,
                                  rgbaColor=list(section.colour), physicsClientId=ctx.client)
        centre = pose.position + np.array([0.0, 0.0, self.height / 2])
        body = p.createMultiBody(section.mass, col, vis, centre.tolist(), pose.quat.tolist(),
                                 physicsClientId=ctx.client)
        return body, self.height / 2

    def after_step(self, t: float) -> None:
        if self.grip is not None:
            self.grip.step()
        if self.start is None:
            self.start = self.base_centre()
            return
        lift = float(self.base_centre()[2] - self.start[2])
        if lift > self.max_lift and self.grip is not None and self.grip.holding:
            self.max_lift = lift

    def base_centre(self) -> np.ndarray:
        """The centre of the object's bottom face, world m."""
        import pybullet as p

        pos, quat = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        R = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        return np.asarray(pos, float) - R[:, 2] * self.com_height

    def released(self) -> bool:
        import pybullet as p

        if self.robot_body is None:
            return True
        return not p.getContactPoints(self.body, self.robot_body, physicsClientId=self.client)

    def measures(self) -> dict[str, Any]:
        tilt = tilt_deg(self.client, self.body)
        out: dict[str, Any] = {
            f"{self.name}_position_m": [round(float(v), 4) for v in self.base_centre()],
            f"{self.name}_tilt_deg": round(tilt, 2),
            f"{self.name}_size_m": [round(self.radius, 4), round(self.height, 4)],
            f"{self.name}_max_lift_m": round(self.max_lift, 4),
            f"{self.name}_released": self.released()}
        if self.start is not None:
            out[f"{self.name}_start_m"] = [round(float(v), 4) for v in self.start]
        if self.target is None:
            return out
        s = self.section
        error = float(np.linalg.norm(self.base_centre() - self.target))
        knocked = [e.name for e in self.others
                   if tilt_deg(e.client, e.body) > s.knocked_deg]
        released = self.released()
        out.update({"target_m": [round(float(v), 4) for v in self.target],
                    "target_error_m": round(error, 4), "tilt_deg": round(tilt, 2),
                    "released": released, "knocked_over": knocked,
                    "placed": bool(error <= s.success_m and tilt <= s.upright_deg and released
                                   and not knocked)})
        return out

    def touchable(self) -> frozenset[int]:
        return frozenset({self.body})


def build(section: PlaceableSection, ctx: Any) -> Placeable:
    return Placeable(section, ctx)


KIND = WorldKind("placeable", PlaceableSection, "skills.sim.kinds.placeable:build",
                 refs={"target_on": ("primitive", "table", "placeable", "urdf")},
                 doc="a free upright cylinder or bowl to pick and place, with the placement "
                     "measures")
