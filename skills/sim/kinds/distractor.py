"""Kind ``distractor``: a pen or a marker lying on the table near the bowl, clear of the bowl,
of the spoon's handle and of the distractors before it (placement drawn per seed)."""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from adl_exec.worlds.fields import Ident, draw, drawn
from adl_exec.worlds.kinds import EntitySection, WorldKind
from skills.sim.kinds.base import Entity

TRIES = 200


class DistractorSection(EntitySection):
    """A pen (5 mm radius) or a marker (9 mm, with a cap) beside ``bowl`` on ``table``."""

    rod: Literal["pen", "marker"] = "pen"
    length: drawn(gt=0.0, le=0.5) = 0.14                 # m
    table: Ident
    bowl: Ident
    spoon: Ident


class Distractor(Entity):
    """``centre`` (on the table), ``axis``, ``length``, ``rod``, ``colour``, ``bodies``."""

    kind = "distractor"

    def __init__(self, section: DistractorSection, ctx: Any) -> None:
        from skills.sim.objects import ROD_COLOURS, add_rod

        super().__init__(section.name)
        rng = ctx.rng
        self.rod = section.rod
        self.length = draw(section.length, rng)
        others = [d.centre for d in ctx.of_kind("distractor")]
        self.centre, self.axis = self._place(ctx.the(section.table), ctx.the(section.bowl),
                                             ctx.the(section.spoon), others, rng)
        self.colour = ROD_COLOURS[int(rng.integers(len(ROD_COLOURS)))]
        if self.rod == "marker":
            r = 0.009
            made = add_rod(ctx.client, self.centre + [0, 0, r + 0.0005], self.axis, self.length,
                           r, self.colour, cap=(0.045, r + 0.0006))
        else:
            r = 0.005
            made = add_rod(ctx.client, self.centre + [0, 0, r], self.axis, self.length, r,
                           self.colour)
        self.radius = r
        self.bodies = made["bodies"]

    def _place(self, table: Any, bowl: Any, spoon: Any, others: list[np.ndarray],
               rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        c, length = bowl.centre, self.length
        handle_end = spoon.handle_end()
        half = np.array(table.size) / 2 - 0.06
        for _ in range(TRIES):
            ang = float(rng.uniform(-math.pi, math.pi))
            dist = bowl.radius + 0.04 + length / 2 + float(rng.uniform(0.0, 0.10))
            centre = c + dist * np.array([math.cos(ang), math.sin(ang), 0.0])
            yaw = float(rng.uniform(0, math.pi))
            ax = np.array([math.cos(yaw), math.sin(yaw), 0.0])
            ends = [centre + ax * length / 2, centre - ax * length / 2, centre]
            if min(np.linalg.norm((e - handle_end)[:2]) for e in ends) < 0.09:
                continue
            if any(np.linalg.norm((centre - q)[:2]) < 0.10 for q in others):
                continue
            if np.any(np.abs(centre[:2] - table.centre) > half):
                continue
            if min(np.linalg.norm((e - c)[:2]) for e in ends) < bowl.radius + 0.025:
                continue
            break
        return centre, ax


def build(section: DistractorSection, ctx: Any) -> Distractor:
    return Distractor(section, ctx)


KIND = WorldKind("distractor", DistractorSection, "skills.sim.kinds.distractor:build",
                 refs={"table": ("table",), "bowl": ("bowl",), "spoon": ("spoon",)},
                 doc="a pen or marker on the table near a bowl")
