"""Kind ``placeable``: a free upright object to pick and place -- a cylinder (a mug, a bottle,
a can), an open bowl (``shape: bowl``: the wall of skills/sim/kinds/bowl.py, ``radius`` its
rim's) or a box (``shape: box``: ``size`` its footprint along its own x and y, turned by the
pose's yaw; ``texture_seed`` prints its faces with a feature-rich pattern, a packet's;
``model: true`` gives the robot that print's keypoint model, as a product's is built offline:
skills/sim/object_models.py) -- with a seeded radius and height and the soft-finger grip model of
skills/sim/kinds/grip.py, and -- when it names a ``target_on`` entity -- the evaluator's
placement measures: where it ended up against a spot on that entity's top.

Measures (evaluator only, never seen by skills): ``<name>_position_m`` and ``<name>_tilt_deg``
for every placeable; for the one with a target also ``target_error_m`` (m, its base centre to
the spot), ``tilt_deg`` (its axis from vertical), ``released`` (no contact with the robot),
``knocked_over`` (the other placeables, built before it, tilted beyond ``knocked_deg``) and
``placed`` (within ``success_m`` and ``upright_deg``, released, nothing knocked over).  For
every placeable too (a pick's): ``<name>_start_m`` (its base centre at the first physics
step), ``<name>_size_m`` ([radius, height] as drawn; a box's [x, y, height]),
``<name>_max_lift_m`` (its base's greatest rise above its start while the hand held it) and
``<name>_released``.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from adl_exec.worlds.fields import (
    Ident,
    Problem,
    Randomised,
    draw,
    draw_all,
    drawn,
    drawn_vector,
    problems,
    vector,
)
from adl_exec.worlds.kinds import EntitySection, WorldKind
from adl_exec.worlds.sections import Placement
from skills.sim.kinds.base import Entity, draw_placement


class PlaceableSection(EntitySection):
    """An upright cylinder, bowl or box standing with its base centre at ``pose``; optionally
    a target."""

    shape: Literal["cylinder", "bowl", "box"] = "cylinder"
    radius: drawn(gt=0.005, le=0.5) | None = None         # m (a bowl: its rim); not a box's
    size: drawn_vector(2, ge=0.01, le=1.0) | None = None  # m, a box's footprint (x, y)
    height: drawn(gt=0.01, le=1.0)                        # m
    texture_seed: int | None = Field(None, ge=0, le=2**31 - 1)   # a box's printed faces
    model: bool = False          # the robot knows it by sight: a printed box of one size
    pose: Placement                                       # base centre, on its support
    mass: float = Field(0.25, gt=0.0, le=20.0)            # kg
    friction: float = Field(0.9, ge=0.0, le=10.0)         # lateral
    colour: vector(4, ge=0.0, le=1.0) = [0.85, 0.25, 0.2, 1.0]
    target_on: Ident | None = None          # the entity whose top holds the target spot
    target_at: vector(2) = [0.0, 0.0]       # m, the spot from that top's centre (world x, y)
    success_m: float = Field(0.03, gt=0.0, le=1.0)
    upright_deg: float = Field(10.0, gt=0.0, le=90.0)
    knocked_deg: float = Field(30.0, gt=0.0, le=90.0)

    @model_validator(mode="after")
    def _dimensions(self) -> PlaceableSection:
        box = self.shape == "box"
        if box and self.size is None:
            raise problems([Problem(("size",), "a box without a size",
                                    "size: [x, y] (m), its footprint")])
        if not box and self.radius is None:
            raise problems([Problem(("radius",), f"a {self.shape} without a radius",
                                    "radius: a number (m)")])
        wrong = [k for k, v in (("radius", self.radius if box else None),
                                ("size", None if box else self.size),
                                ("texture_seed", None if box else self.texture_seed))
                 if v is not None]
        if wrong:
            raise problems([Problem((wrong[0],), f"{wrong[0]} for a {self.shape}",
                                    "radius for a cylinder or bowl; size and texture_seed "
                                    "for a box")])
        if self.model:
            self._modelled()
        return self

    def _modelled(self) -> None:
        """A modelled object is a printed box of one size (its model's)."""
        if self.shape != "box" or self.texture_seed is None:
            raise problems([Problem(("model",), f"model: true for a {self.shape}"
                                    + ("" if self.shape != "box" else " without a print"),
                                    "a box with a texture_seed (what its model is made of)")])
        drawn_ = [k for k, v in (("size", self.size), ("height", [self.height]))
                  if any(isinstance(x, Randomised) and x.range > 0 for x in v or [])]
        if drawn_:
            raise problems([Problem((drawn_[0],), f"a randomised {drawn_[0]} for a modelled "
                                    "object", "fixed numbers: a model is of one size")])

    def model_size(self) -> list[float]:
        """The modelled box's size (x, y, z m) as the file states it."""
        assert self.size is not None
        return [v.nominal if isinstance(v, Randomised) else float(v)
                for v in (*self.size, self.height)]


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
        self.size = (draw_all(list(section.size), ctx.rng) if section.size is not None
                     else None)                    # a box's footprint, m
        self.radius = (draw(section.radius, ctx.rng) if section.radius is not None
                       else None)                  # a cylinder's or bowl's, m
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
        if section.shape == "box":
            return self._box(section, ctx, pose), self.height / 2
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=self.radius, height=self.height,
                                     physicsClientId=ctx.client)
        vis = p.createVisualShape(p.GEOM_CYLINDER, radius=self.radius, length=self.height,
                                  rgbaColor=list(section.colour), physicsClientId=ctx.client)
        centre = pose.position + np.array([0.0, 0.0, self.height / 2])
        body = p.createMultiBody(section.mass, col, vis, centre.tolist(), pose.quat.tolist(),
                                 physicsClientId=ctx.client)
        return body, self.height / 2

    def _box(self, section: PlaceableSection, ctx: Any, pose: Any) -> int:
        """A box body; its faces printed (an OBJ with a texture, which every renderer shows)
        when ``texture_seed`` is set."""
        import pybullet as p

        from skills.sim.objects import textured_box_obj

        assert self.size is not None
        dims = [self.size[0], self.size[1], self.height]
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[d / 2 for d in dims],
                                     physicsClientId=ctx.client)
        if section.texture_seed is None:
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[d / 2 for d in dims],
                                      rgbaColor=list(section.colour), physicsClientId=ctx.client)
        else:
            vis = p.createVisualShape(p.GEOM_MESH, physicsClientId=ctx.client, fileName=str(
                textured_box_obj(ctx.assets, dims, section.texture_seed)))
        centre = pose.position + np.array([0.0, 0.0, self.height / 2])
        return int(p.createMultiBody(section.mass, col, vis, centre.tolist(),
                                     pose.quat.tolist(), physicsClientId=ctx.client))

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
            f"{self.name}_size_m": [round(v, 4) for v in (*(self.size or [self.radius]),
                                                              self.height)],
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
                 doc="a free upright cylinder, bowl or box to pick and place, with the placement "
                     "measures")
