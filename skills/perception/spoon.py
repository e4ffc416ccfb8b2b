"""Spoon-in-a-bowl detection from one RGB-D frame (thesis ch. 4).

Pipeline (geometry, with colour only to tell the spoon from the bowl it lies in):

1. table = the highest large horizontal RANSAC plane; objects = points 4 mm - 30 cm above it;
2. bowl = Hough circles (no known radius: 3-15 cm searched) on a top-down height image of the
   objects, checked by the height of its rim, then refined by a least-squares circle through
   the bowl-coloured points on the rim's top (the Hough grid is a few mm coarse);
3. rod candidates = object points not of the bowl's colour, clustered (DBSCAN); each cluster
   gets a 3-D line RANSAC fit (the cylinder's axis) and is kept when long and thin and it has
   a handle: a run along the axis where the cluster is no wider than the rod (a line across a
   heap of food pieces has none; a spoon's scoop ends it).  The axis is refitted on the
   handle alone, so the scoop's rim and floor do not tilt it;
4. the spoon = the rod candidate enclosed by the bowl (part of it inside the rim circle, seen
   from above) whose handle reaches over the rim; other rods (pens, markers) are rejected as
   false positives, and runs inside the rim alone (a row of food) are no spoon;
5. the free end: the furthest of the rod-coloured points along the axis that continue without
   a gap (something further along the same line is not the handle);
6. the grasp: approach parallel to the table, normal to the vertical plane through the axis.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, ClassVar

import cv2
import numpy as np
import open3d as o3d

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.perception.cloud import (
    pixel_points,
    plane_heights,
    ransac_planes,
    refine_plane,
    strided_pixels,
    unit,
)
from skills.perception.frame import Frame
from skills.perception.types import BowlEstimate, SpoonEstimate


@dataclass(frozen=True)
class SpoonParams:
    """detect_spoon_in_bowl's tuning (``skill_params: {detect_spoon_in_bowl: {...}}``)."""

    cell_m: float = 0.0025   # m, top-down height image resolution
    max_rim_m: float = 0.15   # m, the tallest bowl rim (the height image's range)
    full_coverage: float = 0.6   # a rim in full view: at least this fraction of it seen
    partial_coverage: float = 0.3   # a partly visible rim: at least this fraction of it
    split_colour: float = 0.06   # colour-feature distance that tells two objects apart
    rim_top_m: float = 0.004   # m, the rim's top: points this close below its height
    rim_max_shift_m: float = 0.03   # m, the refined rim circle is this close to the Hough one
    rim_rms_m: float = 0.003   # m, the refined rim circle's RMS residual
    bin_m: float = 0.008   # m, bins along a rod candidate's axis of its width profile
    tube_m: float = 0.03   # m, the width profile looks this far from the axis
    narrow: float = 1.5   # a handle bin is at most this x the rod's diameter (+ 2 mm) wide
    trim_m: float = 0.004   # m, the handle run's ends left out of the axis refit
    rod_colour: float = 0.1   # chromaticity distance of the rod's points from its median
    end_gap_m: float = 0.006   # m, a gap along the axis this long ends the rod
    handle_run: float = 0.75   # a rod's narrow run is at least this x the shortest rod
    over_rim: float = 1.05   # the handle run reaches this x the rim radius from the centre
    rod_length_m: tuple[float, float] = (0.06, 0.30)   # the spoon's plausible lengths
    max_radius_m: float = 0.015                        # its thickest rod radius
    seed: int = 0                                      # RANSAC's draws


DEFAULTS = SpoonParams()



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


def _height_image(ab: np.ndarray, h: np.ndarray,
                  p: SpoonParams = DEFAULTS) -> tuple[np.ndarray, np.ndarray]:
    """Max height per p.cell_m in the table's (a, b) coordinates: (uint8 image, origin)."""
    lo = ab.min(axis=0) - 0.02
    ij = np.floor((ab - lo) / p.cell_m).astype(int)
    shape = ij.max(axis=0) + 3
    img = np.zeros((shape[1], shape[0]), np.float32)
    np.maximum.at(img, (ij[:, 1], ij[:, 0]), h.astype(np.float32))
    img = cv2.morphologyEx(img, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    return np.clip(img / 0.15 * 255, 0, 255).astype(np.uint8), lo


def _find_bowl(ab: np.ndarray, h: np.ndarray, partial: bool = False,
               p: SpoonParams = DEFAULTS) -> tuple[np.ndarray, float, float] | None:
    """Hough circles on the height image; the bowl = the circle with the most rim support.

    ``partial``: the fallback for a bowl only partly in view (e.g. half of it in a projector
    shadow cast by the arm): the classic, more tolerant Hough transform on the points below
    p.max_rim_m (taller things, like a hovering gripper, are no bowl), and a rim seen over at least
    p.partial_coverage of its circumference.
    """
    if partial:
        low = h < p.max_rim_m
        ab, h = ab[low], h[low]
    img, lo = _height_image(ab, h, p=p)
    img = cv2.medianBlur(img, 5)
    if partial:
        circles = cv2.HoughCircles(img, cv2.HOUGH_GRADIENT, dp=1.0, minDist=0.05 / p.cell_m,
                                   param1=60, param2=10, minRadius=int(0.03 / p.cell_m),
                                   maxRadius=int(0.15 / p.cell_m))
    else:
        circles = cv2.HoughCircles(img, cv2.HOUGH_GRADIENT_ALT, dp=1.5, minDist=0.05 / p.cell_m,
                                   param1=60, param2=0.7, minRadius=int(0.03 / p.cell_m),
                                   maxRadius=int(0.15 / p.cell_m))
    min_cov = p.partial_coverage if partial else p.full_coverage
    if circles is None:
        return None
    best, best_score = None, 0.0
    for cx, cy, r in circles[0]:
        c = lo + (np.array([cx, cy]) + 0.5) * p.cell_m
        rad = float(r) * p.cell_m
        dr = np.linalg.norm(ab - c, axis=1)
        ring = np.abs(dr - rad) < 0.01
        if ring.sum() < 50:
            continue
        rim_h = float(np.percentile(h[ring], 90))
        inside = dr < rad
        # a bowl: a raised rim all round (angular coverage) enclosing lower points
        ang = np.arctan2(*(ab[ring] - c).T[::-1])
        coverage = len(np.unique(np.floor((ang + np.pi) / (np.pi / 18)))) / 36.0
        if rim_h < 0.02 or rim_h > p.max_rim_m or coverage < min_cov or inside.sum() < 50:
            continue
        score = coverage * ring.sum()
        if score > best_score:
            best, best_score = (c, rad, rim_h), score
    return best


def _circle_lsq(P: np.ndarray) -> tuple[np.ndarray, float]:
    """Algebraic (Kasa) least-squares circle through 2-D points: (centre, radius)."""
    A = np.column_stack([2 * P, np.ones(len(P))])
    x = np.linalg.lstsq(A, (P ** 2).sum(axis=1), rcond=None)[0]
    return x[:2], float(np.sqrt(max(x[2] + x[:2] @ x[:2], 0.0)))


def _refine_rim(ab: np.ndarray, h: np.ndarray, bowl_coloured: np.ndarray, c: np.ndarray,
                rad: float, rim_h: float, min_cov: float,
                p: SpoonParams = DEFAULTS) -> tuple[np.ndarray, float, float]:
    """The rim circle refined from the Hough one (a few mm coarse on its p.cell_m grid, and at
    times on the food heap's edge inside the rim): a least-squares circle through the
    bowl-coloured points on the rim's top (within p.rim_top_m of its height), in shrinking bands
    round the circle.  Its radius is that of the rim top's centre line.  The Hough circle stays
    unless the refit is supported all round (``min_cov`` of the circumference), fits within
    p.rim_rms_m, and moved at most p.rim_max_shift_m."""
    c1, r1, top = c, rad, rim_h
    for tol in (0.015, 0.010, 0.006, 0.004):
        band = (np.abs(np.linalg.norm(ab - c1, axis=1) - r1) < tol) & bowl_coloured
        if band.sum() < 50:
            return c, rad, rim_h
        top = float(np.percentile(h[band], 95))
        sel = band & (h > top - p.rim_top_m)
        if sel.sum() < 30:
            return c, rad, rim_h
        c1, r1 = _circle_lsq(ab[sel])
    q = ab[sel] - c1
    rms = float(np.sqrt(np.mean((np.linalg.norm(q, axis=1) - r1) ** 2)))
    ang = np.arctan2(q[:, 1], q[:, 0])
    coverage = len(np.unique(np.floor((ang + np.pi) / (np.pi / 18)))) / 36.0
    if (coverage < min_cov or rms > p.rim_rms_m or np.linalg.norm(c1 - c) > p.rim_max_shift_m
            or abs(r1 - rad) > p.rim_max_shift_m):
        return c, rad, rim_h
    return c1, r1, top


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


def _handle_run(pts: np.ndarray, fit: dict, cam: np.ndarray,
                min_len: float, p: SpoonParams = DEFAULTS) -> tuple[np.ndarray, np.ndarray] | None:
    """The handle of a rod candidate: the longest run along its axis where the cluster's
    cross-section (its width across the axis, as the camera sees it) is no wider than the rod
    itself.  A spoon's scoop (~4 cm wide) ends the run; a line fitted across a heap of food
    pieces finds no such run (the heap is wide all along it).  (A, B) = the run's ends on the
    axis, or None when it is shorter than ``min_len``."""
    d, c = fit["dir"], fit["centre"]
    X = pts - c
    s = X @ d
    perp = X - np.outer(s, d)
    w = perp @ unit(np.cross(d, unit(c - cam)))
    tube = np.linalg.norm(perp, axis=1) < p.tube_m
    lo = fit["s_lo"]
    nb = max(1, int(np.ceil((fit["s_hi"] - lo) / p.bin_m)))
    k = np.floor((s - lo) / p.bin_m).astype(int)
    ok = tube & (k >= 0) & (k < nb)
    wmin, wmax = np.full(nb, np.inf), np.full(nb, -np.inf)
    np.minimum.at(wmin, k[ok], w[ok])
    np.maximum.at(wmax, k[ok], w[ok])
    seen = np.isfinite(wmin)
    narrow = seen & (wmax - wmin < p.narrow * 2 * fit["radius"] + 0.002)
    best, run = (0, -1), None  # empty bins (an occluded bit) neither end nor extend a run
    for i in range(nb):
        if narrow[i]:
            run = (run[0], i) if run is not None else (i, i)
            if run[1] - run[0] > best[1] - best[0]:
                best = run
        elif seen[i]:
            run = None
    if (best[1] - best[0] + 1) * p.bin_m < min_len:
        return None
    return c + (lo + best[0] * p.bin_m) * d, c + (lo + (best[1] + 1) * p.bin_m) * d


def _refit_handle(pts: np.ndarray, fit: dict, run: tuple[np.ndarray, np.ndarray],
                  cam: np.ndarray, p: SpoonParams = DEFAULTS) -> tuple[dict, np.ndarray]:
    """The rod's axis refitted on its handle alone (the run, trimmed by p.trim_m at each end, so
    the scoop's back rim and floor do not tilt it): PCA of the points near the axis, twice."""
    rp = pts
    for _ in range(2):
        d, c = fit["dir"], fit["centre"]
        sa, sb = sorted(((run[0] - c) @ d, (run[1] - c) @ d))
        X = pts - c
        s = X @ d
        dist = np.linalg.norm(X - np.outer(s, d), axis=1)
        sel = (s > sa + p.trim_m) & (s < sb - p.trim_m) & (dist < 2 * fit["radius"] + 0.001)
        if sel.sum() < 12:
            break
        rp = pts[sel]
        fit = _rod_fit(rp, unit(rp.mean(axis=0) - cam))
    return fit, rp


def _rod_candidate(pts: np.ndarray, rng: np.random.Generator, cam: np.ndarray,
                   min_len: float, p: SpoonParams = DEFAULTS
                   ) -> tuple[dict | None, np.ndarray, tuple | None]:
    """The line-RANSAC rod fit of one cluster: (fit or None, its inlier points, its handle
    run or None).  With a handle run, the fit is the handle's alone."""
    inl = _line_ransac(pts, rng, tol=0.006)
    if inl.sum() < 12:
        return None, pts[inl], None
    rp = pts[inl]
    fit = _rod_fit(rp, unit(rp.mean(axis=0) - cam))
    run = _handle_run(pts, fit, cam, min_len, p=p)
    if run is None:
        return fit, rp, None
    hfit, _ = _refit_handle(pts, fit, run, cam, p=p)
    # the rod's extent stays the RANSAC inliers' (scoop side included); the axis the handle's
    X = rp - hfit["centre"]
    s = X @ hfit["dir"]
    hfit["s_lo"], hfit["s_hi"] = float(np.percentile(s, 0.5)), float(np.percentile(s, 99.5))
    return hfit, rp, run


def _colour_split(pts: np.ndarray, feat: np.ndarray, seed: int,
                  p: SpoonParams = DEFAULTS) -> list[np.ndarray] | None:
    """Split a cluster into its colour groups (2-means on the chromaticity -- shading divided
    out, brightness ignored -- when the two means are p.split_colour apart), each re-clustered
    in space; None when it is one colour."""
    if len(pts) < 30:
        return None
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 1e-4)
    cv2.setRNGSeed(seed)
    _, lab, centres = cv2.kmeans(feat[:, :3].astype(np.float32), 2, None, crit, 3,
                                 cv2.KMEANS_PP_CENTERS)
    lab = lab.ravel()
    if np.linalg.norm(centres[0] - centres[1]) < p.split_colour or min(np.bincount(lab,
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
    frame: Frame, params: SpoonParams = DEFAULTS,
) -> tuple[SpoonEstimate, BowlEstimate] | str:
    """Find the bowl and the spoon it encloses.  Returns (spoon, bowl) or a reason string."""
    p, rod_length, max_radius, seed = params, params.rod_length_m, params.max_radius_m, params.seed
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
    bowl, min_cov = _find_bowl(ab, oh, p=p), p.full_coverage
    if bowl is None:
        bowl, min_cov = _find_bowl(ab, oh, partial=True, p=p), p.partial_coverage
    if bowl is None:
        return "no bowl (no rim circle) on the table"
    c_ab, rad, rim_h = bowl
    # ---- colour: the bowl's colour from its rim ring; candidates = other colours
    rgb = frame.rgb.reshape(-1, 3)[opix]
    feat = _rgb_feature(rgb)
    dr = np.linalg.norm(ab - c_ab, axis=1)
    ring = (np.abs(dr - rad) < 0.006) & (oh > 0.6 * rim_h)
    bowl_col = np.median(feat[ring], axis=0)
    cdist = np.linalg.norm(feat - bowl_col, axis=1)
    c_ab, rad, rim_h = _refine_rim(ab, oh, cdist < p.split_colour, c_ab, rad, rim_h, min_cov, p=p)
    bowl_centre = p0 + c_ab[0] * e1 + c_ab[1] * e2 + rim_h * n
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
    rods, rejected, in_bowl = [], 0, 0
    clusters = [np.flatnonzero(labels == lab)
                for lab in range(labels.max() + 1 if len(labels) else 0)]
    while clusters:
        m = clusters.pop(0)
        if len(m) < 15:
            continue
        fit, rp, run = _rod_candidate(dpts[m], rng, cam, p.handle_run * rod_length[0], p=p)
        rod_like = fit is not None and (rod_length[0] <= fit["s_hi"] - fit["s_lo"]
                                        <= rod_length[1]) and fit["radius"] <= max_radius
        if not rod_like or len(rp) < 0.6 * len(m):
            # not (only) a rod: a rod touching things of another colour (a spoon on food)
            # -- split by colour, and try each part on its own
            parts = _colour_split(dpts[m], dfeat[m], seed, p=p)
            if parts is not None:
                clusters.extend(m[q] for q in parts)
                continue
        if not rod_like or run is None:  # no handle: e.g. a line across a heap of food
            continue
        # enclosure by the bowl (seen from above): some of the rod inside the rim circle
        rab = np.column_stack([(rp - p0) @ e1, (rp - p0) @ e2])
        inside = np.linalg.norm(rab - c_ab, axis=1) < rad * 0.95
        if inside.mean() < 0.15:
            rejected += 1
            continue
        # ... and its handle over the rim: a narrow run inside the rim alone is no spoon
        # (a row of food pieces can look like a short one)
        run_r = max(float(np.linalg.norm(np.array([(q - p0) @ e1, (q - p0) @ e2]) - c_ab))
                    for q in run)
        if run_r < p.over_rim * rad:
            in_bowl += 1
            continue
        rods.append((inside.mean() * len(rp), fit, rp, np.median(dfeat[m, :3], axis=0)))
    if not rods:
        return (f"no spoon in the bowl ({rejected} rod-like object(s) outside it rejected, "
                f"{in_bowl} inside it not reaching over the rim)")
    _, fit, rp, rod_col = max(rods, key=lambda r: r[0])
    d = fit["dir"]
    ends = [fit["centre"] + fit["s_lo"] * d, fit["centre"] + fit["s_hi"] * d]
    out = [np.linalg.norm(((e - p0) @ np.column_stack([e1, e2])) - c_ab) for e in ends]
    if out[0] > out[1]:  # the axis points from the scoop (inside) to the free end (outside)
        d, ends = -d, ends[::-1]
    end = ends[1]
    # the free end: refine on full-resolution candidate points of the rod's colour near its
    # axis, as far as they continue (no gap over p.end_gap_m): another thing further along the
    # line is not the rod
    r = cpts - fit["centre"]
    near = ((np.linalg.norm(r - np.outer(r @ d, d), axis=1) < 2.5 * fit["radius"] + 0.003)
            & (np.linalg.norm(feat[cand, :3] - rod_col, axis=1) < p.rod_colour))
    if near.sum() > 20:
        s_full = np.sort(r[near] @ d)
        seg = s_full[s_full >= float((end - fit["centre"]) @ d) - 0.02]
        gap = np.flatnonzero(np.diff(seg) > p.end_gap_m)
        if len(seg):
            s_full = s_full[s_full <= (seg[gap[0]] if len(gap) else seg[-1])]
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
    tuning: ClassVar[type] = SpoonParams

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        frame = self.ctx.camera.capture()
        t0 = time.perf_counter()
        out = detect_spoon_in_bowl(frame, params_for(SpoonParams, self.ctx, self.name))
        dt = time.perf_counter() - t0
        if isinstance(out, str):
            return SkillResult.failure(out, detect_s=round(dt, 4))
        spoon, bowl = out
        res = SkillResult.success(spoon=spoon, bowl=bowl)
        res.info = {"detect_s": round(dt, 4), "spoon": spoon.to_log(), "bowl": bowl.to_log()}
        return res
