"""Door handle (lever or knob) and door detection from one depth frame (thesis ch. 3).

Geometry only -- no intensity, which is unreliable on metal handles (sec. 3.3.1):

1. region of interest ahead of the robot; door front face = the largest roughly vertical
   RANSAC plane facing the robot (open3d, voxel-downsampled), refined by least squares;
   the door's extent = the largest contiguous run of plane inliers;
2. the search is restricted to points 1.5-13 cm in front of the door plane, inside its extent;
3. normals of the organized cloud from each point's 8 neighbours; 3-D edges = depth
   discontinuities plus high-curvature edges (Canny on the normal images);
4. probabilistic Hough lines on the edge image; a lever shows as a pair of short near-parallel
   lines a bar's width apart (the pair with the most overlap wins, sec. 3.4.2);
5. DBSCAN clusters of the protruding points: the lever = the elongated handle-sized cluster
   carrying such a line pair (or, failing one, the most elongated); a knob = a round one;
6. PCA of the lever's points gives its pose and approach (sec. 3.5); circle fits give its bar's
   axis and the stem's (pivot); a knob's centre comes from a sphere fit of its cap;
7. hinge = the door edge farther from the handle.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import open3d as o3d

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.perception.cloud import (
    pixel_points,
    plane_heights,
)
from skills.perception.door_plane import _find_door, _occlusion_note
from skills.perception.frame import Frame
from skills.perception.handle_shapes import (
    _edge_segments,
    _knob_pose,
    _lever_pose,
    _occluded,
    _parallel_pairs,
)
from skills.perception.types import DoorEstimate, HandleEstimate


@dataclass(frozen=True)
class HandleDetectParams:
    """detect_handle's tuning (``skill_params: {detect_handle: {...}}`` in a world file); the
    region of interest is ahead of the robot's base (m along its x, half width along y)."""

    roi_ahead: tuple[float, float] = (0.3, 1.5)            # m
    roi_half_width: float = 1.0                            # m
    min_height: float = 0.3                                # m above the floor
    voxel: float = 0.01                                    # m, plane search resolution
    plane_threshold: float = 0.01                          # m, RANSAC inlier distance
    protrusion: tuple[float, float] = (0.015, 0.13)        # m in front of the door's face
    handle_length_range: tuple[float, float] = (0.05, 0.25)   # m
    seed: int = 0                                          # RANSAC's draws


def detect_handle(
    frame: Frame,
    robot_base: np.ndarray | None = None,
    *,
    roi_ahead: tuple[float, float] = HandleDetectParams.roi_ahead,
    roi_half_width: float = HandleDetectParams.roi_half_width,
    min_height: float = HandleDetectParams.min_height,
    voxel: float = HandleDetectParams.voxel,
    plane_threshold: float = HandleDetectParams.plane_threshold,
    protrusion: tuple[float, float] = HandleDetectParams.protrusion,
    handle_length_range: tuple[float, float] = HandleDetectParams.handle_length_range,
    seed: int = HandleDetectParams.seed,
) -> tuple[HandleEstimate, DoorEstimate] | str:
    """Find the door's front face, its hinge and its handle (lever or knob) in one depth frame.

    Returns ``(handle, door)`` or a short reason string when no handle is found.  Uses only the
    frame (depth + calibration); ``robot_base`` defines the region of interest (the robot looks
    along +x).
    """
    base = np.array([0.0, 0.0, 0.6]) if robot_base is None else np.asarray(robot_base, float)
    H, W = frame.depth.shape
    door = _find_door(frame, base, roi_ahead, roi_half_width, min_height, voxel,
                      plane_threshold, seed)
    if isinstance(door, str):
        return door
    p0, n, u, v = door.p0, door.n, door.u, door.v
    a_lo, a_hi, b_lo, b_hi = door.a_lo, door.a_hi, door.b_lo, door.b_hi
    n_inliers = door.n_inliers
    # ---- 2. the search region: in front of the door plane, within its extent
    dist_img = plane_heights(frame, p0, n)
    with np.errstate(invalid="ignore"):
        band_img = (dist_img > protrusion[0]) & (dist_img < protrusion[1])
    bpix = np.flatnonzero(band_img)
    if len(bpix) < 20:
        return ("no protrusion from the door plane (no handle found)"
                + _occlusion_note(frame, dist_img, door, protrusion))
    bpts = pixel_points(frame, bpix)
    a = (bpts - p0) @ u
    b = (bpts - p0) @ v
    rel = bpts - base
    keep = ((a > a_lo - 0.02) & (a < a_hi + 0.02) & (b > b_lo - 0.02) & (b < b_hi + 0.02)
            & (rel[:, 0] >= roi_ahead[0]) & (bpts[:, 2] >= min_height))
    bpix, cpts, a, b = bpix[keep], bpts[keep], a[keep], b[keep]
    if len(bpix) < 20:
        return ("no protrusion from the door plane (no handle found)"
                + _occlusion_note(frame, dist_img, door, protrusion))
    band_img = np.zeros((H, W), bool)
    band_img.flat[bpix] = True
    # ---- 3.-4. 3-D edges and Hough line pairs (evidence of a lever's bar)
    vs, us = np.divmod(bpix, W)
    crop = (max(0, vs.min() - 8), min(H, vs.max() + 9), max(0, us.min() - 8),
            min(W, us.max() + 9))
    z_med = float(np.nanmedian(frame.depth.flat[bpix]))
    px_per_m = frame.K[0, 0] / z_med
    segs = _edge_segments(frame, band_img, crop, (handle_length_range[1] + 0.03) * px_per_m)
    pairs = _parallel_pairs(segs, (0.008 * px_per_m, 0.045 * px_per_m))
    # ---- 5. clusters of the protruding points
    labels = np.asarray(o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cpts))
                        .cluster_dbscan(eps=0.015, min_points=8))
    lab_img = -np.ones((H, W), int)
    lab_img.flat[bpix] = labels
    support: dict[int, float] = {}
    for overlap, mid in pairs:
        x, y = int(round(mid[0])), int(round(mid[1]))
        win = lab_img[max(0, y - 3):y + 4, max(0, x - 3):x + 4]
        for lab in set(win[win >= 0].tolist()):
            support[lab] = support.get(lab, 0.0) + overlap
    levers, knobs, sizes = [], [], []
    for lab in range(labels.max() + 1 if len(labels) else 0):
        m = labels == lab
        if m.sum() < 30:
            continue
        ab = np.column_stack([a[m], b[m]])
        ab_c = ab - ab.mean(axis=0)
        _, evecs = np.linalg.eigh(ab_c.T @ ab_c / len(ab_c))
        e1 = evecs[:, 1]
        ext1 = np.ptp(ab_c @ e1)
        ext2 = np.ptp(ab_c @ evecs[:, 0])
        sizes.append(round(float(ext1), 3))
        if (handle_length_range[0] <= ext1 <= handle_length_range[1] + 0.03
                and ext2 <= 0.07 and ext1 > 1.8 * ext2):
            levers.append((support.get(lab, 0.0) > 0, int(m.sum()), m, e1))
        elif 0.03 <= ext1 <= 0.10 and ext1 <= 1.6 * ext2:
            knobs.append((int(m.sum()), m))
    if levers:
        paired, _, m, e1 = max(levers, key=lambda x: (x[0], x[1]))
        hp = cpts[m]
        lev = _lever_pose(hp, m, e1, bpix, dist_img, p0, n, u, v, a_lo, a_hi, protrusion)
        pivot, d1, length, radius = lev["pivot"], lev["bar_dir"], lev["length"], lev["radius"]
        kind = "lever"
    elif knobs:
        _, m = max(knobs, key=lambda x: x[0])
        hp = cpts[m]
        knob = _knob_pose(hp, p0, n)
        if knob is None:
            with np.errstate(invalid="ignore"):
                occluder = dist_img > protrusion[1] + 0.02
            note = ""
            if np.any(_occluded(occluder, bpix[m])):  # e.g. a lever with its bar hidden
                note = ("; it is partly hidden by something in front (occluded: ask for "
                        "another view)")
            return "a round protrusion on the door, but no knob-shaped (spherical) cap" + note
        pivot, radius, length, kind, paired = knob["pivot"], knob["radius"], 0.0, "knob", True
        d1 = v.copy()
        lev = {"fit_ok": True, "cues_agree": True, "tip_occluded": False,
               "pivot_occluded": False}
    else:
        return (f"no handle-sized cluster on the door (cluster extents {sizes[:6]} m)"
                + _occlusion_note(frame, dist_img, door, protrusion))
    fit_ok, cues_agree = lev["fit_ok"], lev["cues_agree"]
    tip_occluded, pivot_occluded = lev["tip_occluded"], lev["pivot_occluded"]
    # ---- 6. the hinge: the door edge farther from the pivot
    a_p = float((pivot - p0) @ u)
    b_p = float((pivot - p0) @ v)
    a_hinge = a_lo if abs(a_p - a_lo) > abs(a_p - a_hi) else a_hi
    hinge_point = p0 + a_hinge * u + b_p * v
    width = a_hi - a_lo
    # is the hinge edge cut by the image border?  (then the hinge is only a bound)
    edge_pix = door.inl_pix[np.abs(door.inl_a - a_hinge) < 0.01]
    cols = edge_pix % W
    clipped = bool(np.any((cols <= 1) | (cols >= W - 2)))

    conf = min(1.0, len(hp) / 300.0)
    conf *= 1.0 if fit_ok else 0.6
    conf *= 1.0 if cues_agree else 0.6
    if kind == "lever":
        conf *= 1.0 if handle_length_range[0] <= length <= handle_length_range[1] else 0.5
        conf *= 1.0 if paired else 0.8  # no Hough line pair backed the bar
    conf *= 0.5 if clipped else 1.0
    conf *= 0.7 if tip_occluded else 1.0  # the length is then only a lower bound
    conf *= 0.4 if pivot_occluded else 1.0
    handle = HandleEstimate(pivot=pivot, axis=n.copy(), bar_dir=d1, length=float(length),
                            radius=float(radius), confidence=float(conf), n_points=int(len(hp)),
                            tip_occluded=tip_occluded, kind=kind)
    door = DoorEstimate(normal=n.copy(), point=p0.copy(), hinge_point=hinge_point,
                        hinge_axis=v.copy(), width=float(width), n_inliers=n_inliers)
    return handle, door


class DetectHandle(Skill):
    """Skill plug-in: capture a depth frame and detect the door handle and the door's hinge."""

    name = "detect_handle"
    description = "Detect the door handle (lever or knob) and the door plane/hinge in depth."
    params = (
        Param("handle", "HandleEstimate", "out", "the lever's pivot, axis, direction and size"),
        Param("door", "DoorEstimate", "out", "the door's front-face plane and hinge line"),
    )
    tuning: ClassVar[type] = HandleDetectParams

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        frame = self.ctx.camera.capture()
        base = self.ctx.model.T_world_base[:3, 3]   # the region of interest is ahead of it
        t0 = time.perf_counter()
        tuning = params_for(HandleDetectParams, self.ctx, self.name)
        out = detect_handle(frame, np.asarray(base, float), **dataclasses.asdict(tuning))
        dt = time.perf_counter() - t0
        if isinstance(out, str):
            return SkillResult.failure(out, detect_s=round(dt, 4))
        handle, door = out
        res = SkillResult.success(handle=handle, door=door)
        res.info = {"detect_s": round(dt, 4), "handle": handle.to_log(), "door": door.to_log()}
        return res
