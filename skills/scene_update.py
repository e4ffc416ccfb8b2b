"""Put what perception saw into the planning scene (the planner never sees the simulator)."""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.geometry import Pose, unit
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.worldmodel import Entry
from skills.motion.contact_marks import forget_stale_marks
from skills.motion.service import motion_service

DOOR_IN_SCENE = Entry("door", "DoorEstimate", "the door where the planning scene has it now "
                      "(the grasp look-ahead swings it)")
PERCEIVED_DOOR = Entry("perceived_door", "DoorEstimate", "the door as last perceived closed")
PERCEIVED_HANDLE = Entry("perceived_handle", "HandleEstimate", "its handle, as perceived")

DOOR_THICKNESS = 0.04      # prior: interior doors are about 4 cm thick
DOOR_TOP = 2.1             # prior: and at most about 2.1 m tall, standing on the floor
OCCLUDED_LEVER_LENGTH = 0.16   # prior: lever handles are at most about 16 cm long


def door_frame(door: Any) -> np.ndarray:
    """Columns: along the door from the hinge to the free edge, the outward normal, up.

    (Not always right-handed: use ``slab_rotation`` for a pose.)"""
    n = unit(door.normal)
    up = unit(door.hinge_axis - n * (n @ door.hinge_axis))
    along = unit(np.cross(n, up))
    to_centre = np.asarray(door.point) - np.asarray(door.hinge_point)
    if along @ to_centre < 0:
        along = -along
    return np.column_stack([along, n, up])


def door_slab_pose(door: Any) -> tuple[Pose, np.ndarray]:
    F = door_frame(door)
    along, n, up = F[:, 0], F[:, 1], F[:, 2]
    centre = np.asarray(door.hinge_point) + along * door.width / 2 - n * DOOR_THICKNESS / 2
    centre[2] = DOOR_TOP / 2
    R = np.column_stack([along, np.cross(up, along), up])
    return Pose.from_rotation(centre, R), np.array([door.width / 2, DOOR_THICKNESS / 2,
                                                    DOOR_TOP / 2])


def handle_parts(handle: Any) -> list[tuple[str, Pose, float, float]]:
    """(name, pose with z along the cylinder axis, radius, length) of the handle's bar and stem."""
    bar_dir, axis = unit(handle.bar_dir), unit(handle.axis)
    pivot = np.asarray(handle.pivot, float)
    # a lever whose tip was hidden may be longer than it looked: plan around the longest lever
    bar = max(handle.length, OCCLUDED_LEVER_LENGTH) if getattr(handle, "tip_occluded", False) \
        else handle.length
    parts = []
    for name, direction, centre, length in (
            ("handle:bar", bar_dir, pivot + bar_dir * bar / 2, bar),
            ("handle:stem", axis, pivot - axis * 0.03, 0.06)):
        x = unit(np.cross(direction, [0.0, 0.0, 1.0]) if abs(direction[2]) < 0.9
                 else np.cross(direction, [1.0, 0.0, 0.0]))
        R = np.column_stack([x, np.cross(direction, x), direction])
        parts.append((name, Pose.from_rotation(centre, R), float(handle.radius) + 0.003, length))
    return parts


def place_door(motion: Any, door: Any, handle: Any) -> None:
    """Put (or move) the door slab and the handle's bar and stem in the planning scene."""
    slab, half = door_slab_pose(door)
    motion.scene.add_box("door", slab, half)
    for name, pose, radius, length in handle_parts(handle):
        motion.scene.add_cylinder(name, pose, radius, length)


class UpdatePlanningScene(Skill):
    name = "updatePlanningScene"
    description = "Add the perceived door slab and handle to the planning scene as obstacles."
    params = (Param("door", "DoorEstimate", "in", "the perceived door"),
              Param("handle", "HandleEstimate", "in", "the perceived handle"))
    writes = (DOOR_IN_SCENE, PERCEIVED_DOOR, PERCEIVED_HANDLE)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx)
        door, handle = inputs["door"], inputs["handle"]
        place_door(motion, door, handle)
        # a fresh look starts a new attempt: the contact marks of the last one (a hand that was
        # in the way) would otherwise block the re-grasp for seconds after the retreat home
        forget_stale_marks(motion, float("inf"))
        self.world.set("door", door)
        self.world.set("perceived_door", door)      # what senseDoor re-senses against
        self.world.set("perceived_handle", handle)
        return SkillResult.success(f"scene: door {door.width:.2f} m wide, handle "
                                   f"{handle.length:.2f} m")
