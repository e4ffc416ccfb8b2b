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
import math
import time
from dataclasses import dataclass
from typing import Any, ClassVar

import cv2
import numpy as np
import open3d as o3d

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.perception.cloud import (
    curvature_edges,
    depth_edges,
    organized_normals,
    pixel_points,
    plane_heights,
    ransac_planes,
    refine_plane,
    strided_pixels,
)
from skills.perception.frame import Frame, camera_rays
from skills.perception.types import DoorEstimate, HandleEstimate

UP = np.array([0.0, 0.0, 1.0])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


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

def _lever_pose(hp, m, e1, bpix, dist_img, p0, n, u, v, a_lo, a_hi, protrusion):
    """Pivot, bar direction, length and radius of a lever from its cluster (thesis 3.5 + fits).

    PCA of the cluster in the door plane gives the bar's line; the pivot end is the end with
    the stem (closer to the door); a circle fit of the bar's cross-section gives its standoff
    and radius; the stem's far side gives the pivot along the bar.
    """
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
        occluder = dist_img > protrusion[1] + 0.02
    occ = _occluded(occluder, bpix[m])
    tip_occluded = bool(np.any(occ & (s > s_tip - 0.015)))
    pivot_occluded = bool(np.any(occ & (s < s_lo + 0.02)))

    return {"pivot": pivot, "bar_dir": d1, "length": float(length), "radius": float(radius),
            "fit_ok": fit_ok, "cues_agree": cues_agree, "tip_occluded": tip_occluded,
            "pivot_occluded": pivot_occluded}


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
        to_robot = _unit((base - c) * np.array([1.0, 1.0, 0.0]))
        if abs(n[2]) < 0.25 and np.dot(n, to_robot) > 0.5 and k > 200:
            plane = (c, n)
            break
    if plane is None:
        return "no vertical plane facing the robot (no door in view)"
    p0, n = refine_plane(pts, *plane, (plane_threshold * 1.5, plane_threshold))
    inl = np.abs((pts - p0) @ n) < plane_threshold
    v = _unit(UP - np.dot(UP, n) * n)  # in-plane up
    u = np.cross(v, n)  # in-plane horizontal
    a = (pts[inl] - p0) @ u
    b = (pts[inl] - p0) @ v
    a_lo, a_hi = _largest_run(a, 0.01, 0.10)
    b_lo, b_hi = float(np.percentile(b, 0.1)), float(np.percentile(b, 99.9))
    return _Door(p0, n, u, v, a_lo, a_hi, b_lo, b_hi, int(inl.sum() * 9), pix[inl], a)


def _edge_segments(frame: Frame, band: np.ndarray, crop: tuple[int, int, int, int],
                   max_len_px: float) -> np.ndarray:
    """Probabilistic Hough segments (x1, y1, x2, y2, full-image px) on the 3-D edges near the
    protrusion band: depth discontinuities plus Canny on the 8-neighbour normal images."""
    r0, r1, c0, c1 = crop
    depth = frame.depth[r0:r1, c0:c1]
    Pc = camera_rays(frame.K, frame.height, frame.width)[r0:r1, c0:c1] * depth[:, :, None]
    normals = organized_normals(Pc.astype(np.float32))
    edges = depth_edges(depth) | curvature_edges(normals)
    near = cv2.dilate(band[r0:r1, c0:c1].astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    img = ((edges & near) * 255).astype(np.uint8)
    segs = cv2.HoughLinesP(img, 1, np.pi / 180, threshold=10, minLineLength=10, maxLineGap=3)
    if segs is None:
        return np.zeros((0, 4))
    segs = segs.reshape(-1, 4).astype(float) + [c0, r0, c0, r0]
    lengths = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1])
    return segs[lengths <= max_len_px]  # long lines are door edges, not a handle


def _parallel_pairs(segs: np.ndarray, gap_px: tuple[float, float],
                    max_angle_deg: float = 6.0) -> list[tuple[float, np.ndarray]]:
    """Pairs of near-parallel segments a bar's width apart: (overlap px, midpoint px)."""
    out = []
    d = segs[:, 2:] - segs[:, :2]
    ln = np.linalg.norm(d, axis=1)
    t = d / ln[:, None]
    for i in range(len(segs)):
        for j in range(i + 1, len(segs)):
            if abs(float(t[i] @ t[j])) < math.cos(math.radians(max_angle_deg)):
                continue
            nrm = np.array([-t[i][1], t[i][0]])
            mid_j = (segs[j, :2] + segs[j, 2:]) / 2
            gap = abs(float((mid_j - segs[i, :2]) @ nrm))
            if not gap_px[0] <= gap <= gap_px[1]:
                continue
            s = sorted([0.0, float(ln[i])])
            pj = [float((segs[j, :2] - segs[i, :2]) @ t[i]), float((segs[j, 2:] - segs[i, :2])
                                                                   @ t[i])]
            overlap = min(s[1], max(pj)) - max(s[0], min(pj))
            if overlap > 0.5 * min(ln[i], ln[j]):
                mid = (segs[i, :2] + segs[i, 2:] + segs[j, :2] + segs[j, 2:]) / 4
                out.append((overlap, mid))
    return out


def _fit_sphere(pts: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Algebraic least-squares sphere: (centre, radius)."""
    if len(pts) < 20:
        return None
    A = np.column_stack([2 * pts, np.ones(len(pts))])
    b = (pts * pts).sum(axis=1)
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    c = sol[:3]
    r2 = sol[3] + c @ c
    if r2 <= 0:
        return None
    return c, float(np.sqrt(r2))


def _knob_pose(hp: np.ndarray, p0: np.ndarray, n: np.ndarray) -> dict | None:
    """A ball knob's centre from a sphere fit of its cap (points well in front of the stem)."""
    h = (hp - p0) @ n
    cap = hp[h > h.max() - 0.03]
    fit = _fit_sphere(cap)
    if fit is None:
        return None
    c, r = fit
    for _ in range(2):  # drop stragglers (stem, rosette edges) and refit
        keep = np.abs(np.linalg.norm(cap - c, axis=1) - r) < 0.004
        if keep.sum() < 20:
            break
        fit = _fit_sphere(cap[keep])
        if fit is None:
            return None
        c, r = fit
    # a knob's cap, not the stub of a lever whose bar is hidden (its stem and bar root fit a
    # ~1.4 cm sphere; ball knobs fit 2-3 cm)
    if not 0.019 <= r <= 0.05:
        return None
    return {"pivot": c, "radius": r, "n_points": int(len(cap))}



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
