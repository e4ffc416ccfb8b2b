"""Kind ``bowl``: a static bowl standing on a table (feeding world).  The visual is a smooth
mesh; the collision a ring of thin convex boxes following its wall profile (a concave mesh
costs ~10 ms per step with a bowl of food; the boxes ~1 ms)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from adl_exec.worlds.fields import Ident, draw, drawn
from adl_exec.worlds.kinds import EntitySection, WorldKind
from skills.sim.kinds.base import Entity

WALL = 0.006     # m
N_SEGMENTS = 24


def bowl_shapes(ctx: Any, R: float, H: float, colour: tuple[float, ...]) -> list:
    """The bowl's shapes in its base frame (z up from its foot): the smooth mesh as the visual,
    a foot disc and a ring of thin boxes along the wall's profile as the collision."""
    import pybullet as p

    from skills.sim.objects import bowl_mesh, write_obj
    from skills.sim.urdf import Shape

    verts, faces = bowl_mesh(R, H, thickness=WALL)
    mesh = write_obj(ctx.assets.file(f"pbowl_{R:.3f}_{H:.3f}.obj"), verts, faces)
    t = np.linspace(0.0, 1.0, 5)
    prof = np.column_stack([R * (0.45 + 0.55 * np.sin(t * math.pi / 2)), H * t])
    shapes = [Shape("box", (1e-3, 1e-3, 1e-3), rgba=colour, collide=False, mesh=str(mesh)),
              Shape("cylinder", (0.45 * R, WALL), (0, 0, WALL / 2), visual=False)]
    for k in range(N_SEGMENTS):
        a = 2 * math.pi * k / N_SEGMENTS
        for (r0, z0), (r1, z1) in zip(prof[:-1], prof[1:], strict=True):
            seg = math.hypot(r1 - r0, z1 - z0)
            slope = math.atan2(z1 - z0, r1 - r0)          # wall angle from the horizontal
            rm, zm = (r0 + r1) / 2, (z0 + z1) / 2
            width = 2 * math.pi * max(r0, r1) / N_SEGMENTS * 1.08
            # box: local x along the profile, y tangential, z through the wall
            rc, zc = rm - math.sin(slope) * WALL / 2, zm + math.cos(slope) * WALL / 2
            rpy = p.getEulerFromQuaternion(p.getQuaternionFromEuler([0.0, -slope, a]))
            shapes.append(Shape("box", (seg + 0.002, width, WALL),
                                (rc * math.cos(a), rc * math.sin(a), zc),
                                (rpy[0], rpy[1], rpy[2]), visual=False))
    return shapes


class BowlSection(EntitySection):
    """The bowl's base centre on the table and its size (drawn per seed, in this order)."""

    table: Ident
    x: drawn(ge=-5.0, le=5.0)
    y: drawn(ge=-5.0, le=5.0)
    radius: drawn(ge=0.03, le=0.2) = 0.075               # m, rim radius
    height: drawn(ge=0.015, le=0.2) = 0.05               # m (the wall is 6 mm thick)


class Bowl(Entity):
    """``centre`` (base centre, world), ``radius``, ``height``, ``body``, ``colour``."""

    kind = "bowl"

    def __init__(self, section: BowlSection, ctx: Any) -> None:
        from skills.sim.objects import BOWL_COLOURS

        super().__init__(section.name)
        table = ctx.the(section.table)
        rng = ctx.rng
        self.centre = np.array([draw(section.x, rng), draw(section.y, rng), table.top_z])
        self.radius = draw(section.radius, rng)
        self.height = draw(section.height, rng)
        self.colour = BOWL_COLOURS[int(rng.integers(len(BOWL_COLOURS)))]
        self.body = self._build(ctx)

    def _build(self, ctx: Any) -> int:
        import pybullet as p

        from skills.sim.urdf import Inertial, Link, Robot, load

        shapes = bowl_shapes(ctx, self.radius, self.height, tuple(self.colour))
        robot = Robot("bowl", [Link("bowl", shapes, Inertial(0.0, (0, 0, 0), (0, 0, 0)))])
        body = load(ctx.client, robot, self.centre.tolist())
        p.changeDynamics(body, -1, lateralFriction=0.5, physicsClientId=ctx.client)
        return body

    def contains(self, pts: np.ndarray) -> np.ndarray:
        """Mask of points inside the bowl (within the rim's circle, up to 1 cm above it)."""
        d = np.linalg.norm((pts - self.centre)[:, :2], axis=1)
        return (d < self.radius) & (pts[:, 2] > self.centre[2]) & (
            pts[:, 2] < self.centre[2] + self.height + 0.01)


def build(section: BowlSection, ctx: Any) -> Bowl:
    return Bowl(section, ctx)


def on_the_table(bowl: BowlSection, earlier: dict) -> list:
    """The bowl stands on its table for every draw of its position and radius."""
    from adl_exec.worlds.fields import Problem, high, low

    table = earlier.get(bowl.table)
    if table is None:
        return []
    found = []
    rim = high(bowl.radius)
    for axis, i, value in (("x", 0, bowl.x), ("y", 1, bowl.y)):
        lo_edge = table.centre[i] - table.size[i] / 2
        hi_edge = table.centre[i] + table.size[i] / 2
        if low(value) - rim < lo_edge or high(value) + rim > hi_edge:
            found.append(Problem((axis,), f"bowl {axis} from {low(value):g} to {high(value):g} m "
                                 f"with a rim of {rim:g} m", f"a bowl on the table top "
                                 f"({lo_edge:g} to {hi_edge:g} m along {axis}), for every draw"))
    return found


KIND = WorldKind("bowl", BowlSection, "skills.sim.kinds.bowl:build", refs={"table": ("table",)},
                 doc="a static bowl on a table", relate=on_the_table)
