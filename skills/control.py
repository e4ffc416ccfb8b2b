"""Tree-flow skills that touch no hardware.

``fail`` is py_trees' ``Failure`` behaviour with a reason: a recovery branch that put things
back ("the spoon came up empty; it is back in the food") ends with it, so the retry around
the branch tries the whole step again instead of carrying on as if it had succeeded.
"""

from __future__ import annotations

from typing import Any

from adl_exec.skill import Param, Skill, SkillResult


class Fail(Skill):
    name = "fail"
    description = "Always fails, with the given reason (ends a recovery branch: try again)."
    params = (Param("reason", "str", "in", "why this branch does not count as done"),)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        return SkillResult.failure(str(inputs["reason"]).strip() or "failed on purpose")
