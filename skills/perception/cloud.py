"""Point-cloud building blocks shared by the detectors (organized clouds, planes, normals, edges).

Everything here works on the organized (H, W, 3) world-frame cloud of one frame, so neighbour
search is by row/column (thesis sec. 3.4) rather than by a k-d tree.
"""

from __future__ import annotations

import cv2
import numpy as np
import open3d as o3d

UP = np.array([0.0, 0.0, 1.0])


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def fit_plane(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares plane (PCA): (centroid, unit normal = smallest principal axis)."""
    c = pts.mean(axis=0)
    X = pts - c
    _, evecs = np.linalg.eigh(X.T @ X)
    return c, evecs[:, 0]


def segment_plane(pts: np.ndarray, threshold: float, iterations: int,
                  rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """RANSAC plane through (N, 3) points: (unit normal n, offset d) with n.x + d = 0 for the
    hypothesis with most points within ``threshold`` m, refitted by least squares on them, and
    the inliers' indices.  All ``iterations`` hypotheses are drawn at once from ``rng``, so a
    seed gives the same plane on any machine and thread count (open3d's segment_plane draws
    on OpenMP threads and does not repeat)."""
    triples = pts[rng.integers(0, len(pts), size=(iterations, 3))]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    length = np.linalg.norm(normals, axis=1)
    ok = length > 1e-12
    normals = normals[ok] / length[ok, None]
    offsets = -np.einsum("ij,ij->i", normals, triples[ok, 0])
    counts = np.zeros(len(normals), dtype=int)
    for s in range(0, len(normals), 64):      # (N, 64) distances at a time
        d = np.abs(pts @ normals[s:s + 64].T + offsets[s:s + 64])
        counts[s:s + 64] = (d < threshold).sum(axis=0)
    if len(counts) == 0:
        return np.array([0.0, 0.0, 1.0, 0.0]), np.zeros(0, dtype=int)
    best = int(np.argmax(counts))
    inl = np.flatnonzero(np.abs(pts @ normals[best] + offsets[best]) < threshold)
    if len(inl) >= 3:
        c, n = fit_plane(pts[inl])
        n = n if n @ normals[best] > 0 else -n
        inl = np.flatnonzero(np.abs((pts - c) @ n) < threshold)
        return np.append(n, -n @ c), inl
    return np.append(normals[best], offsets[best]), inl


def ransac_planes(pts: np.ndarray, voxel: float, threshold: float, n_planes: int = 4,
                  min_inliers: int = 200, seed: int = 0, iterations: int = 300):
    """Up to ``n_planes`` RANSAC planes, largest first, on a voxel-downsampled copy (open3d).

    Yields (centroid, unit normal, n_inliers_downsampled) with the normal's sign arbitrary.
    """
    rng = np.random.default_rng(seed)
    down = np.asarray(pts, float)
    if voxel > 0:  # voxel = 0: the caller already subsampled
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(down))
        down = np.asarray(cloud.voxel_down_sample(voxel).points)
    for _ in range(n_planes):
        if len(down) < min_inliers:
            return
        model, inl = segment_plane(down, threshold, iterations, rng)
        if len(inl) < min_inliers:
            return
        n = np.asarray(model[:3], float)
        n /= np.linalg.norm(n)
        c = down[inl].mean(axis=0)
        yield c, n, len(inl)
        down = np.delete(down, inl, axis=0)


def refine_plane(pts: np.ndarray, p0: np.ndarray, n: np.ndarray,
                 thresholds=(0.015, 0.01)) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares refit on the full-resolution inliers, keeping the normal's sign."""
    for thr in thresholds:
        inl = np.abs((pts - p0) @ n) < thr
        if inl.sum() < 10:
            break
        p0, n2 = fit_plane(pts[inl])
        n = n2 if np.dot(n2, n) > 0 else -n2
    return p0, n


def organized_normals(P: np.ndarray) -> np.ndarray:
    """Unit normals of an organized (H, W, 3) cloud from each point's 8 neighbours.

    The tangent vectors are Sobel derivatives along rows and columns -- a weighted least-squares
    fit of the local plane through the 3x3 neighbourhood -- and the normal is their cross
    product, oriented toward the camera by the caller.  NaN where a neighbour is missing.
    """
    gx = np.empty_like(P)
    gy = np.empty_like(P)
    for k in range(3):
        ch = P[:, :, k].astype(np.float32)
        gx[:, :, k] = cv2.Sobel(ch, cv2.CV_32F, 1, 0, ksize=3)
        gy[:, :, k] = cv2.Sobel(ch, cv2.CV_32F, 0, 1, ksize=3)
    n = np.cross(gx, gy)
    with np.errstate(invalid="ignore", divide="ignore"):
        n /= np.linalg.norm(n, axis=2, keepdims=True)
    return n


def depth_edges(depth: np.ndarray, jump_at_1m: float = 0.02) -> np.ndarray:
    """Occluding edges: the largest depth difference to the 8 neighbours exceeds a jump that
    grows with z**2 (as the sensor's noise does).  Missing returns count as edges too."""
    d = np.where(np.isfinite(depth), depth, 0).astype(np.float32)
    k = np.ones((3, 3), np.uint8)
    dmax = cv2.dilate(d, k)
    dmin = cv2.erode(np.where(d > 0, d, 1e3).astype(np.float32), k)
    thr = jump_at_1m * np.maximum(d, 0.3) ** 2
    return (d > 0) & (((dmax - d) > thr) | ((d - dmin) > thr))


def curvature_edges(normals: np.ndarray, low: int = 40, high: int = 90) -> np.ndarray:
    """High-curvature edges: Canny on the normal images (the thesis' variant of [17]).

    The x and y components of the normals are gradient-filtered (Sobel), their gradient
    magnitudes combined, and Canny's hysteresis applied to the combined gradient.
    """
    gxs, gys = [], []
    for k in range(3):
        ch = np.nan_to_num(normals[:, :, k], nan=0.0).astype(np.float32)
        gxs.append(cv2.Sobel(ch, cv2.CV_32F, 1, 0, ksize=3))
        gys.append(cv2.Sobel(ch, cv2.CV_32F, 0, 1, ksize=3))
    gx = np.sum(gxs, axis=0)
    gy = np.sum(gys, axis=0)
    scale = 255.0 / 4.0
    dx = np.clip(gx * scale, -32767, 32767).astype(np.int16)
    dy = np.clip(gy * scale, -32767, 32767).astype(np.int16)
    return cv2.Canny(dx, dy, low, high, L2gradient=True) > 0


def project(points: np.ndarray, K: np.ndarray, T_world_cam: np.ndarray) -> np.ndarray:
    """World points (N, 3) -> pixel coordinates (N, 2)."""
    R, t = T_world_cam[:3, :3], T_world_cam[:3, 3]
    pc = (points - t) @ R
    uv = pc[:, :2] / pc[:, 2:3]
    return uv * [K[0, 0], K[1, 1]] + [K[0, 2], K[1, 2]]


def pixel_points(frame, flat_idx: np.ndarray) -> np.ndarray:
    """World points of the given flat pixel indices only (cheaper than the whole cloud)."""
    from skills.perception.frame import camera_rays

    rays = camera_rays(frame.K, frame.height, frame.width).reshape(-1, 3)[flat_idx]
    pc = rays * frame.depth.reshape(-1)[flat_idx, None].astype(np.float64)
    return pc @ frame.T_world_cam[:3, :3].T + frame.T_world_cam[:3, 3]


def strided_pixels(frame, stride: int) -> np.ndarray:
    """Flat indices of the valid pixels on a ``stride`` grid (an even subsample)."""
    H, W = frame.depth.shape
    grid = (np.arange(0, H, stride)[:, None] * W + np.arange(0, W, stride)[None, :]).ravel()
    return grid[np.isfinite(frame.depth.reshape(-1)[grid])]


def plane_heights(frame, p0: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Signed distance of every pixel's point to the plane (p0, n): (H, W), NaN = no return.

    h = (t - p0).n + z * (ray . R^T n): one dot product per pixel, no point cloud needed.
    """
    from skills.perception.frame import camera_rays

    rays = camera_rays(frame.K, frame.height, frame.width)
    nc = frame.T_world_cam[:3, :3].T @ n
    k = rays[:, :, 0] * nc[0] + rays[:, :, 1] * nc[1] + nc[2]
    return float((frame.T_world_cam[:3, 3] - p0) @ n) + frame.depth * k
