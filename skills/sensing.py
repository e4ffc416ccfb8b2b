"""Sensors for the door predicates, from the robot's own proprioception.

Turned(handle): the hand, still holding the handle, reached the end of the planned turn.
DoorOpen(door): the hand, still holding the handle, swung about the hinge by most of the angle.
Both read joint encoders (forward kinematics) and the gripper -- never the simulator's truth.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.geometry import unit
from adl_exec.skill import Param, Skill, SkillResult
from skills.gripper import GraspHeld

REACHED_TOLERANCE = 0.02   # m


def _swept_angle(start: np.ndarray, now: np.ndarray, point: np.ndarray, axis: np.ndarray) -> float:
    """Angle (rad) the TCP moved about the line (point, axis) between two poses."""
    a = start[:3, 3] - point
    b = now[:3, 3] - point
    a -= axis * (axis @ a)
    b -= axis * (axis @ b)
    return float(np.arctan2(axis @ np.cross(a, b), a @ b))


class _HeldMotionSensor(Skill):
    note = ""     # the world-model entry (a SweptMotion) the hand is checked against

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        held = GraspHeld(self.ctx).start({"obj": None, "gripper": "gripper"})
        if held.status.value != "success":
            return SkillResult.failure(f"the handle is no longer held: {held.reason}")
        plan = self.world.get(self.note)
        if plan is None:
            return SkillResult.failure(f"no {self.note} motion has been planned")
        now = self.ctx.arm.tcp_pose()
        swept = _swept_angle(plan.T_world_tcp_start, now, plan.point, unit(plan.axis))
        gap = float(np.linalg.norm(now[:3, 3] - plan.T_world_tcp_end[:3, 3]))
        if gap > REACHED_TOLERANCE or swept < 0.8 * plan.angle:
            return SkillResult.failure(f"hand swept {np.degrees(swept):.1f} of "
                                       f"{np.degrees(plan.angle):.1f} deg, {gap * 1000:.0f} mm "
                                       f"from the goal")
        return SkillResult.success(f"hand swept {np.degrees(swept):.1f} deg while holding")


class HandleTurned(_HeldMotionSensor):
    name = "handleTurned"
    description = "Sense that the held handle turned: the hand swept the arc, still holding."
    params = (Param("handle", "HandleEstimate", "in", "the handle"),)
    note = "turn"
    reads = ("turn",)


class DoorOpened(_HeldMotionSensor):
    name = "doorOpened"
    description = "Sense that the door swung open: the hand swept the hinge arc, still holding."
    params = (Param("door", "DoorEstimate", "in", "the door"),)
    note = "pull"
    reads = ("pull",)
