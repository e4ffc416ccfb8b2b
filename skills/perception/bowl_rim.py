"""The table plane and the bowl's rim in a depth frame: a top-down height image, Hough
circles on it, the rim refined on bowl-coloured points; helpers of perception/spoon.py."""

from __future__ import annotations

import cv2
import numpy as np

from skills.perception.cloud import (
    ransac_planes,
    refine_plane,
)
from skills.perception.spoon_params import DEFAULTS, SpoonParams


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
