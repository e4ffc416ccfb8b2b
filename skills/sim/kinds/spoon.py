"""Kind ``spoon``: a two-link spoon leaning in a bowl -- ``tip`` (the scoop, a shallow tray
whose rim really holds food, plus the neck) and ``handle`` (a flat rod the gripper holds) --
with the soft-finger grip model (skills/sim/kinds/grip.py) of the robot's pads on its handle.

Spoon frame: origin at the scoop's centre on its floor, x from the scoop toward the handle's
free end, z the scoop's normal (up when level).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from adl_exec.worlds.fields import Ident, draw, drawn
from adl_exec.worlds.kinds import EntitySection, WorldKind
from skills.sim.kinds.base import Entity
from skills.spoon_model import (
    HANDLE_RISE,
    NECK_LEN,
    SCOOP_LEN,
    SCOOP_PLATE,
    SCOOP_RIM,
    SCOOP_W,
    SCOOP_WALL,
)

FRONT_LIP = 0.3    # the scoop's front lip, a fraction of the rim: low, so food rides on
SPOON_COLOURS = [(0.15, 0.30, 0.80, 1), (0.45, 0.45, 0.50, 1), (0.10, 0.55, 0.20, 1),
                 (0.55, 0.20, 0.60, 1)]   # none food-coloured


class SpoonSection(EntitySection):
    """The spoon leaning in ``bowl``; its handle points along ``azimuth_deg`` (bowl centre ->
    handle end).  Drawn in this order: azimuth, handle length, handle radius, colour."""

    bowl: Ident
    azimuth_deg: drawn(ge=-360.0, le=360.0) = 200.0
    handle_length: drawn(ge=0.05, le=0.3) = 0.13         # m, more than the 3.5 cm neck
    handle_radius: drawn(gt=0.0, le=0.02) = 0.0055       # m


def spoon_robot(handle_length: float, handle_radius: float, rgba: tuple) -> Any:
    """The spoon's URDF model: ``tip`` (tray + neck) and ``handle`` joined by a fixed joint.
    The handle is flat (an adaptive spoon's): as wide as the rod's diameter, 0.7 as thick, so
    the finger pads meet faces (a contact patch resists the spoon pivoting)."""
    from skills.sim.urdf import Inertial, Joint, Link, Robot, Shape

    L, W, H, T, wall = SCOOP_LEN, SCOOP_W, SCOOP_RIM, SCOOP_PLATE, SCOOP_WALL
    boxes = [((L + 2 * wall, W + 2 * wall, T), (0, 0, -T / 2)),             # floor
             ((L + 2 * wall, wall, H), (0, W / 2 + wall / 2, H / 2)),       # side rims
             ((L + 2 * wall, wall, H), (0, -W / 2 - wall / 2, H / 2)),
             ((wall, W, H * FRONT_LIP), (-L / 2 - wall / 2, 0, H * FRONT_LIP / 2)),  # front lip
             ((wall, W, H), (L / 2 + wall / 2, 0, H / 2))]                  # back rim

    def rod(length: float, x0: float) -> Shape:
        return Shape("box", (length, 2 * handle_radius, 1.4 * handle_radius),
                     (x0 + length / 2, 0, HANDLE_RISE), rgba=rgba)

    tip = [Shape("box", s, xyz, rgba=rgba) for s, xyz in boxes] + [rod(NECK_LEN, L / 2 + wall)]
    handle_len = handle_length - NECK_LEN
    return Robot("spoon", [
        Link("tip", tip, Inertial(0.018, (0, 0, 0), (6e-6, 6e-6, 6e-6))),
        Link("handle", [rod(handle_len, 0.0)],
             Inertial(0.022, (handle_len / 2, 0, 0), (3e-5, 3e-5, 3e-5)))],
        [Joint("neck", "fixed", "tip", "handle", (L / 2 + wall + NECK_LEN, 0, 0))])


class Spoon(Entity):
    """``body``, ``tip_link`` (-1), ``handle_link`` (0), the drawn ``azimuth`` (rad),
    ``handle_length``/``handle_radius`` (m), ``colour`` and the ``grip`` model."""

    kind = "spoon"

    def __init__(self, section: SpoonSection, ctx: Any) -> None:
        super().__init__(section.name)
        self.client = ctx.client
        self.bowl = ctx.the(section.bowl)
        rng = ctx.rng
        self.azimuth = math.radians(draw(section.azimuth_deg, rng))
        self.handle_length = draw(section.handle_length, rng)
        self.handle_radius = draw(section.handle_radius, rng)
        self.colour = SPOON_COLOURS[int(rng.integers(len(SPOON_COLOURS)))]
        self.tip_link, self.handle_link = -1, 0
        self.body = self._place()
        robots = ctx.of_kind("robot")
        from skills.sim.kinds.grip import SoftGrip

        self.grip = SoftGrip(ctx.client, robots[0].robot, self.body, self.handle_link) \
            if robots else None

    def _place(self) -> int:
        """The scoop rests near the bowl's centre on its floor, the handle on the rim."""
        import pybullet as p

        from skills.sim.objects import rot_to_quat
        from skills.sim.urdf import load

        b = self.bowl
        d = np.array([math.cos(self.azimuth), math.sin(self.azimuth), 0.0])
        rim = b.centre + d * b.radius + [0, 0, b.height]
        scoop = b.centre - d * 0.005
        floor = b.centre[2] + 0.006
        theta = math.radians(25.0)
        for _ in range(3):
            scoop[2] = floor + (SCOOP_LEN / 2 + SCOOP_WALL) * math.sin(theta) + SCOOP_PLATE + 0.003
            theta = math.atan2(rim[2] + self.handle_radius + 0.004 - scoop[2],
                               np.linalg.norm((rim - scoop)[:2]))
        x = np.array([math.cos(self.azimuth) * math.cos(theta),
                      math.sin(self.azimuth) * math.cos(theta), math.sin(theta)])
        y = np.cross([0.0, 0.0, 1.0], x)
        y /= np.linalg.norm(y)
        R = np.column_stack([x, y, np.cross(x, y)])
        body = load(self.client, spoon_robot(self.handle_length, self.handle_radius,
                                             self.colour), scoop, rot_to_quat(R), fixed=False)
        for link in (-1, 0):
            p.changeDynamics(body, link, lateralFriction=1.0, spinningFriction=0.003,
                             rollingFriction=0.0005, physicsClientId=self.client)
        return body

    def frame(self) -> np.ndarray:
        """T_world_spoon (4x4), ground truth."""
        import pybullet as p

        pos, quat = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        T = np.eye(4)
        T[:3, :3] = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        T[:3, 3] = pos
        return T

    def handle_end(self) -> np.ndarray:
        """Where the handle's end lies as placed (for keeping distractors clear of it)."""
        d = np.array([math.cos(self.azimuth), math.sin(self.azimuth), 0.0])
        return self.bowl.centre + d * (self.bowl.radius + 0.08)

    def after_step(self, t: float) -> None:
        if self.grip is not None:
            self.grip.step()

    def touchable(self) -> frozenset[int]:
        return frozenset({self.body})     # the gripper may squeeze the spoon it holds


def build(section: SpoonSection, ctx: Any) -> Spoon:
    return Spoon(section, ctx)


KIND = WorldKind("spoon", SpoonSection, "skills.sim.kinds.spoon:build", refs={"bowl": ("bowl",)},
                 doc="a spoon leaning in a bowl, with the soft-finger grip model")
