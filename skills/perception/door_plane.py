"""The door's front face in a depth frame (RANSAC plane ahead of the robot, its extent) and
why a handle may be hidden; helpers of skills/perception/handle.py."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skills.perception.cloud import (
    pixel_points,
    ransac_planes,
    refine_plane,
    strided_pixels,
    unit,
)
from skills.perception.frame import Frame
from skills.perception.handle_shapes import _largest_run

UP = np.array([0.0, 0.0, 1.0])


@dataclass
class _Door:
    """The door's front-face plane and its extent in in-plane coordinates (u across, v up)."""

    p0: np.ndarray
    n: np.ndarray
    u: np.ndarray
    v: np.ndarray
    a_lo: float
    a_hi: float
    b_lo: float
    b_hi: float
    n_inliers: int
    inl_pix: np.ndarray  # flat pixel indices of (subsampled) inliers
    inl_a: np.ndarray  # their u coordinate


def _find_door(frame: Frame, base: np.ndarray, roi_ahead, roi_half_width, min_height,
               voxel, plane_threshold, seed) -> _Door | str:
    sub = strided_pixels(frame, 3)
    P = pixel_points(frame, sub)
    rel = P - base
    roi = ((rel[:, 0] >= roi_ahead[0]) & (rel[:, 0] <= roi_ahead[1])
           & (np.abs(rel[:, 1]) <= roi_half_width) & (P[:, 2] >= min_height))
    pts, pix = P[roi], sub[roi]
    if len(pts) < 300:
        return f"too few depth points in the region of interest ({len(pts)})"
    cam = frame.T_world_cam[:3, 3]
    plane = None
    for c, n, k in ransac_planes(pts, voxel, plane_threshold * 1.2, n_planes=4,
                                 min_inliers=200, seed=seed, iterations=400):
        if np.dot(n, cam - c) < 0:
            n = -n
        to_robot = unit((base - c) * np.array([1.0, 1.0, 0.0]))
        if abs(n[2]) < 0.25 and np.dot(n, to_robot) > 0.5 and k > 200:
            plane = (c, n)
            break
    if plane is None:
        return "no vertical plane facing the robot (no door in view)"
    p0, n = refine_plane(pts, *plane, (plane_threshold * 1.5, plane_threshold))
    inl = np.abs((pts - p0) @ n) < plane_threshold
    v = unit(UP - np.dot(UP, n) * n)  # in-plane up
    u = np.cross(v, n)  # in-plane horizontal
    a = (pts[inl] - p0) @ u
    b = (pts[inl] - p0) @ v
    a_lo, a_hi = _largest_run(a, 0.01, 0.10)
    b_lo, b_hi = float(np.percentile(b, 0.1)), float(np.percentile(b, 99.9))
    return _Door(p0, n, u, v, a_lo, a_hi, b_lo, b_hi, int(inl.sum() * 9), pix[inl], a)


def _occlusion_note(frame: Frame, dist_img: np.ndarray, door: _Door,
                    protrusion: tuple[float, float]) -> str:
    """When something stands between the camera and the door (e.g. the robot's own arm),
    say how much of the door it hides: the handle may be behind it."""
    sub = strided_pixels(frame, 4)
    with np.errstate(invalid="ignore"):
        occ = sub[dist_img.flat[sub] > protrusion[1] + 0.02]
    if len(occ) == 0:
        return ""
    # where the occluder's pixels meet the door plane along their viewing rays
    cam = frame.T_world_cam[:3, 3]
    pts = pixel_points(frame, occ)
    ray = pts - cam
    t = ((door.p0 - cam) @ door.n) / (ray @ door.n)
    hit = cam + t[:, None] * ray
    a = (hit - door.p0) @ door.u
    b = (hit - door.p0) @ door.v
    on = (a > door.a_lo) & (a < door.a_hi) & (b > door.b_lo) & (b < door.b_hi)
    if on.sum() < 20:
        return ""
    return (f"; {on.sum() * 16} px of the door are hidden by something in front of it "
            "(occluded: ask for another view)")
