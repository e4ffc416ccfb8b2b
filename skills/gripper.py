"""The parallel gripper: open, close, and graspHeld -- a grasp is verified, never assumed.

graspHeld uses what a real gripper reports: the finger opening (encoders) and the pad forces
(tactile).  Fingers closed on nothing, or open with no force, do not count as holding.
"""

from __future__ import annotations

from typing import Any

from adl_exec.skill import Param, Skill, SkillResult

MIN_HELD_WIDTH = 0.004     # m: closer than this the fingers met each other
MIN_PAD_FORCE = 1.0        # N on each finger
GRIPPER_TIMEOUT = 2.0      # s of sim time


class _GripperMotion(Skill):
    long_running = True
    target: float | None = 0.0   # m; None = fully open
    force = 40.0

    def _target(self) -> float:
        """Opening to command, m (``None`` in a subclass: fully open)."""
        return self.ctx.gripper.max_width if self.target is None else float(self.target)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        gripper = self.ctx.gripper
        self.goal = self._target()
        gripper.command(self.goal, self.force)
        self.t0 = self.ctx.time
        self.last_width = gripper.width()
        self.still_since = self.t0
        return SkillResult.running()

    def tick(self) -> SkillResult:
        width, now = self.ctx.gripper.width(), self.ctx.time
        if abs(width - self.last_width) > 2e-4:
            self.still_since = now
        self.last_width = width
        if abs(width - self.goal) < 0.002 or now - self.still_since > 0.25:
            return SkillResult.success(f"gripper at {width * 1000:.1f} mm", width=width)
        if now - self.t0 > GRIPPER_TIMEOUT:
            return SkillResult.failure(f"gripper stuck at {width * 1000:.1f} mm")
        return SkillResult.running()


class OpenGripper(_GripperMotion):
    name = "openGripper"
    description = "Open the parallel gripper fully."
    params = (Param("gripper", "Symbol", "in", "the gripper"),)
    target = None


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
        width = self.ctx.gripper.width()
        left, right = self.ctx.gripper.pad_forces()
        if width < MIN_HELD_WIDTH:
            return SkillResult.failure(f"fingers closed on nothing (width {width * 1000:.1f} mm)")
        if min(left, right) < MIN_PAD_FORCE:
            return SkillResult.failure(f"no grip force on the pads (left {left:.1f} N, right "
                                       f"{right:.1f} N, width {width * 1000:.1f} mm)")
        return SkillResult.success(f"holding: width {width * 1000:.1f} mm, pads {left:.0f} N / "
                                   f"{right:.0f} N")
