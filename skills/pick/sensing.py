"""The sensor of Placed(obj, surface): the camera sees an upright object of the object's
shape and size (a cylinder, a box) standing on that surface near the spot, and the hand holds
nothing (finger opening and pad forces) -- never the simulator.  It moves nothing; on success
the planning scene's object stands where it was seen."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.gripper import MIN_PAD_FORCE
from skills.motion.service import motion_service
from skills.perception.free_object import FreeObjectParams, detect_surfaces, detect_upright
from skills.perception.free_object_types import BoxEstimate
from skills.pick.scene import UPRIGHT, add_object, object_frame


def sizes(o: Any) -> np.ndarray:
    """What two sightings of one object share (m): a cylinder's radius and height, a box's
    half sides (longer first) and height."""
    if isinstance(o, BoxEstimate):
        return np.array([o.half[0], o.half[1], o.height])
    return np.array([o.radius, o.height])


@dataclass(frozen=True)
class PlacedParams:
    """What counts as placed (``skill_params: {objectPlaced: {...}}``)."""

    spot_m: float = 0.03          # the object's base this near the surface's spot
    surface_m: float = 0.015      # standing on the surface: its base this near its height
    size_m: float = 0.01          # radius (half sides) and height as perceived before, within
    above_object_m: float = 0.03  # points this far above the object's top are not its


class ObjectPlaced(Skill):
    name = "objectPlaced"
    description = ("Sense that the object stands upright on the surface near its spot and is "
                   "not in the hand.")
    params = (Param("obj", UPRIGHT, "in", "the object as perceived before"),
              Param("surface", "SurfaceEstimate", "in", "where it should stand"))
    tuning: ClassVar[type] = PlacedParams

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        P = params_for(PlacedParams, self.ctx, self.name)
        obj, surface = inputs["obj"], inputs["surface"]
        left, right = self.ctx.gripper.pad_forces()
        if max(left, right) >= MIN_PAD_FORCE:
            return SkillResult.failure(f"the hand still feels the object (pads {left:.1f} N / "
                                       f"{right:.1f} N)")
        fp = params_for(FreeObjectParams, self.ctx, "detect_free_object")
        # nothing higher than the object stands on it: the hand that let go of a rim from
        # above still hovers there, and with it in the cluster no cylinder fits
        fp = replace(fp, above=(fp.above[0], min(fp.above[1], obj.height + P.above_object_m)))
        frame = self.ctx.camera.capture()
        base = np.asarray(self.ctx.model.T_world_base[:3, 3], float)
        found, rejected = detect_upright(frame, base, detect_surfaces(frame, base, fp), fp)
        spot = np.asarray(surface.centre, float)
        on = [o for o in found if abs(o.support.z - surface.z) < P.surface_m
              and type(o) is type(obj) and np.all(np.abs(sizes(o) - sizes(obj)) < P.size_m)]
        if not on:
            why = f"; not upright objects: {'; '.join(rejected[:2])}" if rejected else ""
            return SkillResult.failure(f"no upright object of its size seen on the surface at "
                                       f"{surface.z:.3f} m ({len(found)} objects seen{why})")
        best = min(on, key=lambda o: float(np.linalg.norm(o.base[:2] - spot[:2])))
        off = float(np.linalg.norm(best.base[:2] - spot[:2]))
        if off > P.spot_m:
            return SkillResult.failure(f"the object stands {off * 100:.1f} cm from the spot "
                                       f"(> {P.spot_m * 100:.0f} cm)")
        add_object(motion_service(self.ctx), best, T_world_obj=object_frame(best))
        res = SkillResult.success(f"the object stands on the surface {off * 1000:.0f} mm from "
                                  f"the spot (seen)")
        res.info = {"off_spot_m": round(off, 4), "seen": best.to_log()}
        return res
