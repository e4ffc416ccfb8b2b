"""Kind ``user``: the simulated person being fed -- torso, neck and head, a lips patch (a colour
the camera can see) and a mouth region in front of the lips.  The user takes the bite (eats the
pieces on the spoon inside the mouth region) once the spoon has rested there ``bite_delay_s``
with the arm still, and says "done" ``done_delay_s`` later (when ``says_done``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import Field

from adl_exec.worlds.fields import Ident, Section, draw, drawn
from adl_exec.worlds.kinds import EntitySection, WorldKind
from skills.sim.kinds.base import Entity

LIPS_COLOUR = (0.80, 0.12, 0.18, 1.0)
SKIN_COLOUR = (0.90, 0.72, 0.60, 1.0)
SHIRT_COLOUR = (0.25, 0.40, 0.55, 1.0)
STILL_RAD_S = 0.02     # the arm counts as still below this joint speed


class MouthRegion(Section):
    """The box in front of the lips where the spoon delivers the bite (m)."""

    depth: float = Field(0.06, gt=0.0, le=0.3)
    half_width: float = Field(0.03, gt=0.0, le=0.3)
    half_height: float = Field(0.025, gt=0.0, le=0.3)


class UserSection(EntitySection):
    """The seated user: head pose (drawn per seed: head_x, head_y, mouth_height, face_yaw),
    head size, mouth region and behaviour; ``spoon`` and ``food`` are what the bite takes."""

    spoon: Ident
    food: Ident
    head_x: drawn(ge=-5.0, le=5.0)                       # m, head centre
    head_y: drawn(ge=-5.0, le=5.0)
    mouth_height: drawn(gt=0.0, le=3.0)                  # m above the floor
    mouth_below_centre: float = Field(0.035, ge=0.0, le=0.2)   # m, mouth below head centre
    face_yaw_deg: drawn(ge=-360.0, le=360.0) = -90.0     # the direction the face looks
    head_radius: float = Field(0.09, gt=0.035, le=0.3)   # m; the lips sit 3.5 cm below centre
    mouth_region: MouthRegion = MouthRegion()
    bite_delay_s: float = Field(0.8, ge=0.0, le=60.0)    # s the spoon rests before the bite
    done_delay_s: float = Field(1.0, ge=0.0, le=60.0)    # s from the bite to "done"
    says_done: bool = True


class User(Entity):
    """``head_centre``, ``mouth`` (world), ``face_dir``, ``region``, ``bodies``, ``head``."""

    kind = "user"

    def __init__(self, section: UserSection, ctx: Any) -> None:
        super().__init__(section.name)
        self.client = ctx.client
        self.section = section
        self.spoon = ctx.the(section.spoon)
        self.food = ctx.the(section.food)
        robots = ctx.of_kind("robot")
        self.arm = robots[0] if robots else None
        rng = ctx.rng
        self.head_centre = np.array([draw(section.head_x, rng), draw(section.head_y, rng),
                                     draw(section.mouth_height, rng)
                                     + section.mouth_below_centre])
        self.face_yaw = math.radians(draw(section.face_yaw_deg, rng))
        self.head_radius = float(section.head_radius)
        self.region = section.mouth_region.model_dump()
        self._build()
        self.said: list[str] = []
        self._in_mouth_since: float | None = None
        self._done_at: float | None = None
        self.bites: list[int] = []       # pieces eaten per bite, in order

    def _build(self) -> None:
        import pybullet as p

        from skills.sim.urdf import Shape, static_shapes

        f = np.array([math.cos(self.face_yaw), math.sin(self.face_yaw), 0.0])
        yaw_q = [0.0, 0.0, math.sin(self.face_yaw / 2), math.cos(self.face_yaw / 2)]
        hc, hr = self.head_centre, self.head_radius
        below = 0.035
        self.mouth = hc + f * math.sqrt(hr ** 2 - below ** 2) - [0, 0, below]
        self.face_dir = f
        shapes = [Shape("sphere", (hr,), rgba=SKIN_COLOUR),
                  Shape("cylinder", (0.055, 0.12), (-0.01, 0, -hr - 0.04), rgba=SKIN_COLOUR),
                  Shape("box", (0.22, 0.40, 0.60), (-0.06, 0, -hr - 0.10 - 0.30),
                        rgba=SHIRT_COLOUR)]
        self.bodies = static_shapes(self.client, shapes, hc.tolist(), yaw_q)
        self.head = self.bodies[0]
        # lips: a thin visual-only box on the skull's surface (what a face tracker would find)
        lips = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.004, 0.022, 0.008],
                                   rgbaColor=list(LIPS_COLOUR), physicsClientId=self.client)
        p.createMultiBody(0, -1, lips, (self.mouth + f * 0.001).tolist(), yaw_q,
                          physicsClientId=self.client)
        self.torso_top = hc[2] - hr - 0.10

    def in_mouth(self, pts: np.ndarray) -> np.ndarray:
        """Mask of points inside the mouth region."""
        f = self.face_dir
        side = np.cross([0.0, 0.0, 1.0], f)
        rel = pts - self.mouth
        reg = self.region
        along, lat, up = rel @ f, rel @ side, rel[:, 2]
        return ((along > -0.01) & (along < reg["depth"]) & (np.abs(lat) < reg["half_width"])
                & (np.abs(up) < reg["half_height"]))

    def after_step(self, t: float) -> None:
        """Take the bite from a spoon held still in the mouth region; say "done" after."""
        from skills.sim.feeding import on_spoon

        speed = self.arm.arm_speed() if self.arm is not None else 0.0
        scoop_in = bool(self.in_mouth(self.spoon.frame()[:3, 3][None])[0])
        if scoop_in and speed < STILL_RAD_S:
            if self._in_mouth_since is None:
                self._in_mouth_since = t
            elif t - self._in_mouth_since >= self.section.bite_delay_s:
                pts = self.food.positions()
                bite = on_spoon(self.spoon, self.food, pts) & self.in_mouth(pts)
                ids = [b for b, m in zip(self.food.bodies, bite, strict=True) if m]
                self.food.eat(ids)
                self.bites.append(len(ids))
                self._in_mouth_since = float("inf")     # one bite per visit of the mouth
                if self._done_at is None:
                    self._done_at = t + self.section.done_delay_s
        else:
            self._in_mouth_since = None
        if self._done_at is not None and t >= self._done_at:
            self._done_at = None
            if self.section.says_done:
                self.said.append("done")

    def user_commands(self) -> list[str]:
        out, self.said = self.said, []
        return out


def build(section: UserSection, ctx: Any) -> User:
    return User(section, ctx)


KIND = WorldKind("user", UserSection, "skills.sim.kinds.user:build",
                 refs={"spoon": ("spoon",), "food": ("food",)},
                 doc="the simulated person: head, mouth, bite/done timing, says done")
