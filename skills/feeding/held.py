"""The spoon in the hand: holdObject (after a verified grasp), refineHeldSpoon (locate it in
the hand with the camera) and releaseObject; the spoon's parts in the planning scene.

The held object is robot state: the world-model entry ``held`` (written here, read by
releaseObject); the tree also passes it on as a port (``held``), which refineHeldSpoon
rebinds to the corrected estimate.  Estimates are never changed in place.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import pybullet as p  # the planning scene's shape kinds

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from adl_exec.worldmodel import Entry
from skills.feeding.common import motion
from skills.motion.service import MotionService
from skills.motion.values import HeldObject
from skills.perception.food import FoodCheckParams, capture, check_food, scoop_frame
from skills.spoon_model import (
    HANDLE_RISE,
    NECK_LEN,
    NOMINAL_HANDLE_LENGTH,
    SCOOP_LEN,
    SCOOP_RIM,
    SCOOP_W,
    SCOOP_WALL,
)

HELD = Entry("held", "HeldObject", "the object in the hand and its pose in it")


def attach_spoon(motion: MotionService, held: HeldObject) -> None:
    """The held spoon becomes part of the robot in the planning scene: ``<name>:tip`` (scoop
    and neck, the only part that may come near the user) and ``<name>:handle``.  Attaching
    again replaces the parts (a corrected estimate)."""
    scene = motion.scene
    tip = np.eye(4)
    tip[:3, 3] = [SCOOP_WALL / 2 + NECK_LEN / 2 - SCOOP_WALL, 0.0, SCOOP_RIM / 2]
    scene.attach(f"{held.name}:tip", p.GEOM_BOX,
                 [SCOOP_LEN / 2 + SCOOP_WALL + NECK_LEN / 2, SCOOP_W / 2 + SCOOP_WALL,
                  SCOOP_RIM / 2 + 0.001],
                 held.T_tcp_obj @ tip)
    handle_len = NOMINAL_HANDLE_LENGTH - NECK_LEN
    h = np.eye(4)
    h[:3, :3] = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], float)   # cylinder z -> spoon x
    h[:3, 3] = [SCOOP_LEN / 2 + SCOOP_WALL + NECK_LEN + handle_len / 2, 0.0, HANDLE_RISE]
    scene.attach(f"{held.name}:handle", p.GEOM_CYLINDER, [0.008, handle_len],
                 held.T_tcp_obj @ h)


def located(held: HeldObject, offset: np.ndarray) -> HeldObject:
    """A new estimate: ``held`` moved by ``offset`` (m, along the object's own axes), marked
    located by a camera measurement."""
    T = held.T_tcp_obj.copy()
    T[:3, 3] += T[:3, :3] @ np.asarray(offset, float)
    return HeldObject(held.name, T, located=True)


class HoldObject(Skill):
    name = "holdObject"
    description = "After a verified grasp: the object in the hand, attached to the planning scene."
    params = (Param("held", "HeldObject", "out", "the spoon and its pose in the hand"),
              Param("grasp", "Grasp", "in", "the grasp that was executed"))
    writes: ClassVar[tuple[Entry, ...]] = (HELD,)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        held = getattr(inputs["grasp"], "held", None)
        if held is None:
            return SkillResult.failure("this grasp carries no object model (not a spoon grasp)")
        attach_spoon(motion(self.ctx), held)
        self.world.set("held", held)
        return SkillResult.success("spoon attached to the planning scene", held=held)


class ReleaseObject(Skill):
    name = "releaseObject"
    description = "The hand is empty again: the held object leaves the planning scene."
    params = ()
    writes: ClassVar[tuple[Entry, ...]] = (HELD,)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        held = self.world.pop("held")
        name = held.name if held is not None else "spoon"
        motion(self.ctx).scene.detach(name)
        return SkillResult.success(f"{name} detached from the planning scene")


@dataclass(frozen=True)
class RefineParams:
    """When the camera's measurement of the scoop may correct the hand-spoon estimate: its
    floor seen (all three offsets measured; on a heaped scoop only food tops are, and the
    offset across is biased by food over the walls) and at least ``min_seen`` of its inside
    in view (a hidden front tip misplaces it along the handle)."""

    min_seen: float = 0.55
    need_floor: bool = True


class RefineHeldSpoon(Skill):
    """Locate the held spoon in the hand from one frame of the camera as it points."""

    name = "refineHeldSpoon"
    tuning: ClassVar[type] = RefineParams
    description = ("Locate the held spoon in the hand from one RGB-D frame (the scoop's tip, "
                   "side walls and floor) and correct the estimate; unchanged when the scoop's "
                   "floor is not seen well enough.")
    params = (Param("refined", "HeldObject", "out", "the spoon in the hand, corrected or not"),
              Param("held", "HeldObject", "in", "the spoon in the hand as estimated so far"))
    writes: ClassVar[tuple[Entry, ...]] = (HELD,)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        P = params_for(RefineParams, self.ctx, self.name)
        check = params_for(FoodCheckParams, self.ctx, "isFoodOnSpoon")  # measured alike
        held = inputs["held"]
        out = check_food(capture(self.ctx), scoop_frame(self.ctx, held), check)
        if isinstance(out, str):
            why = out
        elif P.need_floor and not out.floor_seen:
            why = "the scoop's floor is not seen (food covers it)"
        elif out.seen < P.min_seen:
            why = f"only {out.seen:.2f} of the scoop's inside seen (< {P.min_seen:.2f})"
        else:
            refined = located(held, np.asarray(out.shift_mm, float) / 1000.0)
            attach_spoon(motion(self.ctx), refined)
            self.world.set("held", refined)
            dx, dy, dz = out.shift_mm
            res = SkillResult.success(
                f"the spoon located in the hand: the estimate moved {dx:+.1f}/{dy:+.1f}/"
                f"{dz:+.1f} mm along/across/normal", refined=refined)
            res.info = {"shift_mm": [round(v, 2) for v in out.shift_mm], "located": True}
            return res
        self.world.set("held", held)
        res = SkillResult.success(f"estimate kept: {why}", refined=held)
        res.info = {"located": False}
        return res
