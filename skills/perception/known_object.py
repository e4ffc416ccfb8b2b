"""Known-object detection and 6-D pose, MOPED-style (thesis ch. 2).

Offline, ``build_model`` turns several rendered views of a textured object into a sparse model:
SIFT keypoints whose 3-D positions (in the object frame) come from the views' depth, masked to the
object (the thesis' mask refinement).  Online, ``detect_objects`` runs MOPED's stages on one
RGB-D frame:

1. feature extraction: SIFT on the grey image;
2. matching: FLANN (kd-tree) nearest model descriptors, with the ratio test taken against the
   nearest descriptor of a *different* model point (a model holds each point from several views);
3. feature clustering: mean shift on the matched keypoints' image positions;
4. hypothesis generation: RANSAC PnP per cluster;
5. pose clustering: clusters whose poses agree are merged (one object seen as several clusters);
6. hypothesis refinement: RANSAC again on the merged matches, then Levenberg-Marquardt;
7. pose recombination: remaining duplicates (same pose) are merged.

Depth is used to check each pose (the model must lie on the measured surface) and so to
reject wrong hypotheses; the pose itself comes from the image.
"""

from __future__ import annotations

import time
from typing import Any

import cv2
import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.perception.frame import Frame
from skills.perception.free_object import FreeObjectParams, detect_surfaces
from skills.perception.known_box import box_on_surface
from skills.perception.object_model import ObjectModel, _grey, _match, _sift, mean_shift
from skills.perception.object_pose import (
    _depth_check,
    _Hyp,
    _inliers,
    _pnp,
    _ransac3d,
    _refit,
    _same_pose,
)
from skills.perception.types import ObjectPose


def _workspace_roi(frame: Frame, max_range: float, margin_px: int = 12,
                   max_height: float = 0.45):
    """Where objects can be: pixels above the dominant horizontal (table) plane, nearer than
    ``max_range``.  Returns a list of (r0, r1, c0, c1, mask) -- one per connected blob: its
    bounding box (+ margin) and its mask inside the box -- empty when nothing is near.  Without
    a horizontal plane in view, the whole near region is kept."""
    from skills.perception.cloud import pixel_points, plane_heights, ransac_planes, strided_pixels

    with np.errstate(invalid="ignore"):
        near = frame.depth < max_range
    if near.sum() < 256:
        return []
    mask = near
    sub = strided_pixels(frame, 6)
    sub = sub[near.reshape(-1)[sub]]
    if len(sub) >= 200:
        P = pixel_points(frame, sub)
        for c, n, _k in ransac_planes(P, 0.0, 0.006, n_planes=2, min_inliers=200, seed=0,
                                     iterations=80):
            if abs(n[2]) > 0.95:  # horizontal: the table top (or the floor)
                n = n if n[2] > 0 else -n
                with np.errstate(invalid="ignore"):
                    h = plane_heights(frame, c, n)
                    above = near & (h > 0.006) & (h < max_height)
                if above.sum() >= 256:
                    above = cv2.morphologyEx(above.astype(np.uint8), cv2.MORPH_OPEN,
                                             np.ones((3, 3), np.uint8))
                    mask = cv2.dilate(above, np.ones((2 * margin_px + 1,) * 2, np.uint8)) > 0
                break
    n_lab, lab, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    crops = []
    for k in range(1, n_lab):
        x, y, w, h_, area = stats[k]
        if area < 400:
            continue
        r0, r1 = max(0, y - margin_px), min(frame.height, y + h_ + margin_px)
        c0, c1 = max(0, x - margin_px), min(frame.width, x + w + margin_px)
        crops.append((r0, r1, c0, c1, lab[r0:r1, c0:c1] == k))
    return crops










def detect_objects(frame: Frame, model: ObjectModel, *, ratio: float = 0.8,
                   min_inliers: int = 10, bandwidth_px: float = 70.0,
                   err_px: float = 3.0, err_m: float = 0.012, max_range: float = 1.6,
                   max_instances: int = 6, feature_scale: float = 1.0,
                   min_texture: float = 0.05, large_blob_px: int = 30000,
                   large_blob_scale: float = 0.7) -> list[ObjectPose] | str:
    """All instances of ``model`` in the frame (world-frame poses), or a reason string.

    Features are extracted only where an object can be: above the table plane (depth), nearer
    than ``max_range`` -- the table top and the background cannot hold one and cost SIFT time.
    """
    crops = _workspace_roi(frame, max_range)
    if not crops:
        return f"nothing within {max_range} m"
    grey = _grey(frame)
    sift = _sift()
    pts_l, desc_l = [], []
    for r0, r1, c0, c1, mask in crops:  # SIFT per blob: its cost grows with the crop's area
        g, m8 = grey[r0:r1, c0:c1], mask.astype(np.uint8) * 255
        lap = np.abs(cv2.Laplacian(g, cv2.CV_16S))
        if float((lap[mask] > 20).mean()) < min_texture:  # untextured: no keypoints there
            continue
        # a large blob (a near object) holds its features at coarser scales: SIFT on a reduced
        # copy (its 2x-upsampled first octave is what costs) loses little there
        scale = feature_scale * (large_blob_scale if mask.sum() > large_blob_px else 1.0)
        if scale != 1.0:
            size = (max(8, round(g.shape[1] * scale)), max(8, round(g.shape[0] * scale)))
            g = cv2.resize(g, size, interpolation=cv2.INTER_AREA)
            m8 = cv2.resize(m8, size, interpolation=cv2.INTER_NEAREST)
        kps, d = sift.detectAndCompute(g, m8)
        if d is not None and len(kps):
            xy = np.array([k.pt for k in kps], np.float64)
            if scale != 1.0:  # pixel centres: x_full = (x + 0.5) / s - 0.5
                xy = (xy + 0.5) / scale - 0.5
            pts_l.append(xy + [c0, r0])
            desc_l.append(d)
    if not desc_l or sum(len(d) for d in desc_l) < min_inliers:
        return "no image features in view"
    desc = np.vstack(desc_l)
    kp_xy = np.vstack(pts_l)
    pairs = _match(model, desc, ratio)
    if len(pairs) < min_inliers:
        return f"too few feature matches with {model.name!r} ({len(pairs)})"
    img = kp_xy[pairs[:, 0]]
    obj = model.points[pairs[:, 1]].astype(np.float64)
    K = frame.K
    # the keypoints' 3-D positions in the camera frame (NaN: no depth return)
    iu = np.clip(np.round(img[:, 0]).astype(int), 0, frame.width - 1)
    iv = np.clip(np.round(img[:, 1]).astype(int), 0, frame.height - 1)
    z = frame.depth[iv, iu].astype(np.float64)
    xyz = np.column_stack([(img[:, 0] - K[0, 2]) / K[0, 0] * z,
                           (img[:, 1] - K[1, 2]) / K[1, 1] * z, z])
    rng = np.random.default_rng(0)
    labels = mean_shift(img, bandwidth_px)
    everything = np.arange(len(img))

    def hypothesis(idx: np.ndarray, iters: int) -> _Hyp | None:
        h = _ransac3d(obj, img, xyz, K, idx, rng, iters, err_px, err_m, min_inliers)
        if h is None:  # too little depth: RANSAC PnP on the image alone
            h = _pnp(obj, img, K, idx, iters, err_px, min_inliers)
        if h is None:
            return None
        # inliers over all matches: an instance's keypoints may span several clusters
        inl = _inliers(h.R(), h.tvec.ravel(), obj, img, xyz, K, everything, err_px, err_m)
        return _Hyp(h.rvec, h.tvec, inl) if len(inl) >= min_inliers else None

    hyps: list[_Hyp] = []
    for lab in np.unique(labels):  # 4. one hypothesis per feature cluster
        members = np.flatnonzero(labels == lab)
        if len(members) >= min_inliers:
            h = hypothesis(members, 150)
            if h is not None:
                hyps.append(h)
    # matches no hypothesis explains may hold another instance: sequential RANSAC on the rest
    used = np.zeros(len(img), bool)
    for h in hyps:
        used[h.idx] = True
    for _ in range(max_instances):
        rest = np.flatnonzero(~used)
        if len(rest) < min_inliers:
            break
        h = hypothesis(rest, 300)
        if h is None or not (~used[h.idx]).sum() >= min_inliers:
            break
        hyps.append(h)
        used[h.idx] = True
    # 5./7. pose clustering and recombination: same pose -> one instance, refit on the union
    final: list[_Hyp] = []
    for h in sorted(hyps, key=lambda h: -len(h.idx)):
        for f in final:
            if _same_pose(h, f, 0.04, 25.0):
                break  # f's inliers were collected over all matches already
        else:
            if _depth_check(h, obj, img, frame.depth) >= 0.5:
                final.append(h)
    # one keypoint supports one instance: drop instances left with too few of their own
    final.sort(key=lambda h: -len(h.idx))
    owned = np.zeros(len(img), bool)
    kept: list[_Hyp] = []
    for h in final:
        own = h.idx[~owned[h.idx]]
        if len(own) >= min_inliers:
            kept.append(h)
            owned[h.idx] = True
    # 6. refinement: joint reprojection + depth, inliers re-collected over all matches
    kept = [g for g in (_refit(h, obj, img, xyz, frame.depth, K, everything, err_px, err_m,
                               min_inliers) for h in kept[:max_instances]) if g is not None]
    if not kept:
        return f"no consistent pose of {model.name!r} ({len(pairs)} matches)"
    out = []
    for h in kept:
        T_cam_obj = np.eye(4)
        T_cam_obj[:3, :3], T_cam_obj[:3, 3] = h.R(), h.tvec.ravel()
        proj = cv2.projectPoints(obj[h.idx], h.rvec, h.tvec, K, None)[0].reshape(-1, 2)
        err = float(np.median(np.linalg.norm(proj - img[h.idx], axis=1)))
        n = len(h.idx)
        out.append(ObjectPose(model.name, frame.T_world_cam @ T_cam_obj,
                              confidence=float(n / (n + 15.0)), n_inliers=n,
                              reprojection_px=err))
    return out


class DetectObject(Skill):
    """Skill plug-in: detect a modelled object (MOPED-style) in the head camera's frame.

    The model comes from the context's ``object_models`` (name -> model, built offline: the
    world file's ``model: true`` objects, skills/sim/object_models.py).  ``obj`` is the most
    confident instance as an upright box on the surface seen under it (skills/pick takes it).
    """

    name = "detect_object"
    description = "Detect the instances of a known textured object and their 6-D poses."
    params = (
        Param("object", "Symbol", "in", "the modelled object's name"),
        Param("pose", "ObjectPose", "out", "the most confident instance's pose"),
        Param("poses", "Any", "out", "all instances found (list of ObjectPose)"),
        Param("obj", "BoxEstimate", "out", "that instance as an upright box on its support"),
    )

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        name = str(inputs.get("object", ""))
        models = self.ctx.object_models
        if name not in models:
            return SkillResult.failure(f"no model of {name!r} (known: {sorted(models)})")
        frame = self.ctx.camera.capture()
        t0 = time.perf_counter()
        out = detect_objects(frame, models[name])
        dt = time.perf_counter() - t0
        if isinstance(out, str):
            return SkillResult.failure(out, detect_s=round(dt, 4))
        best = max(out, key=lambda o: o.confidence)
        base = np.asarray(self.ctx.model.T_world_base[:3, 3], float)
        box = box_on_surface(best.T_world_obj, models[name].size,
                             detect_surfaces(frame, base, params_for(
                                 FreeObjectParams, self.ctx, "detect_free_object")))
        if isinstance(box, str):
            return SkillResult.failure(f"{name!r} seen at {np.round(best.position, 3).tolist()}"
                                       f": {box}", detect_s=round(dt, 4))
        res = SkillResult.success(f"{name!r} at {np.round(box.base, 3).tolist()} "
                                  f"({len(out)} seen)", pose=best, poses=out, obj=box)
        res.info = {"detect_s": round(dt, 4), "instances": [o.to_log() for o in out],
                    "obj": box.to_log()}
        return res
