"""detect_box: an upright box (a packet, a carton) standing on a surface, from depth alone --
the free-object perception of skills/perception/free_object.py, its clusters fitted as boxes
(skills/perception/box_fit.py)."""

from __future__ import annotations

from typing import Any

from adl_exec.skill import Param, SkillResult
from skills.perception.free_object import _FreeObjectSkill


class DetectBox(_FreeObjectSkill):
    name = "detect_box"
    description = ("Detect an upright box standing on a surface in depth: its base centre, "
                   "footprint rectangle, height and the surface under it.")
    params = (Param("obj", "BoxEstimate", "out", "the box and its support"),
              Param("select", "str", "in", "which box: nearest, largest, any"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        return self.detect(str(inputs["select"]), boxes=True)
