"""The spoon as a rod: line RANSAC, the handle's narrow run along the axis, the axis refit
on the handle alone, colour splits of a cluster; helpers of perception/spoon.py."""

from __future__ import annotations

import cv2
import numpy as np
import open3d as o3d

from skills.perception.cloud import (
    unit,
)
from skills.perception.spoon_params import DEFAULTS, SpoonParams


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
