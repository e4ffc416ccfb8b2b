"""Spoon frames: level and pitched frames, the TCP for a spoon frame, straight spoon paths.

Frames: the spoon frame of skills/spoon_model.py (origin the scoop's centre on its floor, x
toward the handle's end, z the scoop's normal).  A level spoon has z vertical.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from adl_exec.geometry import angle_between_rotations, rotation_about, unit
from skills.motion.service import line_poses
from skills.motion.values import HeldObject


def level_frame(centre: np.ndarray, x_dir: np.ndarray) -> np.ndarray:
    """A level spoon frame at ``centre`` whose x axis is ``x_dir`` made horizontal."""
    x = np.asarray(x_dir, float).copy()
    x[2] = 0.0
    x = unit(x)
    z = np.array([0.0, 0.0, 1.0])
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = centre
    return T


def pitched_frame(centre: np.ndarray, u: np.ndarray, pitch: float) -> np.ndarray:
    """A spoon frame with x along horizontal ``u`` raised by ``pitch`` rad (tip down)."""
    T = level_frame(centre, u)
    R = rotation_about(T[:3, 1], -pitch)
    T[:3, :3] = R @ T[:3, :3]
    return T


def tcp_for(T_world_spoon: np.ndarray, held: HeldObject) -> np.ndarray:
    """The TCP pose (4x4, world) that puts the held spoon's frame at ``T_world_spoon``."""
    return T_world_spoon @ np.linalg.inv(held.T_tcp_obj)


def spoon_poses(S0: np.ndarray, S1: np.ndarray, step: float = 0.004,
                step_deg: float = 1.5) -> list[np.ndarray]:
    """Spoon frames along a straight line from S0 to S1 (orientation slerped), at most
    ``step`` m and ``step_deg`` degrees apart."""
    turn = float(np.degrees(angle_between_rotations(S0[:3, :3], S1[:3, :3])))
    dist = float(np.linalg.norm(S1[:3, 3] - S0[:3, 3]))
    n = max(2, int(np.ceil(max(dist / step, turn / step_deg))))
    return line_poses(S0, S1, max(dist / n, 1e-6)) if dist > 1e-6 else \
        line_poses_rot(S0, S1, n)


def line_poses_rot(S0: np.ndarray, S1: np.ndarray, n: int) -> list[np.ndarray]:
    """``n`` frames turning in place from S0 to S1."""
    slerp = Slerp([0, 1], Rotation.from_matrix([S0[:3, :3], S1[:3, :3]]))
    out = []
    for k in range(1, n + 1):
        T = S0.copy()
        T[:3, :3] = slerp(k / n).as_matrix()
        out.append(T)
    return out
