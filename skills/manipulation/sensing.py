"""Sensors of Opened(part) and Closed(part): the part's face in the depth image, compared with
its closed face (skills/perception/articulated_sense.py) -- never the hand's pose alone, never
the simulator.  They move nothing and change nothing."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.manipulation.paths import goal_q
from skills.perception.articulated_sense import PartSenseParams, sense_part


@dataclass(frozen=True)
class OpenedParams:
    """What counts as opened / closed (``skill_params: {partOpened: {...}}``...)."""

    share_of_goal: float = 0.85      # opened: at least this share of the planned opening
    closed_m: float = 0.02           # closed: a drawer within this of its closed face, m
    closed_deg: float = 3.0          # a door within this, deg


class _PartSensor(Skill):
    params = (Param("part", "PartEstimate", "in", "the part (its closed face and joint)"),)
    tuning: ClassVar[type] = OpenedParams

    def sense(self, part: Any) -> tuple[Any, str]:
        out = sense_part(self.ctx.camera.capture(), part, part.q,
                         params_for(PartSenseParams, self.ctx, "sensePart"))
        if isinstance(out, str):
            return None, out
        return out.part, ""


class PartOpened(_PartSensor):
    name = "partOpened"
    description = "Sense that the part is open: its face seen moved by most of the planned opening."
    reads = ("part_goal_m", "part_goal_deg")

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        p = params_for(OpenedParams, self.ctx, self.name)
        now, why = self.sense(inputs["part"])
        if now is None:
            return SkillResult.failure(f"the part is not seen: {why}")
        slide, swing = self.world.get("part_goal_m"), self.world.get("part_goal_deg")
        goal = None if slide is None or swing is None else goal_q(now, slide, swing)
        if goal is None or now.q < p.share_of_goal * goal:
            return SkillResult.failure(f"the part is open {now.opening_text()}, short of "
                                       f"{p.share_of_goal:.0%} of {now.opening_text(goal or 0)}")
        return SkillResult.success(f"the part is open {now.opening_text()} (seen)")


class PartClosed(_PartSensor):
    name = "partClosed"
    description = "Sense that the part is closed: its face seen back at its closed place."

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        p = params_for(OpenedParams, self.ctx, self.name)
        now, why = self.sense(inputs["part"])
        if now is None:
            return SkillResult.failure(f"the part is not seen: {why}")
        limit = p.closed_m if now.joint == "prismatic" else float(np.radians(p.closed_deg))
        if abs(now.q) > limit:
            return SkillResult.failure(f"the part is still open {now.opening_text()}")
        return SkillResult.success(f"the part is closed ({now.opening_text()} from its face)")


class SensePart(_PartSensor):
    name = "sensePart"
    description = ("Sense a part perceived before where it stands now: its opening and joint "
                   "from its face in a fresh depth frame (a motion, or a push, moved it).")
    params = (Param("part_now", "PartEstimate", "out", "the part as it stands now"),
              Param("part", "PartEstimate", "in", "the part as perceived before"))
    tuning: ClassVar[type] = PartSenseParams

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        now, why = self.sense(inputs["part"])
        if now is None:
            return SkillResult.failure(f"the part is not seen again: {why}")
        return SkillResult.success(f"the part is open {now.opening_text()} (seen)", part_now=now)
