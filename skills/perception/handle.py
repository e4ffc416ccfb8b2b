"""Lever-handle and door detection from one depth image (thesis ch. 3, geometric variant).

Pipeline (depth only, no colour, no ground truth):

1. organized point cloud in the world frame (the camera's extrinsics are known calibration);
   region of interest in front of the robot;
2. door front face = the largest roughly vertical RANSAC plane facing the robot (open3d,
   1 cm voxels), refined by a least-squares fit on the full-resolution inliers;
3. door extent along the horizontal in-plane direction = the largest contiguous run of inliers;
4. points protruding 1.5-13 cm from the plane toward the robot inside the door's extent ->
   DBSCAN clusters -> the handle is the handle-sized elongated cluster with most points;
5. PCA of the cluster in the plane gives the bar's line; the pivot end is the end with the stem
   (whose points lie closer to the door); a circle fit of the bar's cross-section gives its axis
   (standoff from the door) and radius; the stem's extreme along the bar gives the pivot;
6. hinge = the door edge farther from the handle's pivot.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import open3d as o3d

from adl_exec.skill import Param, Skill, SkillResult
from skills.perception.types import DoorEstimate, HandleEstimate
from skills.sim.camera import Frame, depth_to_points

UP = np.array([0.0, 0.0, 1.0])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _fit_plane(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares plane: (centroid, unit normal)."""
    c = pts.mean(axis=0)
    X = pts - c
    _, evecs = np.linalg.eigh(X.T @ X)
    return c, evecs[:, 0]


def _fit_circle(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float] | None:
    """Algebraic (Kasa) circle fit followed by a few Gauss-Newton steps: (cx, cy, r)."""
    if len(x) < 8:
        return None
    A = np.column_stack([x, y, np.ones_like(x)])
    b = x * x + y * y
    try:
        sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    except np.linalg.LinAlgError:
        return None
    cx, cy = sol[0] / 2, sol[1] / 2
    r2 = sol[2] + cx * cx + cy * cy
    if not np.isfinite(r2) or r2 <= 0:
        return None
    r = float(np.sqrt(r2))
    for _ in range(10):  # geometric refinement
        dx, dy = x - cx, y - cy
        d = np.hypot(dx, dy)
        d = np.where(d < 1e-9, 1e-9, d)
        res = d - r
        J = np.column_stack([-dx / d, -dy / d, -np.ones_like(d)])
        try:
            step, *_ = np.linalg.lstsq(J, -res, rcond=None)
        except np.linalg.LinAlgError:
            break
        cx, cy, r = cx + step[0], cy + step[1], r + step[2]
        if np.linalg.norm(step) < 1e-7:
            break
    if not (np.isfinite(cx) and np.isfinite(cy) and np.isfinite(r)) or r <= 0:
        return None
    return float(cx), float(cy), float(r)


def _largest_run(values: np.ndarray, bin_size: float, max_gap: float) -> tuple[float, float]:
    """The [lo, hi] span of the densest contiguous run of 1-D values (gaps <= max_gap)."""
    lo0 = values.min()
    idx = np.floor((values - lo0) / bin_size).astype(int)
    counts = np.bincount(idx)
    occupied = np.flatnonzero(counts > 0)
    gap_bins = int(np.ceil(max_gap / bin_size))
    splits = np.flatnonzero(np.diff(occupied) > gap_bins)
    starts = np.concatenate([[0], splits + 1])
    ends = np.concatenate([splits, [len(occupied) - 1]])
    best, best_n = (0, len(occupied) - 1), -1
    for s, e in zip(starts, ends, strict=True):
        n = counts[occupied[s]:occupied[e] + 1].sum()
        if n > best_n:
            best, best_n = (s, e), n
    lo_bin, hi_bin = occupied[best[0]], occupied[best[1]]
    sel = values[(idx >= lo_bin) & (idx <= hi_bin)]
    return float(np.percentile(sel, 0.05)), float(np.percentile(sel, 99.95))


def _bar_part(s: np.ndarray, s_lo: float, s_hi: float) -> np.ndarray:
    """Points of the bar alone: past the stem (~2.5 cm across) and short of the tip's face."""
    bar = (s > s_lo + 0.035) & (s < s_hi - 0.008)
    if bar.sum() < 20:
        span = s_hi - s_lo
        bar = (s > s_lo + 0.35 * span) & (s < s_hi - 0.08 * span)
    return bar


def _occluded(occluder: np.ndarray, pix: np.ndarray, window: int = 7) -> np.ndarray:
    """For flat pixel indices ``pix``: is an occluder pixel within a ``window`` square?"""
    H, W = occluder.shape
    r = window // 2
    vs, us = np.divmod(pix, W)
    hit = np.zeros(len(pix), bool)
    for dv in range(-r, r + 1):
        for du in range(-r, r + 1):
            hit |= occluder[np.clip(vs + dv, 0, H - 1), np.clip(us + du, 0, W - 1)]
    return hit


def detect_handle(
    frame: Frame,
    robot_base: np.ndarray | None = None,
    *,
    roi_ahead: tuple[float, float] = (0.3, 1.5),
    roi_half_width: float = 1.0,
    min_height: float = 0.3,
    voxel: float = 0.01,
    plane_threshold: float = 0.01,
    protrusion: tuple[float, float] = (0.015, 0.13),
    handle_length_range: tuple[float, float] = (0.05, 0.25),
    seed: int = 0,
) -> tuple[HandleEstimate, DoorEstimate] | str:
    """Find the door's front face, its hinge and the lever handle in one depth frame.

    Returns ``(handle, door)`` or a short reason string when no handle is found.  Uses only the
    frame (depth + calibration); ``robot_base`` defines the region of interest (the robot looks
    along +x).
    """
    base = np.array([0.0, 0.0, 0.6]) if robot_base is None else np.asarray(robot_base, float)
    cam = frame.T_world_cam[:3, 3]
    H, W = frame.depth.shape
    P = depth_to_points(frame).reshape(-1, 3)
    rel = P - base
    with np.errstate(invalid="ignore"):
        roi = (np.isfinite(P[:, 0]) & (rel[:, 0] >= roi_ahead[0]) & (rel[:, 0] <= roi_ahead[1])
               & (np.abs(rel[:, 1]) <= roi_half_width) & (P[:, 2] >= min_height))
    pix = np.flatnonzero(roi)
    pts = P[pix]
    if len(pts) < 500:
        return f"too few depth points in the region of interest ({len(pts)})"

    # ---- 2. the door plane: largest vertical RANSAC plane facing the robot
    o3d.utility.random.seed(seed)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    down = pcd.voxel_down_sample(voxel)
    plane = None
    for _ in range(4):
        if len(down.points) < 200:
            break
        model, inl = down.segment_plane(distance_threshold=plane_threshold * 1.2, ransac_n=3,
                                        num_iterations=400)
        n = np.asarray(model[:3], float)
        n /= np.linalg.norm(n)
        dpts = np.asarray(down.points)[inl]
        c = dpts.mean(axis=0)
        if np.dot(n, cam - c) < 0:
            n = -n
        to_robot = _unit((base - c) * np.array([1.0, 1.0, 0.0]))
        if abs(n[2]) < 0.25 and np.dot(n, to_robot) > 0.5 and len(inl) > 300:
            plane = (c, n)
            break
        down = down.select_by_index(inl, invert=True)
    if plane is None:
        return "no vertical plane facing the robot (no door in view)"
    p0, n = plane
    for thr in (plane_threshold * 1.5, plane_threshold):  # refine on full-resolution points
        dist = (pts - p0) @ n
        inl = np.abs(dist) < thr
        p0, n2 = _fit_plane(pts[inl])
        n = n2 if np.dot(n2, n) > 0 else -n2
    dist = (pts - p0) @ n
    inl = np.abs(dist) < plane_threshold
    n_inliers = int(inl.sum())
    v = _unit(UP - np.dot(UP, n) * n)  # in-plane up
    u = np.cross(v, n)  # in-plane horizontal
    a = (pts - p0) @ u
    b = (pts - p0) @ v
    a_lo, a_hi = _largest_run(a[inl], 0.01, 0.10)
    b_lo, b_hi = float(np.percentile(b[inl], 0.1)), float(np.percentile(b[inl], 99.9))

    # ---- 4. protrusions toward the robot inside the door's extent -> clusters
    cand = ((dist > protrusion[0]) & (dist < protrusion[1]) & (a > a_lo - 0.02)
            & (a < a_hi + 0.02) & (b > b_lo - 0.02) & (b < b_hi + 0.02))
    if cand.sum() < 20:
        return "no protrusion from the door plane (no handle found)"
    cpts = pts[cand]
    cpcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cpts))
    labels = np.asarray(cpcd.cluster_dbscan(eps=0.015, min_points=8))
    best, best_score, sizes = None, 0, []
    for lab in range(labels.max() + 1 if len(labels) else 0):
        m = labels == lab
        if m.sum() < 30:
            continue
        ab = np.column_stack([a[cand][m], b[cand][m]])
        ab_c = ab - ab.mean(axis=0)
        evals, evecs = np.linalg.eigh(ab_c.T @ ab_c / len(ab_c))
        e1 = evecs[:, 1]
        ext1 = np.ptp(ab_c @ e1)
        ext2 = np.ptp(ab_c @ evecs[:, 0])
        sizes.append(round(float(ext1), 3))
        ok = (handle_length_range[0] <= ext1 <= handle_length_range[1] + 0.03
              and ext2 <= 0.07 and ext1 > 1.8 * ext2)
        if ok and m.sum() > best_score:
            best, best_score = (m, e1), int(m.sum())
    if best is None:
        return f"no handle-sized cluster on the door (cluster extents {sizes[:6]} m)"
    m, e1 = best
    hp = cpts[m]
    d1 = _unit(e1[0] * u + e1[1] * v)
    e2 = np.cross(n, d1)
    s = (hp - p0) @ d1
    q = (hp - p0) @ e2
    h = (hp - p0) @ n

    # ---- 5. which end is the pivot: the stem's points lie closer to the door
    s_lo, s_hi = np.percentile(s, 1.0), np.percentile(s, 99.0)
    span = s_hi - s_lo
    end_lo = s < s_lo + 0.25 * span
    end_hi = s > s_hi - 0.25 * span
    h_cue = float(np.mean(h[end_lo]) - np.mean(h[end_hi]))  # < 0: the low-s end is the stem
    a_mid = float(np.mean((hp - p0) @ u))
    # prior: the pivot end is nearer to the door's nearer vertical edge (the free edge)
    edge_sign = -1.0 if (a_mid - a_lo) < (a_hi - a_mid) else 1.0  # +1: free edge at +u
    lo_end_a = float(np.dot(d1, u)) * -1.0  # moving toward low s moves along u by this sign
    edge_cue = lo_end_a * edge_sign  # > 0: the low-s end points toward the free edge
    pivot_low = h_cue < 0 if abs(h_cue) > 0.004 else edge_cue > 0
    cues_agree = (h_cue < 0) == (edge_cue > 0)
    if not pivot_low:  # orient so that s grows from the pivot toward the tip
        d1, e2, s, q = -d1, -e2, -s, -q
        s_lo, s_hi = -s_hi, -s_lo
    # ---- refine the bar's direction on the bar-only part (away from the stem and the tip):
    # its visible surface is symmetric along the bar, so the in-plane slope is unbiased.
    span = s_hi - s_lo
    bar = _bar_part(s, s_lo, s_hi)
    if bar.sum() >= 20:
        k = np.polyfit(s[bar], q[bar], 1)[0]
        if abs(k) < 0.3:
            d1 = _unit(d1 + k * e2)
            e2 = np.cross(n, d1)
            s = (hp - p0) @ d1
            q = (hp - p0) @ e2
            s_lo, s_hi = np.percentile(s, 1.0), np.percentile(s, 99.0)
            span = s_hi - s_lo
            bar = _bar_part(s, s_lo, s_hi)
    # ---- bar cross-section: circle fit -> the bar's axis (standoff from the door) and radius
    circ = _fit_circle(q[bar], h[bar]) if bar.sum() >= 8 else None
    if circ is not None and 0.004 <= circ[2] <= 0.025 and 0.0 < circ[1] < protrusion[1]:
        q_c, h_c, radius = circ
        fit_ok = True
    else:  # fallback: the bar's front surface minus a typical radius
        radius = 0.01
        q_c = float(np.median(q[bar])) if bar.any() else float(np.median(q))
        h_c = float(np.percentile(h[bar] if bar.any() else h, 95)) - radius
        fit_ok = False
    # ---- the pivot: the stem's axis. Its visible far side is the extreme at the pivot end.
    stem = (h < h_c - radius - 0.004) & (s < s_lo + min(0.035, 0.35 * span))
    s_pivot = float(np.percentile(s, 0.5)) + radius
    if stem.sum() >= 15:
        sc = _fit_circle(s[stem], q[stem])
        if sc is not None and 0.004 <= sc[2] <= 0.03 and abs(sc[0] - s_pivot) < 0.012:
            s_pivot = sc[0]
    s_tip = float(np.percentile(s, 99.5))
    length = s_tip - s_pivot
    pivot = p0 + s_pivot * d1 + q_c * e2 + h_c * n
    # ---- is an end hidden behind something nearer (e.g. the arm)?
    with np.errstate(invalid="ignore"):  # anything well in front of the handle's zone
        occluder = (((P - p0) @ n) > protrusion[1] + 0.02).reshape(H, W)
    occ = _occluded(occluder, pix[cand][m])
    tip_occluded = bool(np.any(occ & (s > s_tip - 0.015)))
    pivot_occluded = bool(np.any(occ & (s < s_lo + 0.02)))

    # ---- 6. the hinge: the door edge farther from the pivot
    a_p = float((pivot - p0) @ u)
    b_p = float((pivot - p0) @ v)
    a_hinge = a_lo if abs(a_p - a_lo) > abs(a_p - a_hi) else a_hi
    hinge_point = p0 + a_hinge * u + b_p * v
    width = a_hi - a_lo
    # is the hinge edge cut by the image border?  (then the hinge is only a bound)
    edge_pix = pix[inl][np.abs(a[inl] - a_hinge) < 0.01]
    cols = edge_pix % W
    clipped = bool(np.any((cols <= 1) | (cols >= W - 2)))

    conf = min(1.0, len(hp) / 300.0)
    conf *= 1.0 if fit_ok else 0.6
    conf *= 1.0 if cues_agree else 0.6
    conf *= 1.0 if handle_length_range[0] <= length <= handle_length_range[1] else 0.5
    conf *= 0.5 if clipped else 1.0
    conf *= 0.7 if tip_occluded else 1.0  # the length is then only a lower bound
    conf *= 0.4 if pivot_occluded else 1.0
    handle = HandleEstimate(pivot=pivot, axis=n.copy(), bar_dir=d1, length=float(length),
                            radius=float(radius), confidence=float(conf), n_points=int(len(hp)),
                            tip_occluded=tip_occluded)
    door = DoorEstimate(normal=n.copy(), point=p0.copy(), hinge_point=hinge_point,
                        hinge_axis=v.copy(), width=float(width), n_inliers=n_inliers)
    return handle, door


class DetectHandle(Skill):
    """Skill plug-in: capture a depth frame and detect the door handle and the door's hinge."""

    name = "detect_handle"
    description = "Detect the lever handle and the door plane/hinge in the head camera's depth."
    params = (
        Param("handle", "HandleEstimate", "out", "the lever's pivot, axis, direction and size"),
        Param("door", "DoorEstimate", "out", "the door's front-face plane and hinge line"),
    )

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        backend = self.ctx.backend
        frame = backend.camera.capture(backend.time)
        base = getattr(backend, "robot_base", None)
        t0 = time.perf_counter()
        out = detect_handle(frame, None if base is None else np.asarray(base, float))
        dt = time.perf_counter() - t0
        if isinstance(out, str):
            return SkillResult.failure(out, detect_s=round(dt, 4))
        handle, door = out
        res = SkillResult.success(handle=handle, door=door)
        res.info = {"detect_s": round(dt, 4), "handle": handle.to_log(), "door": door.to_log()}
        return res
