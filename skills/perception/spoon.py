"""Spoon-in-a-bowl detection from one RGB-D frame (thesis ch. 4).

Pipeline (geometry, with colour only to tell the spoon from the bowl it lies in):

1. table = the highest large horizontal RANSAC plane; objects = points 4 mm - 30 cm above it;
2. bowl = Hough circles (no known radius: 3-15 cm searched) on a top-down height image of the
   objects, checked by the height of its rim;
3. rod candidates = object points not of the bowl's colour, clustered (DBSCAN); each cluster
   gets a 3-D line RANSAC fit (the cylinder's axis) and is kept when long and thin;
4. the spoon = the rod candidate enclosed by the bowl (part of it inside the rim circle, seen
   from above); other rods (pens, markers) are rejected as false positives;
5. the grasp: approach parallel to the table, normal to the vertical plane through the axis.
"""

from __future__ import annotations

import time
from typing import Any

import cv2
import numpy as np
import open3d as o3d

from adl_exec.skill import Param, Skill, SkillResult
from skills.perception.cloud import (
    pixel_points,
    plane_heights,
    ransac_planes,
    refine_plane,
    strided_pixels,
    unit,
)
from skills.perception.types import BowlEstimate, SpoonEstimate
from skills.sim.camera import Frame

CELL = 0.0025  # m, top-down height image resolution
MAX_RIM = 0.15  # m, the tallest bowl rim (the height image's range)
PARTIAL_COVERAGE = 0.3  # a partly visible rim: at least this fraction of its circumference
SPLIT_COLOUR = 0.06  # colour-feature distance that tells two objects apart (as bowl vs. rest)


def _table(pts: np.ndarray, seed: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The highest horizontal plane among the large ones (the floor may be in view too)."""
    planes = [(c, n if n[2] > 0 else -n, k)
              for c, n, k in ransac_planes(pts, 0.0, 0.008, n_planes=3, min_inliers=300,
                                           seed=seed)
              if abs(n[2]) > 0.99]
    if not planes:
        return None
    k_max = max(k for *_, k in planes)
    c, n, _ = max((pl for pl in planes if pl[2] >= 0.3 * k_max), key=lambda pl: pl[0][2])
    return refine_plane(pts, c, n, (0.012, 0.006))


def _height_image(ab: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Max height per CELL in the table's (a, b) coordinates: (uint8 image, origin)."""
    lo = ab.min(axis=0) - 0.02
    ij = np.floor((ab - lo) / CELL).astype(int)
    shape = ij.max(axis=0) + 3
    img = np.zeros((shape[1], shape[0]), np.float32)
    np.maximum.at(img, (ij[:, 1], ij[:, 0]), h.astype(np.float32))
    img = cv2.morphologyEx(img, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    return np.clip(img / 0.15 * 255, 0, 255).astype(np.uint8), lo


def _find_bowl(ab: np.ndarray, h: np.ndarray, partial: bool = False,
               ) -> tuple[np.ndarray, float, float] | None:
    """Hough circles on the height image; the bowl = the circle with the most rim support.

    ``partial``: the fallback for a bowl only partly in view (e.g. half of it in a projector
    shadow cast by the arm): the classic, more tolerant Hough transform on the points below
    MAX_RIM (taller things, like a hovering gripper, are no bowl), and a rim seen over at least
    PARTIAL_COVERAGE of its circumference.
    """
    if partial:
        low = h < MAX_RIM
        ab, h = ab[low], h[low]
    img, lo = _height_image(ab, h)
    img = cv2.medianBlur(img, 5)
    if partial:
        circles = cv2.HoughCircles(img, cv2.HOUGH_GRADIENT, dp=1.0, minDist=0.05 / CELL,
                                   param1=60, param2=10, minRadius=int(0.03 / CELL),
                                   maxRadius=int(0.15 / CELL))
    else:
        circles = cv2.HoughCircles(img, cv2.HOUGH_GRADIENT_ALT, dp=1.5, minDist=0.05 / CELL,
                                   param1=60, param2=0.7, minRadius=int(0.03 / CELL),
                                   maxRadius=int(0.15 / CELL))
    min_cov = PARTIAL_COVERAGE if partial else 0.6
    if circles is None:
        return None
    best, best_score = None, 0.0
    for cx, cy, r in circles[0]:
        c = lo + (np.array([cx, cy]) + 0.5) * CELL
        rad = float(r) * CELL
        dr = np.linalg.norm(ab - c, axis=1)
        ring = np.abs(dr - rad) < 0.01
        if ring.sum() < 50:
            continue
        rim_h = float(np.percentile(h[ring], 90))
        inside = dr < rad
        # a bowl: a raised rim all round (angular coverage) enclosing lower points
        ang = np.arctan2(*(ab[ring] - c).T[::-1])
        coverage = len(np.unique(np.floor((ang + np.pi) / (np.pi / 18)))) / 36.0
        if rim_h < 0.02 or rim_h > MAX_RIM or coverage < min_cov or inside.sum() < 50:
            continue
        score = coverage * ring.sum()
        if score > best_score:
            best, best_score = (c, rad, rim_h), score
    return best


def _rgb_feature(rgb: np.ndarray) -> np.ndarray:
    """Colour with shading divided out: chromaticity plus log-brightness (scaled)."""
    x = rgb.astype(np.float32) + 1.0
    s = x.sum(axis=1, keepdims=True)
    return np.column_stack([x / s, 0.15 * np.log(s[:, 0])])


def _line_ransac(pts: np.ndarray, rng: np.random.Generator, tol: float,
                 iters: int = 60) -> np.ndarray:
    """Inlier mask of the best 3-D line (cylinder axis) through ``pts``."""
    best = np.zeros(len(pts), bool)
    for _ in range(iters):
        i, j = rng.choice(len(pts), 2, replace=False)
        d = pts[j] - pts[i]
        nd = np.linalg.norm(d)
        if nd < 0.02:
            continue
        d /= nd
        r = pts - pts[i]
        dist = np.linalg.norm(r - np.outer(r @ d, d), axis=1)
        inl = dist < tol
        if inl.sum() > best.sum():
            best = inl
    return best


def _rod_fit(pts: np.ndarray, view: np.ndarray) -> dict | None:
    """PCA of a rod's inlier surface points: axis, extent, radius, and its axis line (the
    visible surface's centre line shifted away from the camera by ~0.7 radius)."""
    c = pts.mean(axis=0)
    X = pts - c
    evals, evecs = np.linalg.eigh(X.T @ X / len(X))
    d = evecs[:, 2]
    s = X @ d
    perp = X - np.outer(s, d)
    w = perp - np.outer(perp @ view, view)  # across the rod, as seen by the camera
    width = np.percentile(np.linalg.norm(w, axis=1), 95)
    radius = float(np.clip(width, 0.002, 0.02))
    v = view - (view @ d) * d
    v = v / max(np.linalg.norm(v), 1e-9)
    axis_pt = c + 0.7 * radius * v
    return {"centre": axis_pt, "dir": d, "s_lo": float(np.percentile(s, 0.5)),
            "s_hi": float(np.percentile(s, 99.5)), "radius": radius,
            "thickness": float(np.sqrt(evals[1]))}


def _rod_candidate(pts: np.ndarray, rng: np.random.Generator,
                   cam: np.ndarray) -> tuple[dict | None, np.ndarray]:
    """The line-RANSAC rod fit of one cluster: (fit or None, its inlier points)."""
    inl = _line_ransac(pts, rng, tol=0.006)
    if inl.sum() < 12:
        return None, pts[inl]
    rp = pts[inl]
    return _rod_fit(rp, unit(rp.mean(axis=0) - cam)), rp


def _colour_split(pts: np.ndarray, feat: np.ndarray, seed: int) -> list[np.ndarray] | None:
    """Split a cluster into its colour groups (2-means on the chromaticity -- shading divided
    out, brightness ignored -- when the two means are SPLIT_COLOUR apart), each re-clustered
    in space; None when it is one colour."""
    if len(pts) < 30:
        return None
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 1e-4)
    cv2.setRNGSeed(seed)
    _, lab, centres = cv2.kmeans(feat[:, :3].astype(np.float32), 2, None, crit, 3,
                                 cv2.KMEANS_PP_CENTERS)
    lab = lab.ravel()
    if np.linalg.norm(centres[0] - centres[1]) < SPLIT_COLOUR or min(np.bincount(lab,
                                                                             minlength=2)) < 8:
        return None
    parts = []
    for k in (0, 1):
        sel = np.flatnonzero(lab == k)
        sub = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts[sel]))
        sl = np.asarray(sub.cluster_dbscan(eps=0.012, min_points=4))
        parts.extend(sel[sl == j] for j in range(sl.max() + 1 if len(sl) else 0))
    return parts


def detect_spoon_in_bowl(
    frame: Frame, *, rod_length=(0.06, 0.30), max_radius: float = 0.015, seed: int = 0,
) -> tuple[SpoonEstimate, BowlEstimate] | str:
    """Find the bowl and the spoon it encloses.  Returns (spoon, bowl) or a reason string."""
    rng = np.random.default_rng(seed)
    sub = strided_pixels(frame, 4)
    if len(sub) < 1000:
        return f"too few depth points ({len(sub)})"
    plane = _table(pixel_points(frame, sub), seed)
    if plane is None:
        return "no table (horizontal plane) in view"
    p0, n = plane
    hh = plane_heights(frame, p0, n).reshape(-1)
    with np.errstate(invalid="ignore"):
        opix = np.flatnonzero((hh > 0.004) & (hh < 0.30))
    if len(opix) < 100:
        return "nothing on the table"
    opts, oh = pixel_points(frame, opix), hh[opix]
    e1 = unit(np.cross(n, [0.0, 1.0, 0.0]) if abs(n[1]) < 0.9 else np.cross(n, [1.0, 0, 0]))
    e2 = np.cross(n, e1)
    ab = np.column_stack([(opts - p0) @ e1, (opts - p0) @ e2])
    bowl = _find_bowl(ab, oh)
    if bowl is None:
        bowl = _find_bowl(ab, oh, partial=True)
    if bowl is None:
        return "no bowl (no rim circle) on the table"
    c_ab, rad, rim_h = bowl
    bowl_centre = p0 + c_ab[0] * e1 + c_ab[1] * e2 + rim_h * n
    # ---- colour: the bowl's colour from its rim ring; candidates = other colours
    rgb = frame.rgb.reshape(-1, 3)[opix]
    feat = _rgb_feature(rgb)
    dr = np.linalg.norm(ab - c_ab, axis=1)
    ring = (np.abs(dr - rad) < 0.006) & (oh > 0.6 * rim_h)
    bowl_col = np.median(feat[ring], axis=0)
    cdist = np.linalg.norm(feat - bowl_col, axis=1)
    cand = cdist > 0.06
    if cand.sum() < 30:
        return "no spoon: nothing but the bowl on the table"
    cpts = opts[cand]
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cpts))
    pcd.colors = o3d.utility.Vector3dVector(rgb[cand].astype(np.float64) / 255.0)
    down, _, idx = pcd.voxel_down_sample_and_trace(0.004, pcd.get_min_bound() - 0.01,
                                                   pcd.get_max_bound() + 0.01)
    dpts = np.asarray(down.points)
    dfeat = _rgb_feature(np.asarray(down.colors) * 255.0)
    labels = np.asarray(down.cluster_dbscan(eps=0.012, min_points=4))
    cam = frame.T_world_cam[:3, 3]
    rods, rejected = [], 0
    clusters = [np.flatnonzero(labels == lab)
                for lab in range(labels.max() + 1 if len(labels) else 0)]
    while clusters:
        m = clusters.pop(0)
        if len(m) < 15:
            continue
        fit, rp = _rod_candidate(dpts[m], rng, cam)
        rod_like = fit is not None and (rod_length[0] <= fit["s_hi"] - fit["s_lo"]
                                        <= rod_length[1]) and fit["radius"] <= max_radius
        if not rod_like or len(rp) < 0.6 * len(m):
            # not (only) a rod: a rod touching things of another colour (a spoon on food)
            # -- split by colour, and try each part on its own
            parts = _colour_split(dpts[m], dfeat[m], seed)
            if parts is not None:
                clusters.extend(m[q] for q in parts)
                continue
        if not rod_like:
            continue
        # enclosure by the bowl (seen from above): some of the rod inside the rim circle
        rab = np.column_stack([(rp - p0) @ e1, (rp - p0) @ e2])
        inside = np.linalg.norm(rab - c_ab, axis=1) < rad * 0.95
        if inside.mean() < 0.15:
            rejected += 1
            continue
        rods.append((inside.mean() * len(rp), fit, rp))
    if not rods:
        return (f"no spoon in the bowl ({rejected} rod-like object(s) outside it rejected)")
    _, fit, rp = max(rods, key=lambda r: r[0])
    d = fit["dir"]
    ends = [fit["centre"] + fit["s_lo"] * d, fit["centre"] + fit["s_hi"] * d]
    out = [np.linalg.norm(((e - p0) @ np.column_stack([e1, e2])) - c_ab) for e in ends]
    if out[0] > out[1]:  # the axis points from the scoop (inside) to the free end (outside)
        d, ends = -d, ends[::-1]
    end = ends[1]
    # the free end: refine on full-resolution candidate points near the rod's axis
    r = cpts - fit["centre"]
    near = np.linalg.norm(r - np.outer(r @ d, d), axis=1) < 2.5 * fit["radius"] + 0.003
    if near.sum() > 20:
        s_full = r[near] @ d
        end = fit["centre"] + float(np.percentile(s_full, 99.7)) * d
    point = end - 0.03 * d
    approach = np.cross(n, d)
    approach = unit(approach - (approach @ n) * n)
    if approach @ (point - cam) < 0:  # approach from the camera's side
        approach = -approach
    closing = np.cross(d, approach)
    length = float(np.linalg.norm(end - ends[0]))
    conf = min(1.0, len(rp) / 60.0) * (0.6 if rejected and len(rods) > 1 else 1.0)
    spoon = SpoonEstimate(point=point, axis=d, end=end, approach=approach, closing=closing,
                          radius=fit["radius"], length=length, confidence=float(conf),
                          n_points=int(len(rp)), rejected=rejected)
    bowl_est = BowlEstimate(centre=bowl_centre, radius=rad, normal=n.copy(), confidence=1.0)
    return spoon, bowl_est


class DetectSpoonInBowl(Skill):
    """Skill plug-in: capture an RGB-D frame and detect the spoon lying in the bowl."""

    name = "detect_spoon_in_bowl"
    description = "Detect the bowl (Hough circles) and the spoon it encloses (rod RANSAC)."
    params = (
        Param("spoon", "SpoonEstimate", "out", "the spoon's axis, grasp point and approach"),
        Param("bowl", "BowlEstimate", "out", "the bowl's rim circle"),
    )

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        backend = self.ctx.backend
        frame = backend.camera.capture(backend.time)
        t0 = time.perf_counter()
        out = detect_spoon_in_bowl(frame)
        dt = time.perf_counter() - t0
        if isinstance(out, str):
            return SkillResult.failure(out, detect_s=round(dt, 4))
        spoon, bowl = out
        res = SkillResult.success(spoon=spoon, bowl=bowl)
        res.info = {"detect_s": round(dt, 4), "spoon": spoon.to_log(), "bowl": bowl.to_log()}
        return res
