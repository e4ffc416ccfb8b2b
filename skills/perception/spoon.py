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
from typing import Any, ClassVar

import numpy as np
import open3d as o3d

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.perception.bowl_rim import _find_bowl, _refine_rim, _rgb_feature, _table
from skills.perception.cloud import (
    pixel_points,
    plane_heights,
    strided_pixels,
    unit,
)
from skills.perception.frame import Frame
from skills.perception.spoon_params import DEFAULTS, SpoonParams
from skills.perception.spoon_rod import _colour_split, _rod_candidate
from skills.perception.types import BowlEstimate, SpoonEstimate

__all__ = ["DEFAULTS", "DetectSpoonInBowl", "SpoonParams", "detect_spoon_in_bowl"]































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
