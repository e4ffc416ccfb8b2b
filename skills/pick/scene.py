"""A perceived table top in the planning scene: each support surface a box from its top down
to the floor (``support:<role>``), the free object as perceived -- a cylinder or a box
(``handle:object``) -- and, once grasped, the object attached to the hand (``held:object``).

The other upright objects in view are cylinders or boxes too (``other:k``).  Obstacle names carry
what may touch them: the gripper may touch ``handle`` (the object it grasps or lets go of);
the held object may touch ``support`` while it is set down (``held~support`` in an allowed
set)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pybullet as p  # the planning scene's shape kinds

from adl_exec.geometry import Pose
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from adl_exec.worldmodel import Entry
from skills.motion.contact_marks import forget_stale_marks
from skills.motion.service import motion_service
from skills.motion.values import HeldObject
from skills.perception.free_object_types import BoxEstimate, CylinderEstimate, SurfaceEstimate

Upright = CylinderEstimate | BoxEstimate
UPRIGHT = "CylinderEstimate|BoxEstimate"              # the port type of a pickable object

# the object to grasp is named as a handle is: the gripper may touch ``handle`` obstacles in
# every approach and retreat check (skills/motion), so the generic safe retreat backs the
# hand off a grasp that failed (its fingers around the object in the planning scene)
OBJECT = "handle:object"
HELD_NAME = "held:object"
TOUCH_OBJECT = frozenset({"handle"})                  # the gripper on the object
SET_DOWN = frozenset({"handle", "held~support"})      # ... and the held object on a support
HELD_PAD_M = 0.01          # m the held object's shape is padded by in the planning scene
SUPPORT_PAD_M = 0.015      # m added to a surface's perceived half sizes: the rectangle
#   comes out a few mm small (its far edges lose pixels) and a few deg turned (seed 100: the
#   forearm met the shelf's corner at 166 N)
CLEARANCE = 0.003          # m the boxes keep below the perceived tops (perception noise)
HELD = Entry("held_object", "HeldObject", "the picked object and its pose in the hand")


def add_surface(motion: Any, name: str, s: SurfaceEstimate) -> None:
    """A box under the surface's top rectangle, down to the floor."""
    u = s.u / np.linalg.norm(s.u)
    R = np.column_stack([u, np.cross([0.0, 0.0, 1.0], u), [0.0, 0.0, 1.0]])
    top = s.z - CLEARANCE
    centre = np.array([s.centre[0], s.centre[1], top / 2])
    motion.scene.add_box(f"support:{name}", Pose.from_rotation(centre, R),
                         np.array([s.half[0] + SUPPORT_PAD_M, s.half[1] + SUPPORT_PAD_M,
                                   top / 2]))


def object_frame(obj: Upright, base: np.ndarray | None = None) -> np.ndarray:
    """The object's frame in the world (4x4): its base centre (default: where it was seen),
    z up, x along a box's ``u`` (a cylinder's: the world's x)."""
    T = np.eye(4)
    if isinstance(obj, BoxEstimate):
        T[:3, :3] = obj.R_world_box
    T[:3, 3] = obj.base if base is None else base
    return T


def add_shape(motion: Any, name: str, obj: Upright, pad: float, T_world_obj: np.ndarray
              ) -> None:
    """An obstacle of the object's shape, ``pad`` m larger sideways and on top, standing in
    ``T_world_obj`` (its base-centre frame)."""
    centre = T_world_obj[:3, 3] + T_world_obj[:3, 2] * (obj.height / 2 + pad / 2)
    if isinstance(obj, BoxEstimate):
        pose = Pose.from_rotation(centre, T_world_obj[:3, :3])
        motion.scene.add_box(name, pose, np.array([obj.half[0] + pad, obj.half[1] + pad,
                                                   obj.height / 2 + pad / 2]))
    else:
        motion.scene.add_cylinder(name, Pose(centre, np.array([0, 0, 0, 1.0])),
                                  obj.radius + pad, obj.height + pad)


def add_object(motion: Any, obj: Upright, base: np.ndarray | None = None,
               T_world_obj: np.ndarray | None = None) -> None:
    """The object standing at ``base`` or in ``T_world_obj`` (default: where it was seen)."""
    add_shape(motion, OBJECT, obj, 0.002,
              object_frame(obj, base) if T_world_obj is None else T_world_obj)


def attach_object(motion: Any, obj: Upright, T_tcp_obj: np.ndarray) -> None:
    """The object joins the robot in the planning scene (its frame: the base centre, z up),
    HELD_PAD_M larger all round: the scene keeps only ~1 mm off a held part, and the
    estimate of where the hand holds it is a few mm off."""
    T = np.asarray(T_tcp_obj, float).copy()
    T[:3, 3] = T[:3, 3] + T[:3, 2] * (obj.height / 2)          # the object's middle
    if isinstance(obj, BoxEstimate):
        motion.scene.attach(HELD_NAME, p.GEOM_BOX, [obj.half[0] + HELD_PAD_M,
                                                    obj.half[1] + HELD_PAD_M,
                                                    obj.height / 2 + HELD_PAD_M], T)
    else:
        motion.scene.attach(HELD_NAME, p.GEOM_CYLINDER,
                            [obj.radius + HELD_PAD_M, obj.height + 2 * HELD_PAD_M], T)


def add_others(motion: Any, others: list[Upright]) -> int:
    """The other objects seen (``other:k``), replacing those of an earlier look."""
    for name in [n for n in motion.scene.obstacles if n.startswith("other:")]:
        motion.scene.remove(name)
    for k, o in enumerate(others):
        add_shape(motion, f"other:{k}", o, 0.005, object_frame(o))
    return len(others)


class UpdatePickScene(Skill):
    name = "updatePickScene"
    description = ("Put a perceived object, the surface it stands on, the surface it is to go "
                   "to and the other objects in view (a fresh look) in the planning scene.")
    params = (Param("obj", UPRIGHT, "in", "the object and its support"),
              Param("surface", "SurfaceEstimate", "in", "the target surface"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx)
        obj, target = inputs["obj"], inputs["surface"]
        add_surface(motion, "below", obj.support)
        add_surface(motion, "target", target)
        if HELD_NAME not in motion.scene.attached:
            add_object(motion, obj)
        n = add_others(motion, self.others(obj))
        forget_stale_marks(motion, float("inf"))    # a fresh look starts a new attempt
        return SkillResult.success(f"scene: the object on a {obj.support.z:.2f} m surface, "
                                   f"the target surface at {target.z:.2f} m, {n} other "
                                   f"objects")

    def others(self, obj: Upright) -> list[Upright]:
        """Every upright object in a fresh frame but ``obj`` (its base 3 cm off)."""
        from skills.perception.free_object import (
            FreeObjectParams,
            detect_surfaces,
            detect_upright,
        )

        p = params_for(FreeObjectParams, self.ctx, "detect_free_object")
        frame = self.ctx.camera.capture()
        base = np.asarray(self.ctx.model.T_world_base[:3, 3], float)
        found, _ = detect_upright(frame, base, detect_surfaces(frame, base, p), p)
        return [o for o in found if np.linalg.norm(o.base - obj.base) > 0.03]


def held_now(held: HeldObject | None) -> HeldObject:
    if held is None:
        raise LookupError("no object is held (holdPicked has not run)")
    return held
