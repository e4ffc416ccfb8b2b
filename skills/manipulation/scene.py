"""A perceived articulated part in the planning scene: the object's front (a box behind the
closed face, a prior depth), the part's face where it stands now (for a drawer also what
it has pulled out of the carcass) and its handle.  Obstacle names: ``part:body``,
``part:face`` and ``handle:part`` (the gripper may touch ``handle``-named obstacles in the
approach and retreat checks of skills/motion)."""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.geometry import Pose, unit
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.worldmodel import Entry
from skills.motion.contact_marks import forget_stale_marks
from skills.motion.service import motion_service
from skills.perception.articulated_types import PartEstimate

BODY_DEPTH = 0.30          # m, prior: how deep the object behind its front is
FACE_THICKNESS = 0.02      # m, prior: a drawer front or a door leaf
CLEARANCE = 0.004          # m the boxes keep off the perceived faces (perception noise)
PART = Entry("part", "PartEstimate", "the articulated part where the planning scene has it")
OBSTACLES = ("part:body", "part:face", "handle:part")


def _frame(n: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Rotation with columns (into the object = -n, u, up)."""
    x = -unit(n)
    z = unit(np.cross(x, u))
    if z[2] < 0:
        z = -z
    return np.column_stack([x, np.cross(z, x), z])


def place_part(motion: Any, part: PartEstimate, q: float | None = None) -> None:
    """Put (or move) the part's obstacles to opening ``q`` (default: the estimate's)."""
    q = part.q if q is None else q
    n0, u0 = unit(part.normal), unit(part.u)
    R0 = _frame(n0, u0)
    body_centre = np.asarray(part.body_point) - n0 * (BODY_DEPTH / 2 + CLEARANCE)
    motion.scene.add_box("part:body", Pose.from_rotation(body_centre, R0),
                         np.array([BODY_DEPTH / 2, part.body_half[0], part.body_half[1]]))
    c, n, u = part.face_now(q)
    thick = FACE_THICKNESS + (max(q, 0.0) if part.joint == "prismatic" else 0.0)
    centre = c - unit(n) * (thick / 2 + CLEARANCE)
    motion.scene.add_box("part:face", Pose.from_rotation(centre, _frame(n, u)),
                         np.array([thick / 2, part.width / 2 - 0.005, part.height / 2 - 0.005]))
    hc, d, hn = part.handle_now(q)
    if part.handle_kind == "knob":
        motion.scene.add_sphere("handle:part", hc, part.handle_radius + 0.002)
    else:
        x = unit(np.cross(d, hn))
        R = np.column_stack([x, np.cross(d, x), unit(d)])
        motion.scene.add_cylinder("handle:part", Pose.from_rotation(hc, R),
                                  part.handle_radius + 0.002, part.handle_length)


class UpdatePartScene(Skill):
    name = "updatePartScene"
    description = "Put the perceived articulated part (front, face, handle) in the planning scene."
    params = (Param("part", "PartEstimate", "in", "the perceived part"),)
    writes = (PART,)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx)
        part = inputs["part"]
        place_part(motion, part)
        forget_stale_marks(motion, float("inf"))    # a fresh look starts a new attempt
        self.world.set("part", part)
        return SkillResult.success(f"scene: {part.width:.2f} x {part.height:.2f} m face, "
                                   f"{part.handle_kind}, open {part.opening_text()}")
