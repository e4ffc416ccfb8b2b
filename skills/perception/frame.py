"""The RGB-D frame perception works on, and the ray/point helpers: sensor-neutral.

The camera frame follows the OpenCV convention (x right, y down, z forward); ``depth`` is the
metric depth along the optical axis (z), NaN where the sensor has no return.  Any camera
(simulated or real) that fills an ``RGBDFrame`` can feed every perception skill; nothing here
imports a simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class RGBDFrame:
    """One RGB-D capture: colour, depth (m), intrinsics K (3x3), T_world_cam (4x4), stamp (s)."""

    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32, metres along the optical axis, NaN = no return
    K: np.ndarray  # (3, 3) intrinsics
    T_world_cam: np.ndarray  # (4, 4) camera pose in the world (OpenCV camera axes)
    stamp: float = 0.0

    @property
    def height(self) -> int:
        return int(self.depth.shape[0])

    @property
    def width(self) -> int:
        return int(self.depth.shape[1])


Frame = RGBDFrame   # the short name the perception modules use


def look_at_pose(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """4x4 world pose of a camera at ``eye`` looking at ``target`` (x right, y down, z forward)."""
    eye = np.asarray(eye, float)
    z = np.asarray(target, float) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, float))
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("camera looks along its up vector")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye
    return T


_RAYS: dict[tuple, np.ndarray] = {}


def camera_rays(K: np.ndarray, height: int, width: int) -> np.ndarray:
    """(H, W, 3) rays (x/z, y/z, 1) in the camera frame, cached per intrinsics."""
    key = (height, width, *np.round(np.asarray(K, float).ravel(), 9).tolist())
    rays = _RAYS.get(key)
    if rays is None:
        u = (np.arange(width) - K[0, 2]) / K[0, 0]
        v = (np.arange(height) - K[1, 2]) / K[1, 1]
        rays = np.empty((height, width, 3), np.float64)
        rays[:, :, 0] = u[None, :]
        rays[:, :, 1] = v[:, None]
        rays[:, :, 2] = 1.0
        if len(_RAYS) > 16:
            _RAYS.clear()
        _RAYS[key] = rays
    return rays


def depth_to_points(frame: RGBDFrame) -> np.ndarray:
    """Organized (H, W, 3) points in the WORLD frame; NaN where there is no return."""
    rays = camera_rays(frame.K, frame.height, frame.width)
    pc = rays * frame.depth[:, :, None].astype(np.float64)
    R = frame.T_world_cam[:3, :3]
    return pc @ R.T + frame.T_world_cam[:3, 3]
