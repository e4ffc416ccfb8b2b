"""Kind ``food``: ``count`` free rigid spheres poured into a container (a bowl): they touch
the spoon only through contacts, nothing attaches them.  Eaten pieces leave the world."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import Field

from adl_exec.worlds.fields import Ident, vector
from adl_exec.worlds.kinds import EntitySection, WorldKind
from skills.sim.kinds.base import Entity

FOOD_SPREAD = 0.6  # of the rim radius: the food is dropped in a column this wide, a mound
FOOD_PITCH = 2.05  # piece radii between drop points
MAX_FOOD = 1000    # pieces: each is a rigid body stepped by the simulator


class FoodSection(EntitySection):
    """The food: ``count`` pieces of ``radius`` and ``mass`` poured into ``container``."""

    container: Ident
    count: int = Field(90, ge=0, le=MAX_FOOD)
    radius: float = Field(0.006, ge=0.003, le=0.02)      # m
    mass: float = Field(0.0015, gt=0.0, le=0.1)          # kg per piece
    colour: vector(4, ge=0.0, le=1.0) = [0.95, 0.62, 0.12, 1.0]   # distinct from bowl, spoon


class Food(Entity):
    """``bodies`` (ids), ``eaten`` (ids), ``radius``; positions from the simulator."""

    kind = "food"

    def __init__(self, section: FoodSection, ctx: Any) -> None:
        super().__init__(section.name)
        self.client = ctx.client
        self.container = ctx.the(section.container)
        self.radius = float(section.radius)
        self.count = int(section.count)
        widest = FOOD_SPREAD * self.container.radius / (1.0 + FOOD_PITCH)
        if self.count and self.radius > widest:
            raise ValueError(f"food radius {self.radius} m: at most {widest:.4f} m fits a "
                             f"layer in {section.container} (radius {self.container.radius} m)")
        self.eaten: set[int] = set()
        self.bodies = self._pour(section)

    def _pour(self, section: FoodSection) -> list[int]:
        import pybullet as p

        c, r, box = self.client, self.radius, self.container
        col = p.createCollisionShape(p.GEOM_SPHERE, radius=r, physicsClientId=c)
        vis = p.createVisualShape(p.GEOM_SPHERE, radius=r, rgbaColor=list(section.colour),
                                  physicsClientId=c)
        rng = np.random.default_rng(int(self.count * 1000 + box.radius * 1e5))
        bodies: list[int] = []
        step = FOOD_PITCH * r
        layer = 0
        while len(bodies) < self.count:
            # a low mound: wider than the floor (a mound as high as the rim lifts the spoon
            # out of the bowl), narrower than the bowl at its height (deep in the middle)
            z = box.centre[2] + box.height + r + layer * step + 0.01   # poured over
            inner = box.radius * FOOD_SPREAD - r
            n_side = max(1, int(2 * inner / step))
            for i in range(n_side):
                for j in range(n_side):
                    if len(bodies) >= self.count:
                        break
                    x = -inner + (i + 0.5) * step + rng.uniform(-1e-3, 1e-3)
                    y = -inner + (j + 0.5) * step + rng.uniform(-1e-3, 1e-3)
                    if math.hypot(x, y) > inner:
                        continue
                    pos = box.centre + [x, y, 0.0]
                    pos[2] = z
                    b = p.createMultiBody(section.mass, col, vis, pos.tolist(),
                                          physicsClientId=c)
                    p.changeDynamics(b, -1, lateralFriction=0.7, rollingFriction=0.0008,
                                     spinningFriction=0.0008, restitution=0.0,
                                     linearDamping=0.2, angularDamping=0.4, physicsClientId=c)
                    bodies.append(b)
            layer += 1
        return bodies

    def positions(self) -> np.ndarray:
        import pybullet as p

        return np.array([p.getBasePositionAndOrientation(b, physicsClientId=self.client)[0]
                         for b in self.bodies], dtype=float).reshape(-1, 3)

    def eat(self, ids: list[int]) -> None:
        """The user ate these pieces: out of the world (far away, massless)."""
        import pybullet as p

        for b in ids:
            self.eaten.add(b)
            p.resetBasePositionAndOrientation(b, [5.0 + 0.05 * len(self.eaten), 5.0, 0.05],
                                              [0, 0, 0, 1], physicsClientId=self.client)
            p.changeDynamics(b, -1, mass=0.0, physicsClientId=self.client)

    def not_eaten(self) -> np.ndarray:
        return np.array([b not in self.eaten for b in self.bodies], dtype=bool)


def build(section: FoodSection, ctx: Any) -> Food:
    return Food(section, ctx)


def fits_the_container(food: FoodSection, earlier: dict) -> list:
    """One layer of food fits the smallest container drawn."""
    from adl_exec.worlds.fields import Problem, low

    box = earlier.get(food.container)
    if box is None or not food.count:
        return []
    widest = FOOD_SPREAD * low(box.radius) / (1.0 + FOOD_PITCH)
    if food.radius > widest:
        return [Problem(("radius",), f"food radius {food.radius:g} m", f"at most {widest:.4f} m, "
                        "so a layer of food fits the smallest bowl drawn")]
    return []


KIND = WorldKind("food", FoodSection, "skills.sim.kinds.food:build",
                 refs={"container": ("bowl",)}, doc="food particles poured into a container",
                 relate=fits_the_container)
