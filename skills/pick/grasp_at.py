"""isPickPossibleAt: isPickPossible with the grasp's height given -- a share of the object's
height (0 its base, 1 its top), e.g. transferred from a demonstration
(skills/affordance/pick.py) -- instead of the tuning's ``grasp_height``."""

from __future__ import annotations

from typing import Any

from adl_exec.skill import Param, SkillResult
from skills.pick.grasp import IsPickPossible


class IsPickPossibleAt(IsPickPossible):
    name = "isPickPossibleAt"
    description = ("Plan a side grasp of an upright object at a given share of its height "
                   "and the whole pick: free motion to the pre-grasp, approach, lift.")
    params = (*IsPickPossible.params,  # type: ignore[assignment]  # one more input
              Param("height", "float", "in", "the grasp's share of the object's height, 0-1"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        share = float(inputs["height"])
        if not 0.0 <= share <= 1.0:
            return SkillResult.failure(f"a grasp at {share:.3f} of the object's height: "
                                       f"expected a share from 0 to 1")
        return super().start(inputs)
