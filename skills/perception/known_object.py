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
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from skills.perception.types import ObjectPose
from skills.sim.camera import Frame, depth_to_points


@dataclass
class ObjectModel:
    """A sparse keypoint model: descriptors and their 3-D points in the object frame."""

    name: str
    descriptors: np.ndarray  # (N, 128) float32
    points: np.ndarray  # (N, 3) object frame, metres
    size: np.ndarray  # bounding-box extents (for masks and checks)
    matcher: Any = None

    def flann(self) -> cv2.FlannBasedMatcher:
        if self.matcher is None:
            m = cv2.FlannBasedMatcher({"algorithm": 1, "trees": 4}, {"checks": 32})
            m.add([self.descriptors])
            m.train()
            self.matcher = m
        return self.matcher


def _sift() -> cv2.SIFT:
    return cv2.SIFT_create(nfeatures=1500, contrastThreshold=0.03)


def _grey(frame: Frame) -> np.ndarray:
    return cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2GRAY)


def build_model(name: str, frames: list[Frame], T_world_obj: np.ndarray,
                size: np.ndarray) -> ObjectModel:
    """Model an object from views of it alone (its pose during modelling is known)."""
    sift = _sift()
    T_obj_world = np.linalg.inv(T_world_obj)
    half = np.asarray(size, float) / 2 + 0.004
    descs, pts = [], []
    for f in frames:
        P = depth_to_points(f)
        Po = P @ T_obj_world[:3, :3].T + T_obj_world[:3, 3]
        mask = np.all(np.abs(Po) <= half, axis=2) & np.isfinite(f.depth)
        mask = cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8))
        kps, d = sift.detectAndCompute(_grey(f), mask * 255)
        if d is None:
            continue
        uv = np.array([k.pt for k in kps])
        iu = np.clip(np.round(uv[:, 0]).astype(int), 0, f.width - 1)
        iv = np.clip(np.round(uv[:, 1]).astype(int), 0, f.height - 1)
        xyz = Po[iv, iu]
        ok = np.all(np.isfinite(xyz), axis=1) & np.all(np.abs(xyz) <= half, axis=1)
        descs.append(d[ok])
        pts.append(xyz[ok])
    return ObjectModel(name, np.vstack(descs).astype(np.float32), np.vstack(pts),
                       np.asarray(size, float))


def _match(model: ObjectModel, desc: np.ndarray, ratio: float) -> np.ndarray:
    """(scene index, model index) pairs passing the distinct-point ratio test."""
    knn = model.flann().knnMatch(desc, k=4)
    pairs = []
    for ms in knn:
        if not ms:
            continue
        best = ms[0]
        p_best = model.points[best.trainIdx]
        for m in ms[1:]:
            if np.linalg.norm(model.points[m.trainIdx] - p_best) > 0.01:
                if best.distance < ratio * m.distance:
                    pairs.append((best.queryIdx, best.trainIdx))
                break
        else:
            pairs.append((best.queryIdx, best.trainIdx))
    return np.array(pairs, int).reshape(-1, 2)


def mean_shift(xy: np.ndarray, bandwidth: float, iters: int = 20) -> np.ndarray:
    """Mean-shift cluster labels of 2-D points (flat kernel)."""
    modes = xy.astype(float).copy()
    for _ in range(iters):
        d2 = ((modes[:, None, :] - xy[None, :, :]) ** 2).sum(axis=2)
        w = d2 < bandwidth**2
        new = (w @ xy) / w.sum(axis=1, keepdims=True)
        if np.abs(new - modes).max() < 0.5:
            modes = new
            break
        modes = new
    labels = -np.ones(len(xy), int)
    centres: list[np.ndarray] = []
    for i, m in enumerate(modes):
        for c, cm in enumerate(centres):
            if np.linalg.norm(m - cm) < bandwidth / 2:
                labels[i] = c
                break
        else:
            centres.append(m)
            labels[i] = len(centres) - 1
    return labels


@dataclass
class _Hyp:
    rvec: np.ndarray
    tvec: np.ndarray
    idx: np.ndarray  # indices into the match arrays (inliers)

    def R(self) -> np.ndarray:
        return cv2.Rodrigues(self.rvec)[0]


def _pnp(obj: np.ndarray, img: np.ndarray, K: np.ndarray, idx: np.ndarray, iters: int,
         err_px: float, min_inliers: int) -> _Hyp | None:
    if len(idx) < max(6, min_inliers):
        return None
    ok, rvec, tvec, inl = cv2.solvePnPRansac(obj[idx], img[idx], K, None, iterationsCount=iters,
                                             reprojectionError=err_px, confidence=0.999,
                                             flags=cv2.SOLVEPNP_AP3P)
    if not ok or inl is None or len(inl) < min_inliers:
        return None
    inl = idx[inl.ravel()]
    rvec, tvec = cv2.solvePnPRefineLM(obj[inl], img[inl], K, None, rvec, tvec)
    # re-collect inliers over all given matches with the refined pose
    proj = cv2.projectPoints(obj[idx], rvec, tvec, K, None)[0].reshape(-1, 2)
    inl = idx[np.linalg.norm(proj - img[idx], axis=1) < err_px]
    if len(inl) < min_inliers:
        return None
    rvec, tvec = cv2.solvePnPRefineLM(obj[inl], img[inl], K, None, rvec, tvec)
    return _Hyp(rvec, tvec, inl)


def _same_pose(a: _Hyp, b: _Hyp, trans: float = 0.03, rot_deg: float = 20.0) -> bool:
    dR = a.R().T @ b.R()
    ang = np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1)))
    return np.linalg.norm(a.tvec - b.tvec) < trans and ang < rot_deg


def _refine_rgbd(h: _Hyp, obj: np.ndarray, img: np.ndarray, depth: np.ndarray,
                 K: np.ndarray) -> _Hyp:
    """Joint refinement on reprojection (px) and measured depth at the inlier keypoints.

    The image pins the pose across the view; depth pins its distance, which a small object's
    reprojection alone leaves loosest.  Robust (soft-L1) so stray depth at edges cannot pull.
    """
    from scipy.optimize import least_squares

    o, uv = obj[h.idx], img[h.idx]
    iu = np.clip(np.round(uv[:, 0]).astype(int), 0, depth.shape[1] - 1)
    iv = np.clip(np.round(uv[:, 1]).astype(int), 0, depth.shape[0] - 1)
    meas = depth[iv, iu].astype(float)
    ok = np.isfinite(meas)
    if ok.sum() < 6:
        return h
    sig = 0.0015 * meas[ok] ** 2 + 0.002

    def res(x):
        R = cv2.Rodrigues(x[:3])[0]
        pc = o @ R.T + x[3:]
        pr = pc[:, :2] / pc[:, 2:3] * [K[0, 0], K[1, 1]] + [K[0, 2], K[1, 2]]
        return np.concatenate([(pr - uv).ravel() / 0.7, (pc[ok, 2] - meas[ok]) / sig])

    x0 = np.concatenate([h.rvec.ravel(), h.tvec.ravel()])
    sol = least_squares(res, x0, loss="soft_l1", f_scale=2.0, max_nfev=50)
    return _Hyp(sol.x[:3].reshape(3, 1), sol.x[3:].reshape(3, 1), h.idx)


def _depth_check(h: _Hyp, obj: np.ndarray, img: np.ndarray, depth: np.ndarray) -> float:
    """Fraction of inliers whose predicted depth matches the measured depth (within 1.5 cm)."""
    pc = obj[h.idx] @ h.R().T + h.tvec.ravel()
    iu = np.clip(np.round(img[h.idx, 0]).astype(int), 0, depth.shape[1] - 1)
    iv = np.clip(np.round(img[h.idx, 1]).astype(int), 0, depth.shape[0] - 1)
    meas = depth[iv, iu]
    ok = np.isfinite(meas)
    if not ok.any():
        return 0.0
    return float(np.mean(np.abs(meas[ok] - pc[ok, 2]) < 0.015))


def detect_objects(frame: Frame, model: ObjectModel, *, ratio: float = 0.8,
                   min_inliers: int = 10, bandwidth_px: float = 70.0,
                   err_px: float = 3.0, max_range: float = 1.6) -> list[ObjectPose] | str:
    """All instances of ``model`` in the frame (world-frame poses), or a reason string.

    Features are extracted only in the image's bounding box of depth nearer than ``max_range``
    (the workspace): the far background cannot hold a graspable object and costs SIFT time.
    """
    with np.errstate(invalid="ignore"):
        near = frame.depth < max_range
    rows, cols = np.flatnonzero(near.any(axis=1)), np.flatnonzero(near.any(axis=0))
    if len(rows) < 16 or len(cols) < 16:
        return f"nothing within {max_range} m"
    r0, r1, c0, c1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    kps, desc = _sift().detectAndCompute(_grey(frame)[r0:r1, c0:c1], None)
    if desc is None or len(kps) < min_inliers:
        return "no image features in view"
    pairs = _match(model, desc, ratio)
    if len(pairs) < min_inliers:
        return f"too few feature matches with {model.name!r} ({len(pairs)})"
    img = np.array([kps[i].pt for i in pairs[:, 0]], np.float64) + [c0, r0]
    obj = model.points[pairs[:, 1]].astype(np.float64)
    K = frame.K
    labels = mean_shift(img, bandwidth_px)
    hyps: list[_Hyp] = []
    for lab in np.unique(labels):  # 4. one hypothesis per feature cluster
        members = np.flatnonzero(labels == lab)
        if len(members) < min_inliers:
            continue
        h = _pnp(obj, img, K, members, 100, err_px, min_inliers)
        if h is not None:
            hyps.append(h)
    # 5.-6. pose clustering: merge clusters with the same pose, re-estimate on the union
    merged: list[_Hyp] = []
    for h in sorted(hyps, key=lambda h: -len(h.idx)):
        for i, m in enumerate(merged):
            if _same_pose(h, m):
                union = np.union1d(m.idx, h.idx)
                merged[i] = _pnp(obj, img, K, union, 300, err_px, min_inliers) or m
                break
        else:
            merged.append(h)
    # matches no hypothesis explains may hold another instance: RANSAC once more on the rest
    used = np.zeros(len(img), bool)
    for m in merged:
        used[m.idx] = True
    extra = _pnp(obj, img, K, np.flatnonzero(~used), 200, err_px, min_inliers)
    if extra is not None:
        merged.append(extra)
    # 7. pose recombination and the depth check
    final: list[_Hyp] = []
    for h in sorted(merged, key=lambda h: -len(h.idx)):
        if any(_same_pose(h, f, 0.05, 30.0) for f in final):
            continue
        if _depth_check(h, obj, img, frame.depth) < 0.5:
            continue
        final.append(_refine_rgbd(h, obj, img, frame.depth, K))
    if not final:
        return f"no consistent pose of {model.name!r} ({len(pairs)} matches)"
    out = []
    for h in final:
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

    The model comes from the backend's ``services["object_models"][name]`` (built offline).
    """

    name = "detect_object"
    description = "Detect the instances of a known textured object and their 6-D poses."
    params = (
        Param("object", "Symbol", "in", "the modelled object's name"),
        Param("pose", "ObjectPose", "out", "the most confident instance's pose"),
        Param("poses", "Any", "out", "all instances found (list of ObjectPose)"),
    )

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        backend = self.ctx.backend
        name = str(inputs.get("object", ""))
        models = getattr(backend, "services", {}).get("object_models", {})
        if name not in models:
            return SkillResult.failure(f"no model of {name!r} (known: {sorted(models)})")
        frame = backend.camera.capture(backend.time)
        t0 = time.perf_counter()
        out = detect_objects(frame, models[name])
        dt = time.perf_counter() - t0
        if isinstance(out, str):
            return SkillResult.failure(out, detect_s=round(dt, 4))
        best = max(out, key=lambda o: o.confidence)
        res = SkillResult.success(pose=best, poses=out)
        res.info = {"detect_s": round(dt, 4), "instances": [o.to_log() for o in out]}
        return res
