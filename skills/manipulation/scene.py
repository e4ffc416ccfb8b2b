"""A perceived articulated part in the planning scene: the object's front (a box behind the
closed face, a prior depth), the part's face where it stands now (for a drawer also what
it has pulled out of the carcass) and its handle.  Obstacle names: ``part:body``,
``part:face`` and ``handle:part`` (the gripper may touch ``handle``-named obstacles in the
approach and retreat checks of skills/motion).  A hinged door open far enough shows the
carcass's inside: the carcass is then hollow (``carcass:side0|side1|top|bottom|back``), so
the hand may reach in for what stands there."""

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
HOLLOW_FROM = np.radians(50.0)   # rad: a hinged door open this far shows the carcass's
#   inside to the camera, and the hand may reach in (what stands there is perceived)
WALL_M = 0.03              # m, prior: the carcass's rim round an overlay door's opening
OBSTACLES = ("part:body", "part:face", "handle:part")
CUT_M = 0.002              # m: a sensed part deeper in the arm than this is not believed


def _frame(n: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Rotation with columns (into the object = -n, u, up)."""
    x = -unit(n)
    z = unit(np.cross(x, u))
    if z[2] < 0:
        z = -z
    return np.column_stack([x, np.cross(z, x), z])


def hollow(part: PartEstimate, q: float) -> bool:
    """Whether the carcass is held hollow: a hinged door open ``HOLLOW_FROM`` or more."""
    return part.joint == "revolute" and q >= HOLLOW_FROM


def carcass_boxes(part: PartEstimate) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The carcass behind a hinged door as boxes (name: centre, half sizes in the frame of
    ``_frame``): the front's rectangle round the closed leaf shrunk by ``WALL_M`` (the rim
    an overlay door covers), ``BODY_DEPTH`` deep, and a back wall.  World m."""
    n0, u0 = unit(part.normal), unit(part.u)
    R0 = _frame(n0, u0)
    front = np.asarray(part.body_point, float) - n0 * CLEARANCE
    a_c, b_c = ((part.face_now(0.0)[0] - front) @ R0[:, k] for k in (1, 2))
    wa, wb = part.width / 2 - WALL_M, part.height / 2 - WALL_M
    a_lo, a_hi = min(-part.body_half[0], a_c - part.width / 2), max(part.body_half[0],
                                                                   a_c + part.width / 2)
    b_lo, b_hi = min(-part.body_half[1], b_c - part.height / 2), max(part.body_half[1],
                                                                    b_c + part.height / 2)
    spans = {"carcass:side0": ((a_lo, a_c - wa), (b_lo, b_hi)),
             "carcass:side1": ((a_c + wa, a_hi), (b_lo, b_hi)),
             "carcass:bottom": ((a_c - wa, a_c + wa), (b_lo, b_c - wb)),
             "carcass:top": ((a_c - wa, a_c + wa), (b_c + wb, b_hi))}
    boxes = {}
    for name, ((a0, a1), (b0, b1)) in spans.items():
        centre = front + R0 @ np.array([BODY_DEPTH / 2, (a0 + a1) / 2, (b0 + b1) / 2])
        boxes[name] = (centre, np.array([BODY_DEPTH / 2, (a1 - a0) / 2, (b1 - b0) / 2]))
    back = front + R0 @ np.array([BODY_DEPTH - WALL_M / 2, (a_lo + a_hi) / 2,
                                  (b_lo + b_hi) / 2])
    boxes["carcass:back"] = (back, np.array([WALL_M / 2, (a_hi - a_lo) / 2,
                                             (b_hi - b_lo) / 2]))
    return boxes


def place_body(motion: Any, part: PartEstimate, q: float) -> None:
    """The object behind the part's front: a solid box, or hollow (``hollow``)."""
    n0, u0 = unit(part.normal), unit(part.u)
    R0 = _frame(n0, u0)
    for name in [n for n in motion.scene.obstacles if n.startswith("carcass:")]:
        motion.scene.remove(name)
    if hollow(part, q):
        motion.scene.remove("part:body")
        for name, (centre, half) in carcass_boxes(part).items():
            motion.scene.add_box(name, Pose.from_rotation(centre, R0), half)
        return
    body_centre = np.asarray(part.body_point) - n0 * (BODY_DEPTH / 2 + CLEARANCE)
    motion.scene.add_box("part:body", Pose.from_rotation(body_centre, R0),
                         np.array([BODY_DEPTH / 2, part.body_half[0], part.body_half[1]]))


def place_part(motion: Any, part: PartEstimate, q: float | None = None) -> None:
    """Put (or move) the part's obstacles to opening ``q`` (default: the estimate's)."""
    q = part.q if q is None else q
    place_body(motion, part, q)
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
    reads = ("part",)
    writes = (PART,)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx)
        part = inputs["part"]
        before = self.world.get("part")
        place_part(motion, part)
        q_now, _ = self.ctx.arm.joint_state()
        cuts = [c for c in motion.scene.collisions(np.asarray(q_now, float))
                if (c.other in OBSTACLES or c.other.startswith("carcass:"))
                and c.distance < -CUT_M]
        if cuts and before is not None:
            # the arm hides part of the leaf from the camera, or rests against it: a leaf
            # placed through the arm would leave every motion from here starting in collision
            place_part(motion, before)
            return SkillResult.failure(
                f"the part as sensed cuts {-cuts[0].distance * 1000:.0f} mm into the arm "
                f"(link {cuts[0].link} vs {cuts[0].other}): the scene keeps it where it was "
                f"({before.opening_text()})")
        forget_stale_marks(motion, float("inf"))    # a fresh look starts a new attempt
        self.world.set("part", part)
        return SkillResult.success(f"scene: {part.width:.2f} x {part.height:.2f} m face, "
                                   f"{part.handle_kind}, open {part.opening_text()}")
