"""isPickPossibleAt: isPickPossible with the grasp's height given -- a share of the object's
height (0 its base, 1 its top), e.g. transferred from a demonstration
(skills/affordance/pick.py) -- instead of the tuning's ``grasp_height``.  isRimPickPossibleAt:
the same for a rim pinch, with where round the rim to pinch first (``azimuth``)."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from adl_exec.skill import Param, SkillResult, Status
from skills.pick.grasp import IsPickPossible, PickParams, rim_candidates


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


class IsRimPickPossibleAt(IsPickPossibleAt):
    """The pinch at ``azimuth`` alone first (its tilts and finger directions); only when no
    posture there reaches, approaches and lifts, every turn of the tuning's round it -- so
    the given pinch is the one taken whenever the arm can take it (the postures of one
    search are ranked by joint cost, which would otherwise decide)."""

    name = "isRimPickPossibleAt"
    description = ("Plan a pinch of an open container's rim at a given depth and azimuth -- "
                   "or, failing that, round the rim from there -- and the whole pick.")
    params = (*IsPickPossibleAt.params,  # type: ignore[assignment]  # one more input
              Param("azimuth", "float", "in",
                    "rad, world: the direction from the axis to the pinch"))
    _turns_deg: tuple[float, ...] | None = None

    def candidates(self, obj: Any, base: np.ndarray, p: PickParams, inputs: dict[str, Any],
                   rim: bool) -> list[tuple[np.ndarray, np.ndarray]]:
        if not rim:
            return super().candidates(obj, base, p, inputs, rim)
        turns = p.rim_turns_deg if self._turns_deg is None else self._turns_deg
        return rim_candidates(obj, base, replace(p, rim_turns_deg=turns), inputs["height"],
                              float(inputs["azimuth"]))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        if not bool(getattr(inputs["obj"], "open_top", False)):
            return SkillResult.failure("a rim pinch needs an open container: the object "
                                       "has a closed top")
        self._turns_deg = (0.0,)
        there = super().start(inputs)
        if there.status == Status.SUCCESS:
            there.info["pinch"] = "as given"
            return there
        self._turns_deg = None
        res = super().start(inputs)
        res.info["pinch"] = "round the rim"
        if res.status != Status.SUCCESS:
            res.reason = f"{res.reason}; at the given pinch: {there.reason}"
        else:
            res.reason = f"{res.reason} (not at the given pinch: {there.reason})"
        return res
