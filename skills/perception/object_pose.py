"""Pose hypotheses of a known object: RANSAC PnP on image matches, 3-D RANSAC (Kabsch) on
RGB-D matches, refinement and the depth check; used by skills/perception/known_object.py."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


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
