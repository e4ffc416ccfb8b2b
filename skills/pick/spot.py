"""spotUnder: the spot an object stands on, as a surface to put it back on (the place check
and objectPlaced take a surface's centre as the spot).  The perceived object's base centre
on its support, the support's orientation, a footprint of the object's radius (a box's
circumscribed one)."""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from skills.perception.free_object_types import BoxEstimate, CylinderEstimate, SurfaceEstimate
from skills.pick.scene import UPRIGHT


def spot_under(obj: CylinderEstimate | BoxEstimate) -> SurfaceEstimate:
    """The SurfaceEstimate centred on ``obj``'s base (z the support's top, m), its sides
    along the support's, half sizes the object's radius (m)."""
    centre = np.array([obj.base[0], obj.base[1], obj.support.z], float)
    return SurfaceEstimate(centre=centre, u=np.asarray(obj.support.u, float),
                           half=(float(obj.radius), float(obj.radius)),
                           n_points=obj.support.n_points)


class SpotUnder(Skill):
    name = "spotUnder"
    description = "The spot the object stands on now, as a surface to put it back on."
    params = (Param("obj", UPRIGHT, "in", "the perceived object"),
              Param("surface", "SurfaceEstimate", "out", "its spot on its support"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        spot = spot_under(inputs["obj"])
        res = SkillResult.success(f"the spot {np.round(spot.centre, 3).tolist()}",
                                  surface=spot)
        res.info = {"spot": spot.to_log()}
        return res
