"""The user's spoon as the robot knows it: an adaptive spoon with a shallow, rimmed scoop.

A known utensil model (robot side): the simulator builds its spoon from these numbers, and the
skills use them to place the scoop relative to the perceived handle.  Spoon frame: origin at the
scoop's centre on its floor, x from the scoop toward the handle's free end, z the scoop's normal
(up when the spoon is level).
"""

from __future__ import annotations

import numpy as np

SCOOP_LEN = 0.060       # m, inner length of the tray
SCOOP_W = 0.042         # m, inner width
SCOOP_RIM = 0.009       # m, rim height above the floor
SCOOP_PLATE = 0.002     # m, floor thickness
SCOOP_WALL = 0.0025     # m, rim wall thickness
NECK_LEN = 0.035        # m of handle counted as the spoon's tip (may go near the mouth)
HANDLE_RISE = 0.008     # m, handle axis above the scoop floor
GRASP_FROM_END = 0.03   # m, the grasp point on the handle axis from its free end
NOMINAL_HANDLE_LENGTH = 0.13


def end_offset(handle_length: float = NOMINAL_HANDLE_LENGTH) -> float:
    """Distance along x from the scoop centre to the handle's free end."""
    return SCOOP_LEN / 2 + SCOOP_WALL + handle_length


def spoon_frame_from_handle(end: np.ndarray, axis: np.ndarray,
                            handle_length: float = NOMINAL_HANDLE_LENGTH) -> np.ndarray:
    """The spoon frame (4x4) from a perceived handle end and axis (scoop -> end).

    The scoop's normal is taken in the vertical plane through the axis (the spoon rests on its
    back, scoop up), which is how it lies in a bowl.
    """
    x = np.asarray(axis, float) / np.linalg.norm(axis)
    y = np.cross([0.0, 0.0, 1.0], x)
    y = y / np.linalg.norm(y) if np.linalg.norm(y) > 1e-6 else np.array([0.0, 1.0, 0.0])
    z = np.cross(x, y)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    origin = np.asarray(end, float) - x * end_offset(handle_length) - z * HANDLE_RISE
    T[:3, 3] = origin
    return T
