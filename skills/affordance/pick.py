"""affordanceGrasp: where on a free object to close the hand, from the retrieved pick
demonstration.  The demonstration's contact (the TCP where its gripper closed, on its
object's axis: a side grasp) is a height on its object; as a share of that object's height
it transfers onto the object perceived now (another radius, height, pose): the grasp's
``height`` for isPickPossibleAt.  A side grasp's TCP sits on the axis, so the contact has no
azimuth to transfer (the approach's azimuth is the pick check's, chosen by reach).

affordanceRimGrasp does the same for a pinch of an open container's rim (a bowl, wider than
the hand opens): the demonstration's pinch sat ``azimuth_deg`` round the rim from the side
facing the robot and ``below_top_m`` under the rim's top; the pinch on the bowl seen now is
as far round from the side facing the robot, as deep in metres (the pads' depth on the wall
is the hand's, not the bowl's size) -- the ``height`` and ``azimuth`` of isRimPickPossibleAt.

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
    min_below_top_m: float = 0.004  # a rim pinch's pads at least this far below the top
    max_below_share: float = 0.5    # and no lower than this share of the object's height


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


def demo_of(ctx: Any, aff: Affordance) -> Demonstration:
    """The demonstration ``aff`` was transferred from, read from the memory retrieveAffordance
    used (its tuning's ``memory``); KeyError when that memory does not hold it."""
    folder = memory_folder(params_for(AffordanceParams, ctx, "retrieveAffordance"))
    return loaded_memory(str(folder))[0].get(aff.demo_id)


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
        try:
            demo = demo_of(self.ctx, aff)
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


def demo_rim(demo: Demonstration) -> tuple[float, float]:
    """(the pinch's azimuth round the rim from the side facing the robot, deg; its depth
    below the rim's top, m) of a rim-pinch demonstration; ValueError for any other."""
    m = demo.motion
    if m.get("joint") != "free" or m.get("grasp") != "rim":
        held = m.get("grasp", "side") if m.get("joint") == "free" else f"{m.get('joint')} joint"
        raise ValueError(f"the demonstration {demo.id} is no rim pinch (a {held})")
    return float(m["azimuth_deg"]), float(m["below_top_m"])


def transfer_rim(azimuth_deg: float, below_top_m: float, obj: CylinderEstimate,
                 robot: np.ndarray, p: AffordanceGraspParams
                 ) -> tuple[float, float, np.ndarray]:
    """(the pads' share of ``obj``'s height, the pinch's world azimuth rad -- the direction
    from the axis to the rim --, the pinch point (3,) world m) on ``obj`` for a pinch
    ``azimuth_deg`` round from the side facing ``robot`` (3,) world m, ``below_top_m`` deep."""
    base = np.asarray(obj.base, float)
    to_robot = np.asarray(robot, float) - base
    az = float(np.arctan2(to_robot[1], to_robot[0]) + np.radians(azimuth_deg))  # world, from x
    below = float(np.clip(below_top_m, p.min_below_top_m, p.max_below_share * obj.height))
    share = (obj.height - below) / obj.height
    d = np.array([np.cos(az), np.sin(az), 0.0])
    return share, az, base + d * obj.radius + np.array([0.0, 0.0, share * obj.height])


class AffordanceRimGrasp(Skill):
    """Skill plug-in: where round an open container's rim to pinch it, from a pick
    demonstration's pinch."""

    name = "affordanceRimGrasp"
    description = ("Where to pinch the perceived bowl's rim: round from the side facing the "
                   "robot and below the top as the retrieved demonstration's pinch was.")
    params = (Param("affordance", "Affordance", "in", "retrieveAffordance's, of a pick"),
              Param("obj", "CylinderEstimate", "in", "the open container to pick"),
              Param("grasp_height", "float", "out", "the pads' share of obj's height"),
              Param("grasp_azimuth", "float", "out",
                    "rad, world: the direction from obj's axis to the pinch"))
    tuning: ClassVar[type] = AffordanceGraspParams

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        p = params_for(AffordanceGraspParams, self.ctx, self.name)
        aff: Affordance = inputs["affordance"]
        obj: CylinderEstimate = inputs["obj"]
        try:
            demo = demo_of(self.ctx, aff)
            az_deg, below = demo_rim(demo)
        except (KeyError, ValueError) as exc:
            return SkillResult.failure(f"no rim pinch from {aff.demo_id}: {exc}")
        model = self.ctx.model
        assert model is not None, "affordanceRimGrasp needs the robot model (its base)"
        robot = np.asarray(model.T_world_base, float)[:3, 3]
        share, az, point = transfer_rim(az_deg, below, obj, robot, p)
        res = SkillResult.success(
            f"pinch the rim {az_deg:.0f} deg round from the side facing the robot, "
            f"{(1.0 - share) * obj.height * 1000:.0f} mm below its top ({demo.id}: "
            f"{below * 1000:.0f} mm)", grasp_height=share, grasp_azimuth=az)
        res.info = {"demo_id": demo.id, "demo_azimuth_deg": az_deg, "demo_below_top_m": below,
                    "share": round(share, 4), "azimuth_world_deg": round(np.degrees(az), 2),
                    "contact_world": np.round(point, 4).tolist(),
                    "image_contact_world": np.round(aff.contact_world, 4).tolist()}
        return res
