"""affordanceGrasp: where on a free object to close the hand, from the retrieved pick
demonstration.  The demonstration's contact (the TCP where its gripper closed, on its
object's axis: a side grasp) is a height on its object; as a share of that object's height
it transfers onto the object perceived now (another radius, height, pose): the grasp's
``height`` for isPickPossibleAt.  A side grasp's TCP sits on the axis, so the contact has no
azimuth to transfer (the approach's azimuth is the pick check's, chosen by reach).

The demonstration is read from the memory retrieveAffordance used (its tuning's ``memory``);
the affordance's own image-transferred contact is logged beside it, for comparison only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.affordance.affordance import Affordance
from skills.affordance.demo import Demonstration
from skills.affordance.skills import AffordanceParams, loaded_memory, memory_folder
from skills.perception.free_object_types import CylinderEstimate


@dataclass(frozen=True)
class AffordanceGraspParams:
    """affordanceGrasp's tuning (``skill_params: {affordanceGrasp: {...}}``)."""

    min_share: float = 0.15         # a transferred grasp no lower on the object than this
    max_share: float = 0.85         # nor higher (the fingers need the object's wall)


def demo_share(demo: Demonstration) -> float:
    """The demonstration's contact height over its object's height (its motion's
    ``grasp_share``, else ``contact_obj`` z over ``height_m``); ValueError when it has none."""
    m = demo.motion
    if m.get("joint") != "free":
        raise ValueError(f"the demonstration {demo.id} moves a {m.get('joint')!r} joint: "
                         f"not a pick")
    if "grasp_share" in m:
        return float(m["grasp_share"])
    if demo.contact_obj is None or not m.get("height_m"):
        raise ValueError(f"the demonstration {demo.id} has no contact height on its object "
                         f"(contact_obj {demo.contact_obj}, height_m {m.get('height_m')})")
    return float(np.asarray(demo.contact_obj, float)[2]) / float(m["height_m"])


def transfer_share(share: float, obj: CylinderEstimate, p: AffordanceGraspParams
                   ) -> tuple[float, np.ndarray]:
    """(the share clipped to the tuning's bounds, the grasp point on ``obj``'s axis (3,)
    world m)."""
    s = float(np.clip(share, p.min_share, p.max_share))
    return s, np.asarray(obj.base, float) + np.array([0.0, 0.0, s * obj.height])


class AffordanceGrasp(Skill):
    """Skill plug-in: the grasp height on a free object from a pick demonstration."""

    name = "affordanceGrasp"
    description = ("The grasp's height on the perceived object: the retrieved pick "
                   "demonstration's contact height, as a share of its object's height.")
    params = (Param("affordance", "Affordance", "in", "retrieveAffordance's, of a pick"),
              Param("obj", "CylinderEstimate", "in", "the object to pick"),
              Param("grasp_height", "float", "out", "the grasp's share of obj's height"))
    tuning: ClassVar[type] = AffordanceGraspParams

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        p = params_for(AffordanceGraspParams, self.ctx, self.name)
        aff: Affordance = inputs["affordance"]
        obj: CylinderEstimate = inputs["obj"]
        folder = memory_folder(params_for(AffordanceParams, self.ctx, "retrieveAffordance"))
        try:
            demo = loaded_memory(str(folder))[0].get(aff.demo_id)
            share_demo = demo_share(demo)
        except (KeyError, ValueError) as exc:
            return SkillResult.failure(f"no grasp height from {aff.demo_id}: {exc}")
        share, point = transfer_share(share_demo, obj, p)
        image_share = (float(aff.contact_world[2]) - float(obj.base[2])) / obj.height
        res = SkillResult.success(
            f"grasp at {share:.2f} of the object's {obj.height * 100:.1f} cm "
            f"({point[2] - obj.base[2]:.3f} m up; {demo.id} closed at {share_demo:.2f})",
            grasp_height=share)
        res.info = {"demo_id": demo.id, "demo_share": round(share_demo, 4),
                    "share": round(share, 4), "contact_world": np.round(point, 4).tolist(),
                    "image_share": round(image_share, 4),
                    "image_contact_world": np.round(aff.contact_world, 4).tolist()}
        return res
