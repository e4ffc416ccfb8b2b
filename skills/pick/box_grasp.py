"""Side grasps of an upright box: the fingers close across its narrower side (the pads on its
two long faces), the hand approaching level (or pitched down a little) along its longer side,
from the robot's side first.  The TCP sits ``grip_depth_m`` in from the end face the hand comes
to -- at the box's middle when it is short -- so the palm stays clear of a long box."""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.geometry import unit
from skills.perception.free_object_types import BoxEstimate
from skills.pick.side_grasp import grasp_z, level_grasps


def box_candidates(obj: BoxEstimate, base: np.ndarray, p: Any, height: float | None = None
                   ) -> list[tuple[np.ndarray, np.ndarray]]:
    """(grasp pose 4x4, approach) candidates, the straightest from the robot first.

    ``p`` holds the pick's ``grasp_height``, ``min_grasp_z_m``, ``pitches_deg`` and
    ``box_grip_depth_m``; ``height`` the grasp's share of the box's height."""
    R = obj.R_world_box
    long_axis, across = R[:, 0], R[:, 1]          # half[0] along u (the longer side)
    middle = np.array([obj.base[0], obj.base[1], grasp_z(obj, p, height)])
    toward = unit((middle - base) * np.array([1.0, 1.0, 0.0]))
    inset = max(0.0, obj.half[0] - p.box_grip_depth_m)
    out = []
    for a_flat in sorted((long_axis, -long_axis), key=lambda a: -float(a @ toward)):
        out += level_grasps(middle - a_flat * inset, a_flat, across, p.pitches_deg)
    return out
