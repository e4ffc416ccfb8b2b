"""lookAtScoop: point the camera from a named view that sees the held spoon's scoop.

The arm may hide the scoop from where the camera points (the ``scoop`` view); then the
world's other named views are tried in turn, one frame each, and the camera stays at the first
that sees the scoop's inside, so the checks after it (refineHeldSpoon, isFoodOnSpoon) see it
too.  When none does, the camera is pointed back to where it was.  A tree points it back to its
working view (``lookAt``) before it needs that view again.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.perception.food import FoodCheckParams, check_food, scoop_frame
from skills.perception.food_left import FoodLeftParams, opening_seen


def views_in_turn(camera: Any) -> list[tuple[str, Any]]:
    """The camera's current view, then each named view at another place (two names may
    share one)."""
    views = [("current", camera.current_view())]
    for n, v in camera.views().items():
        if all(v != seen for _, seen in views):
            views.append((n, v))
    return views


class LookAtScoop(Skill):
    name = "lookAtScoop"
    description = ("Point the camera from the first named view (the current one first) whose "
                   "frame sees the held spoon's scoop inside; back where it was if none does.")
    params = (Param("held", "HeldObject", "in", "the spoon in the hand"),)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        camera = self.ctx.camera
        if camera is None:
            return SkillResult.failure("the robot has no camera to point")
        check = params_for(FoodCheckParams, self.ctx, "isFoodOnSpoon")
        T_scoop = scoop_frame(self.ctx, inputs["held"])
        views = views_in_turn(camera)
        here = views[0][1]
        why: list[str] = []
        for name, view in views:
            if name != "current":
                camera.point_at(view)
            out = check_food(camera.capture(), T_scoop, check)
            if not isinstance(out, str):
                res = SkillResult.success(f"the scoop is seen from view {name!r}")
                res.info = {"view": name}
                return res
            why.append(f"{name}: {out}")
        camera.point_at(here)
        res = SkillResult.success("no view sees the scoop's inside, the camera is back where "
                                  "it was (" + "; ".join(why) + ")")
        res.info = {"view": None}
        return res


class LookAtBowl(Skill):
    """Point the camera from the named view that sees most of the bowl's opening (the arm over
    the bowl hides it from some): the food-left check (isFoodInBowl, isBowlEmpty) then judges
    what it can see."""

    name = "lookAtBowl"
    description = ("Point the camera from the named view (the current one first) that sees "
                   "most of the bowl's inside.")
    params = (Param("bowl", "BowlEstimate", "in", "the perceived bowl"),)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        camera = self.ctx.camera
        if camera is None:
            return SkillResult.failure("the robot has no camera to point")
        P = params_for(FoodLeftParams, self.ctx, "isFoodInBowl")
        c = np.asarray(inputs["bowl"].centre, float)
        R = float(inputs["bowl"].radius)
        views = views_in_turn(camera)
        seen: dict[str, float] = {}
        for name, view in views:
            if name != "current":
                camera.point_at(view)
            seen[name] = opening_seen(camera.capture(), c, R)
            if seen[name] >= P.min_seen and name == "current":
                break                                  # the current view will do
        best = max(seen, key=lambda k: seen[k])
        camera.point_at(dict(views)[best])
        res = SkillResult.success(f"the bowl is seen from view {best!r} "
                                  f"({100 * seen[best]:.0f} % of its opening)")
        res.info = {"view": best, "seen": {k: round(v, 2) for k, v in seen.items()}}
        return res
