"""detect_box: an upright box (a packet, a carton) standing on a surface, from depth alone --
the free-object perception of skills/perception/free_object.py, its clusters fitted as boxes
(skills/perception/box_fit.py)."""

from __future__ import annotations

import time
from typing import Any, ClassVar

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.perception.free_object import (
    OBJECT_SELECT,
    FreeObjectParams,
    detect_surfaces,
    detect_upright,
    select_object,
)
from skills.perception.free_object_types import BoxEstimate


class DetectBox(Skill):
    name = "detect_box"
    description = ("Detect an upright box standing on a surface in depth: its base centre, "
                   "footprint rectangle, height and the surface under it.")
    params = (Param("obj", "BoxEstimate", "out", "the box and its support"),
              Param("select", "str", "in", "which box: nearest, largest, any"))
    tuning: ClassVar[type] = FreeObjectParams

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        select = str(inputs["select"])
        if select not in OBJECT_SELECT:
            return SkillResult.failure(f"select {select!r}: expected one of {OBJECT_SELECT}")
        p = params_for(FreeObjectParams, self.ctx, "detect_free_object")
        frame = self.ctx.camera.capture()
        base = np.asarray(self.ctx.model.T_world_base[:3, 3], float)
        t0 = time.perf_counter()
        surfaces = detect_surfaces(frame, base, p)
        found, rejected = detect_upright(frame, base, surfaces, p)
        dt = round(time.perf_counter() - t0, 4)
        if not surfaces:
            return SkillResult.failure("no horizontal surface in view", detect_s=dt)
        boxes = [o for o in found if isinstance(o, BoxEstimate)]
        if not boxes:
            why = "; ".join(rejected[:3]) or "nothing stands on them"
            cyl = len(found) - len(boxes)
            return SkillResult.failure(
                f"no upright box on the {len(surfaces)} surfaces in view ({cyl} cylinders; "
                f"{why})", detect_s=dt)
        box = select_object(boxes, select, base)
        res = SkillResult.success(
            f"a {200 * box.half[0]:.1f} x {200 * box.half[1]:.1f} cm box, {box.height * 100:.1f}"
            f" cm tall at {np.round(box.base, 3).tolist()} ({len(boxes)} seen)", obj=box)
        res.info = {"detect_s": dt, "obj": box.to_log(), "seen": len(boxes)}
        return res
