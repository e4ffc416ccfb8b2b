"""lookAtScoop: point the camera from a named view that sees the held spoon's scoop.

The arm may hide the scoop from where the camera points (the ``scoop`` view); then the
world's other named views are tried in turn, one frame each, and the camera stays at the first
that sees the scoop's inside, so the checks after it (refineHeldSpoon, isFoodOnSpoon) see it
too.  When none does, the camera is pointed back to where it was.  A tree points it back to its
working view (``lookAt``) before it needs that view again.
"""

from __future__ import annotations

from typing import Any

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.perception.food import FoodCheckParams, check_food, scoop_frame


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
        here = camera.current_view()
        views = [("current", here)]
        for n, v in camera.views().items():     # each place once (two names may share one)
            if all(v != seen for _, seen in views):
                views.append((n, v))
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
