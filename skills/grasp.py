"""Grasp synthesis for a lever handle: isGraspPossible(pose, handle).

The hand approaches along the door's inward normal, closes its fingers across the bar (the
finger axis perpendicular to the bar in the door plane), at a point towards the lever's tip for
torque.  A grasp is possible when both the pre-grasp and the grasp have a collision-free IK
solution (the fingers may touch the handle, nothing else may).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.geometry import rotation_about, unit
from skills.motion.service import MotionError, MotionService, arc_poses, motion_service
from skills.motion.skills import pull_path, turn_axis
from skills.motion.values import ArmPose, Grasp

PRE_GRASP_DISTANCE = 0.10
ALLOWED = frozenset({"handle"})
TILTS_DEG = (0.0, 35.0, 20.0, 50.0, -20.0)
LOOKAHEAD_TURN_DEG = 45.0   # a lever needs about this much to unlatch
LOOKAHEAD_PULL_DEG = 30.0   # and the door this much swing to count as open


def handle_grasp_candidates(handle: Any) -> list[tuple[np.ndarray, np.ndarray]]:
    """(grasp pose 4x4, approach) candidates: along the bar, both finger orientations."""
    axis, bar = unit(handle.axis), unit(handle.bar_dir)
    approach = -axis
    fingers = unit(np.cross(axis, bar))
    out = []
    for tilt in TILTS_DEG:   # the bar is round: the approach may pitch about it
        a = rotation_about(bar, np.radians(tilt)) @ approach
        for s in (handle.length - 0.035, handle.length - 0.05):
            s = float(np.clip(s, 0.03, handle.length - 0.015))
            point = np.asarray(handle.pivot, float) + bar * s
            for y0 in (fingers, -fingers):
                y = rotation_about(bar, np.radians(tilt)) @ y0
                T = np.eye(4)
                T[:3, :3] = np.column_stack([np.cross(y, a), y, a])
                T[:3, 3] = point
                out.append((T, a))
    return out


def lever_task_feasible(motion: MotionService, q_grasp: np.ndarray, handle: Any) -> bool:
    """Look ahead: from this grasp, can the arm turn the lever and swing the door?

    A grasp the arm cannot turn the handle from is no grasp for this task; the door (if the
    planning scene knows it) must also swing open from the turned pose.
    """
    try:
        turn = motion.cartesian_path(q_grasp, arc_poses(motion.kin.fk(q_grasp), handle.pivot,
                                                        turn_axis(handle),
                                                        np.radians(LOOKAHEAD_TURN_DEG)),
                                     kind="turn", allowed=ALLOWED)
        door = motion.notes.get("door")
        if door is not None:
            pull_path(motion, turn[-1], door, np.radians(LOOKAHEAD_PULL_DEG), keep_moved=False)
    except MotionError:
        return False
    return True


class IsGraspPossible(Skill):
    name = "isGraspPossible"
    description = "Find a reachable, collision-free grasp (and pre-grasp) on a perceived handle."
    params = (Param("grasp", "Grasp", "out", "the grasp, with joint solutions"),
              Param("obj", "HandleEstimate", "in", "the handle to grasp"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        handle = inputs["obj"]
        motion = motion_service(self.ctx.backend)
        q_now, _ = self.ctx.backend.robot.joint_state()
        candidates = handle_grasp_candidates(handle)
        for tried, (T, approach) in enumerate(candidates, start=1):
            T_pre = T.copy()
            T_pre[:3, 3] -= approach * PRE_GRASP_DISTANCE
            seeds = motion.ik_seeds(T, q_now, self.ctx.rng)
            for q_grasp in motion.ik_solutions(T, seeds, allowed=ALLOWED):
                q_pre = motion.solve_ik(T_pre, [q_grasp], margin=0.01)
                if q_pre is None or np.max(np.abs(q_pre - q_grasp)) > 1.0:
                    continue
                if not lever_task_feasible(motion, q_grasp, handle):
                    continue
                grasp = Grasp("handle", ArmPose(T_pre, q_pre), ArmPose(T, q_grasp), approach,
                              width=2 * float(handle.radius))
                return SkillResult.success(f"grasp {tried} of {len(candidates)}", grasp=grasp)
        tried = len(candidates)
        return SkillResult.failure(f"no reachable collision-free grasp among {tried} candidates "
                                   f"on the handle at {np.round(handle.pivot, 3).tolist()}")
