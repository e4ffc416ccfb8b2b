"""The parallel gripper: open, close, and graspHeld -- a grasp is verified, never assumed.

graspHeld uses what a real gripper reports: the finger opening (encoders) and the pad forces
(tactile).  Fingers closed on nothing, or open with no force, do not count as holding.
"""

from __future__ import annotations

from typing import Any

from adl_exec.skill import Param, Skill, SkillResult
from skills.sim.robot import GRIPPER_MAX_WIDTH

MIN_HELD_WIDTH = 0.004     # m: closer than this the fingers met each other
MIN_PAD_FORCE = 1.0        # N on each finger
GRIPPER_TIMEOUT = 2.0      # s of sim time


class _GripperMotion(Skill):
    long_running = True
    target = 0.0
    force = 40.0

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        robot = self.ctx.backend.robot
        robot.command_gripper(self.target, self.force)
        self.t0 = self.ctx.backend.time
        self.last_width = robot.gripper_width()
        self.still_since = self.t0
        return SkillResult.running()

    def tick(self) -> SkillResult:
        backend = self.ctx.backend
        width = backend.robot.gripper_width()
        if abs(width - self.last_width) > 2e-4:
            self.still_since = backend.time
        self.last_width = width
        if abs(width - self.target) < 0.002 or backend.time - self.still_since > 0.25:
            return SkillResult.success(f"gripper at {width * 1000:.1f} mm", width=width)
        if backend.time - self.t0 > GRIPPER_TIMEOUT:
            return SkillResult.failure(f"gripper stuck at {width * 1000:.1f} mm")
        return SkillResult.running()


class OpenGripper(_GripperMotion):
    name = "openGripper"
    description = "Open the parallel gripper fully."
    params = (Param("gripper", "Symbol", "in", "the gripper"),)
    target = GRIPPER_MAX_WIDTH


class CloseGripper(_GripperMotion):
    name = "closeGripper"
    description = "Close the gripper until the fingers stop (on an object or on each other)."
    params = (Param("gripper", "Symbol", "in", "the gripper"),)
    target = 0.0
    force = 60.0


class GraspHeld(Skill):
    name = "graspHeld"
    description = "Sense whether the gripper holds something: finger opening and pad forces."
    params = (Param("obj", "Any", "in", "the object that should be held"),
              Param("gripper", "Symbol", "in", "the gripper"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        robot = self.ctx.backend.robot
        width = robot.gripper_width()
        left, right = robot.finger_forces()
        if width < MIN_HELD_WIDTH:
            return SkillResult.failure(f"fingers closed on nothing (width {width * 1000:.1f} mm)")
        if min(left, right) < MIN_PAD_FORCE:
            return SkillResult.failure(f"no grip force on the pads (left {left:.1f} N, right "
                                       f"{right:.1f} N, width {width * 1000:.1f} mm)")
        return SkillResult.success(f"holding: width {width * 1000:.1f} mm, pads {left:.0f} N / "
                                   f"{right:.0f} N")
