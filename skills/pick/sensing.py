"""The sensor of Placed(obj, surface): the camera sees an upright cylinder of the object's
size standing on that surface near the spot, and the hand holds nothing (finger opening and
pad forces) -- never the simulator.  It moves nothing; on success the planning scene's
object stands where it was seen."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.gripper import MIN_PAD_FORCE
from skills.motion.service import motion_service
from skills.perception.free_object import FreeObjectParams, detect_cylinders, detect_surfaces
from skills.pick.scene import add_object


@dataclass(frozen=True)
class PlacedParams:
    """What counts as placed (``skill_params: {objectPlaced: {...}}``)."""

    spot_m: float = 0.03          # the object's base this near the surface's spot
    surface_m: float = 0.015      # standing on the surface: its base this near its height
    size_m: float = 0.01          # radius and height as perceived before, within this
    above_object_m: float = 0.03  # points this far above the object's top are not its


class ObjectPlaced(Skill):
    name = "objectPlaced"
    description = ("Sense that the object stands upright on the surface near its spot and is "
                   "not in the hand.")
    params = (Param("obj", "CylinderEstimate", "in", "the object as perceived before"),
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
        found, rejected = detect_cylinders(frame, base, detect_surfaces(frame, base, fp), fp)
        spot = np.asarray(surface.centre, float)
        on = [o for o in found if abs(o.support.z - surface.z) < P.surface_m
              and abs(o.radius - obj.radius) < P.size_m and abs(o.height - obj.height) < P.size_m]
        if not on:
            why = f"; not upright cylinders: {'; '.join(rejected[:2])}" if rejected else ""
            return SkillResult.failure(f"no upright object of its size seen on the surface at "
                                       f"{surface.z:.3f} m ({len(found)} objects seen{why})")
        best = min(on, key=lambda o: float(np.linalg.norm(o.base[:2] - spot[:2])))
        off = float(np.linalg.norm(best.base[:2] - spot[:2]))
        if off > P.spot_m:
            return SkillResult.failure(f"the object stands {off * 100:.1f} cm from the spot "
                                       f"(> {P.spot_m * 100:.0f} cm)")
        add_object(motion_service(self.ctx), obj, best.base)
        res = SkillResult.success(f"the object stands on the surface {off * 1000:.0f} mm from "
                                  f"the spot (seen)")
        res.info = {"off_spot_m": round(off, 4), "seen": best.to_log()}
        return res
