"""The picked object in the hand: holdPicked (after the fingers closed on it and the pads
feel it) attaches it to the robot in the planning scene; releasePlaced (after the hand
opened) puts it back in the scene as an obstacle where the hand let go of it.

The held object is robot state: the world-model entry ``held_object`` (a HeldObject: the
object's base-centre frame in the TCP frame, as estimated at the grasp)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.worldmodel import Entry
from skills.motion.service import motion_service
from skills.motion.values import HeldObject
from skills.pick.scene import (
    HELD,
    HELD_NAME,
    OBJECT,
    UPRIGHT,
    add_object,
    attach_object,
    object_frame,
)


class HoldPicked(Skill):
    name = "holdPicked"
    description = "After a verified grasp: the object joins the robot in the planning scene."
    params = (Param("grasp", "Grasp", "in", "the grasp that was executed"),
              Param("obj", UPRIGHT, "in", "the object grasped"))
    writes: ClassVar[tuple[Entry, ...]] = (HELD,)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        obj = inputs["obj"]
        motion = motion_service(self.ctx)
        T_tcp = self.ctx.arm.tcp_pose()          # where the hand closed (encoders)
        held = HeldObject("object", np.linalg.inv(T_tcp) @ object_frame(obj))
        motion.scene.remove(OBJECT)
        attach_object(motion, obj, held.T_tcp_obj)
        self.world.set("held_object", held)
        return SkillResult.success("the object attached to the planning scene")


class ReleasePlaced(Skill):
    name = "releasePlaced"
    description = ("The hand has let go: the object leaves the hand in the planning scene and "
                   "stands where it was let go of.")
    params = (Param("obj", UPRIGHT, "in", "the object let go of"),)
    writes: ClassVar[tuple[Entry, ...]] = (HELD,)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx)
        held = self.world.pop("held_object")
        motion.scene.detach(HELD_NAME)
        if held is None:
            return SkillResult.success("nothing was held in the planning scene")
        T_world_obj = held.frame_at(self.ctx.arm.tcp_pose())
        base = T_world_obj[:3, 3]
        add_object(motion, inputs["obj"], T_world_obj=T_world_obj)
        return SkillResult.success(f"the object left at {np.round(base, 3).tolist()}")


class ForgetHeld(Skill):
    name = "forgetHeld"
    description = ("The hand holds nothing any more (it opened, or an attempt starts over): "
                   "no object stays attached to it in the planning scene.")
    params = ()
    writes: ClassVar[tuple[Entry, ...]] = (HELD,)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        held = self.world.pop("held_object")
        motion_service(self.ctx).scene.detach(HELD_NAME)
        return SkillResult.success("the planning scene's hand is empty"
                                   + (" (an object was attached)" if held is not None else ""))
