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
from skills.perception.frame import Frame, depth_to_points
from skills.perception.types import ObjectPose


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
    """(scene index, model index) pairs passing the distinct-point ratio test: the best match
    against the nearest descriptor of a *different* model point (> 1 cm away)."""
    k = 4
    knn = model.flann().knnMatch(desc, k=k)
    tr = np.full((len(knn), k), -1, int)
    dist = np.full((len(knn), k), np.inf)
    for i, ms in enumerate(knn):
        for j, m in enumerate(ms):
            tr[i, j], dist[i, j] = m.trainIdx, m.distance
    has = tr[:, 0] >= 0
    tr, dist = tr[has], dist[has]
    q = np.flatnonzero(has)
    p_best = model.points[tr[:, 0]]
    other = np.linalg.norm(model.points[np.maximum(tr[:, 1:], 0)] - p_best[:, None], axis=2)
    other = (other > 0.01) & (tr[:, 1:] >= 0)
    first = np.argmax(other, axis=1)  # the nearest neighbour of a different point
    any_other = other.any(axis=1)
    d2 = dist[np.arange(len(tr)), 1 + first]
    keep = ~any_other | (dist[:, 0] < ratio * d2)
    return np.column_stack([q[keep], tr[keep, 0]]).reshape(-1, 2)


def mean_shift(xy: np.ndarray, bandwidth: float, iters: int = 12) -> np.ndarray:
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
                 K: np.ndarray, iters: int = 8) -> _Hyp:
    """Joint refinement on reprojection (px) and measured depth at the inlier keypoints.

    The image pins the pose across the view; depth pins its distance, which a small object's
    reprojection alone leaves loosest.  Gauss-Newton on the pose (analytic Jacobian, small-angle
    updates) with soft-L1 (IRLS) weights, so stray depth at edges cannot pull.
    """
    o, uv = obj[h.idx], img[h.idx]
    iu = np.clip(np.round(uv[:, 0]).astype(int), 0, depth.shape[1] - 1)
    iv = np.clip(np.round(uv[:, 1]).astype(int), 0, depth.shape[0] - 1)
    meas = depth[iv, iu].astype(float)
    ok = np.isfinite(meas)
    if ok.sum() < 6:
        return h
    sig = 0.0015 * meas[ok] ** 2 + 0.002
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    R, t = h.R(), h.tvec.ravel().astype(float)
    f_scale = 2.0
    for _ in range(iters):
        pc = o @ R.T + t
        x, y, z = pc[:, 0], pc[:, 1], pc[:, 2]
        if np.any(z <= 1e-3):
            return h
        r_img = (np.column_stack([fx * x / z + cx, fy * y / z + cy]) - uv) / 0.7
        r_dep = (z[ok] - meas[ok]) / sig
        # d pc / d(w, v) for pc' = pc + w x pc + v:  [-[pc]x | I]
        Jp = np.zeros((len(pc), 3, 6))
        Jp[:, 0, 1], Jp[:, 0, 2], Jp[:, 1, 0] = z, -y, -z
        Jp[:, 1, 2], Jp[:, 2, 0], Jp[:, 2, 1] = x, y, -x
        Jp[:, :, 3:] = np.eye(3)
        ju = (fx / z)[:, None] * (Jp[:, 0] - (x / z)[:, None] * Jp[:, 2]) / 0.7
        jv = (fy / z)[:, None] * (Jp[:, 1] - (y / z)[:, None] * Jp[:, 2]) / 0.7
        jd = Jp[ok, 2] / sig[:, None]
        J = np.vstack([ju, jv, jd])
        r = np.concatenate([r_img[:, 0], r_img[:, 1], r_dep])
        w = 1.0 / np.sqrt(1.0 + (r / f_scale) ** 2)  # soft-L1 IRLS weights
        Jw = J * w[:, None]
        try:
            step = np.linalg.solve(Jw.T @ J + 1e-9 * np.eye(6), -(Jw.T @ r))
        except np.linalg.LinAlgError:
            return h
        dR = cv2.Rodrigues(step[:3].reshape(3, 1))[0]
        R, t = dR @ R, dR @ t + step[3:]
        if np.linalg.norm(step) < 1e-7:
            break
    return _Hyp(cv2.Rodrigues(R)[0], t.reshape(3, 1), h.idx)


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


def _kabsch(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """R, t minimising |R A + t - B| (rows are points)."""
    ca, cb = A.mean(axis=0), B.mean(axis=0)
    U, _, Vt = np.linalg.svd((A - ca).T @ (B - cb))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    return R, cb - R @ ca


def _inliers(R, t, obj, img, xyz, K, idx, err_px, err_m) -> np.ndarray:
    """Matches in ``idx`` consistent with the pose in the image (reprojection) and, where depth
    exists, in 3-D (model point on the measured surface point)."""
    pc = obj[idx] @ R.T + t
    with np.errstate(invalid="ignore", divide="ignore"):
        pr = pc[:, :2] / pc[:, 2:3] * [K[0, 0], K[1, 1]] + [K[0, 2], K[1, 2]]
        ok = (pc[:, 2] > 0) & (np.linalg.norm(pr - img[idx], axis=1) < err_px)
        d3 = np.linalg.norm(pc - xyz[idx], axis=1)
    ok &= ~(d3 >= err_m)  # NaN depth: no 3-D evidence either way
    return idx[ok]


def _ransac3d(obj, img, xyz, K, idx, rng, iters, err_px, err_m, min_inliers) -> _Hyp | None:
    """RANSAC over 3-point model-to-scene correspondences (depth at the keypoints), scored by
    image + depth consistency; the RGB-D counterpart of RANSAC PnP, immune to the depth/scale
    ambiguity PnP has on one small flat face."""
    have = idx[np.all(np.isfinite(xyz[idx]), axis=1)]
    if len(have) < max(3, min_inliers):
        return None
    A_all, B_all = obj[have], xyz[have]
    picks = rng.integers(0, len(have), (iters, 3))
    picks = picks[(picks[:, 0] != picks[:, 1]) & (picks[:, 1] != picks[:, 2])
                  & (picks[:, 0] != picks[:, 2])]
    A, B = A_all[picks], B_all[picks]  # (iters, 3, 3)
    # the triangle must be the same size in both (a rigid motion) and not degenerate
    da = np.linalg.norm(A - A[:, [1, 2, 0]], axis=2)
    db = np.linalg.norm(B - B[:, [1, 2, 0]], axis=2)
    good = (da.min(axis=1) >= 0.015) & (np.abs(da - db).max(axis=1) <= 2 * err_m)
    if not good.any():
        return None
    A, B = A[good], B[good]
    ca, cb = A.mean(axis=1, keepdims=True), B.mean(axis=1, keepdims=True)
    U, _, Vt = np.linalg.svd(np.swapaxes(A - ca, 1, 2) @ (B - cb))
    V = np.swapaxes(Vt, 1, 2)
    sign = np.sign(np.linalg.det(V @ np.swapaxes(U, 1, 2)))
    V[:, :, 2] *= sign[:, None]
    Rs = V @ np.swapaxes(U, 1, 2)  # (m, 3, 3)
    ts = cb[:, 0] - np.einsum("mij,mj->mi", Rs, ca[:, 0])
    pred = np.einsum("mij,nj->mni", Rs, A_all) + ts[:, None, :]
    counts = (np.linalg.norm(pred - B_all[None], axis=2) < err_m).sum(axis=1)
    k = int(np.argmax(counts))
    if counts[k] < min_inliers:
        return None
    best = (Rs[k], ts[k])
    R, t = best
    for _ in range(2):  # re-fit on the inliers, then re-collect with the image check too
        d = np.linalg.norm(A_all @ R.T + t - B_all, axis=1)
        inl = d < err_m
        if inl.sum() < 3:
            return None
        R, t = _kabsch(A_all[inl], B_all[inl])
    inl = _inliers(R, t, obj, img, xyz, K, idx, err_px, err_m)
    if len(inl) < min_inliers:
        return None
    return _Hyp(cv2.Rodrigues(R)[0], t.reshape(3, 1), inl)


def _refit(h: _Hyp, obj, img, xyz, depth, K, idx, err_px, err_m, min_inliers) -> _Hyp | None:
    """Joint RGB-D refinement, then the inliers re-collected over ``idx`` and refined again."""
    h = _refine_rgbd(h, obj, img, depth, K)
    inl = _inliers(h.R(), h.tvec.ravel(), obj, img, xyz, K, idx, err_px, err_m)
    if len(inl) < min_inliers:
        return None
    return _refine_rgbd(_Hyp(h.rvec, h.tvec, inl), obj, img, depth, K)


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

    The model comes from the world model's ``object_models`` entry (name -> model, built
    offline and put there by whoever loads the models).
    """

    name = "detect_object"
    description = "Detect the instances of a known textured object and their 6-D poses."
    params = (
        Param("object", "Symbol", "in", "the modelled object's name"),
        Param("pose", "ObjectPose", "out", "the most confident instance's pose"),
        Param("poses", "Any", "out", "all instances found (list of ObjectPose)"),
    )
    reads_optional = ("object_models",)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        name = str(inputs.get("object", ""))
        models = self.world.get("object_models") or {}
        if name not in models:
            return SkillResult.failure(f"no model of {name!r} (known: {sorted(models)})")
        frame = self.ctx.camera.capture()
        t0 = time.perf_counter()
        out = detect_objects(frame, models[name])
        dt = time.perf_counter() - t0
        if isinstance(out, str):
            return SkillResult.failure(out, detect_s=round(dt, 4))
        best = max(out, key=lambda o: o.confidence)
        res = SkillResult.success(pose=best, poses=out)
        res.info = {"detect_s": round(dt, 4), "instances": [o.to_log() for o in out]}
        return res
