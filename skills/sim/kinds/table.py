"""Kind ``table``: a table top on four legs (the feeding world's; static)."""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import Field

from adl_exec.worlds.fields import vector
from adl_exec.worlds.kinds import EntitySection, WorldKind
from skills.sim.kinds.base import Entity


class TableSection(EntitySection):
    """A 3 cm top on four legs set 5 cm in from the edges."""

    centre: vector(2) = [0.65, 0.0]                      # m, x y
    size: vector(2, gt=0.15, le=5.0) = [0.8, 1.2]        # m
    height: float = Field(0.72, gt=0.05, le=2.0)         # m, the top's surface


class Table(Entity):
    kind = "table"

    def __init__(self, section: TableSection, ctx: Any) -> None:
        from skills.sim.objects import add_table

        super().__init__(section.name)
        self.centre = np.array(section.centre, float)
        self.size = (float(section.size[0]), float(section.size[1]))
        self.top_z = float(section.height)
        self.bodies = add_table(ctx.client, self.centre, self.size, self.top_z)["bodies"]


def build(section: TableSection, ctx: Any) -> Table:
    return Table(section, ctx)


KIND = WorldKind("table", TableSection, "skills.sim.kinds.table:build", doc="a table")
