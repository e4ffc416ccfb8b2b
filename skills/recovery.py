"""Small skills that recovery branches are written with: where am I, forget allowed contacts,
and abort with a report.

Recovery itself is authored in the task's YAML (retry, fallback, cleanup); these skills only
give it the pieces a tree cannot express: the arm's measured pose as a value to plan from, the
allowed-collision set put back to "nothing", and a failure that says why the task gave up.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult


class CurrentPose(Skill):
    name = "currentPose"
    description = "Bind the arm's measured joint configuration (encoders), to plan from it."
    params = (Param("pose", "JointConfig", "out", "the arm's configuration now"),)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        q, _ = self.ctx.arm.joint_state()
        return SkillResult.success(pose=q.copy())


class ClearAllowedContacts(Skill):
    name = "clearAllowedContacts"
    description = "Reset the allowed-collision set: no contact is allowed until a motion says so."
    params = ()

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        self.ctx.arm.allow_contacts(frozenset())
        return SkillResult.success("allowed contacts cleared")


class Abort(Skill):
    name = "abort"
    description = "Give up the task with a report: always fails, with the message as reason."
    params = (Param("message", "str", "in", "why the task is abandoned"),)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        return SkillResult.failure(f"aborted: {inputs['message']}")


class ArmAt(Skill):
    name = "armAt"
    description = "Sense whether the arm is at a joint configuration (encoders, within 0.05 rad)."
    params = (Param("pose", "JointConfig", "in", "the configuration to compare with"),)
    tolerance = 0.05

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        q, _ = self.ctx.arm.joint_state()
        gap = float(np.max(np.abs(q - np.asarray(inputs["pose"], float))))
        if gap > self.tolerance:
            return SkillResult.failure(f"the arm is {gap:.3f} rad from it")
        return SkillResult.success(f"within {gap:.3f} rad")
