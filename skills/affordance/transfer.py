"""Transfer a demonstration's 2D affordance onto the observation by dense correspondence.

A source (demo) crop pixel goes to the target (observation) cell whose feature is nearest,
among the target's object cells, with a small pull toward the same place relative to the
object (``lam`` = 0.6 times the distance between the two cells' positions in units of each
mask's spread: it breaks ties between look-alike cells, e.g. on a flat panel), then refined
to sub-cell precision by a soft arg-min over the cells within one cell of the best.  It is
checked by the mutual nearest neighbour (the target cell maps back to within one cell of the
source) and scored by a ratio test against the best cell outside that window:
``confidence = (1 - best / second)``, halved when not mutual.

The contact goes through that; so do the trajectory points on the demo's object.  The others
(a pulled drawer's handle leaves the object's first image) go through a similarity transform
fitted by RANSAC on the correspondences of the cells around the contact and pinned to the
transferred contact.  The 2D post-contact direction is a RANSAC line through the transferred
contact and the trajectory points transferred by correspondence, oriented along the
trajectory's order; with fewer than 2 such points, the same line through the start of the
path mapped by the local transform (the record's ``direction_px``, the mean of the whole path,
would be a door's chord, not its first direction), and the demo's ``direction_px`` mapped
through it only for a path of fewer than 2 points.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from typing import Any

import cv2
import numpy as np

from skills.affordance.features import FeatureMap
from skills.affordance.image import ObjectImage
from skills.affordance.retrieval import FeatureCache


@dataclass
class Match:
    """One transferred pixel: target crop pixel (u, v), confidence in [0, 1], whether the
    match is mutual, and its cost (feature distance + position term)."""

    px: np.ndarray
    confidence: float
    mutual: bool
    cost: float


def _positions(fm: FeatureMap) -> tuple[np.ndarray, np.ndarray]:
    """Centroid and per-axis spread (cells) of the object's cells."""
    ij = np.argwhere(fm.mask).astype(float)
    return ij.mean(axis=0), np.maximum(ij.std(axis=0), 0.5)


def _costs(f: np.ndarray, pos: np.ndarray, F: np.ndarray, P: np.ndarray, lam: float
           ) -> np.ndarray:
    d = np.sqrt(np.maximum(np.sum((F - f) ** 2, axis=1), 0.0))
    return d + lam * np.linalg.norm(P - pos, axis=1)


def match_pixel(src: FeatureMap, tgt: FeatureMap, px: np.ndarray, lam: float = 0.6,
                tau: float = 0.05) -> Match:
    """The target pixel of source crop pixel ``px`` (u, v); see the module's docstring."""
    px = np.asarray(px, float)
    c_s, s_s = _positions(src)
    c_t, s_t = _positions(tgt)
    ij_s = src.cell_of(px)
    frac_s = src.frac_of(px)
    f = src.F[ij_s[0], ij_s[1]]
    T, ij_t = tgt.masked()
    P_t = (ij_t - c_t) / s_t
    cost = _costs(f, (frac_s - c_s) / s_s, T, P_t, lam)
    b = int(np.argmin(cost))
    best = ij_t[b]
    # the refinement window and the ratio test's exclusion, in target pixels: one (coarser)
    # cell around the best, and twice that
    reach = max(max(src.cell_px), max(tgt.cell_px))
    dist_px = np.linalg.norm(tgt.px_of(ij_t) - tgt.px_of(best), axis=1)
    near = dist_px <= reach
    w = np.exp(-(cost[near] - cost[b]) / tau)
    cell = (w[:, None] * ij_t[near]).sum(axis=0) / w.sum()
    cell = cell + np.clip(frac_s - ij_s, -0.5, 0.5) * (s_t / s_s)   # the sub-cell offset
    far = cost[dist_px > 2.0 * reach]
    second = float(far.min()) if len(far) else np.inf
    conf = float(np.clip(1.0 - cost[b] / second, 0.0, 1.0)) if np.isfinite(second) else 1.0
    S, ij_src = src.masked()
    back = _costs(T[b], P_t[b], S, (ij_src - c_s) / s_s, lam)
    mutual = bool(np.max(np.abs(ij_src[int(np.argmin(back))] - ij_s)) <= 1)
    return Match(px=tgt.px_of(cell), confidence=conf if mutual else 0.5 * conf, mutual=mutual,
                 cost=float(cost[b]))


def local_similarity(src: FeatureMap, tgt: FeatureMap, px_s: np.ndarray, px_t: np.ndarray,
                     radius_cells: int = 3, lam: float = 0.6) -> np.ndarray:
    """(2, 3) similarity (rotation, scale, shift) taking source pixels near ``px_s`` to the
    target, fitted by RANSAC (opencv) on the mutual matches of the object cells within
    ``radius_cells`` of it, then shifted so ``px_s`` lands on ``px_t``.  With fewer than 3
    mutual matches: the masks' relative scale, no rotation."""
    ij0 = src.cell_of(px_s)
    ij = np.argwhere(src.mask)
    ij = ij[np.max(np.abs(ij - ij0), axis=1) <= radius_cells]
    a, b = [], []
    for cell in ij:
        p = src.px_of(cell)
        m = match_pixel(src, tgt, p, lam=lam)
        if m.mutual:
            a.append(p)
            b.append(m.px)
    A = None
    if len(a) >= 3:
        cell_t = float(np.mean(tgt.cell_px))
        A, _ = cv2.estimateAffinePartial2D(np.asarray(a, np.float32),
                                           np.asarray(b, np.float32), method=cv2.RANSAC,
                                           ransacReprojThreshold=1.5 * cell_t)
    if A is None:
        _, s_s = _positions(src)
        _, s_t = _positions(tgt)
        k = float(np.mean(s_t * np.array(tgt.cell_px[::-1]))
                  / np.mean(s_s * np.array(src.cell_px[::-1])))
        A = np.array([[k, 0.0, 0.0], [0.0, k, 0.0]])
    A = np.asarray(A, float)
    A[:, 2] += np.asarray(px_t, float) - (A[:, :2] @ np.asarray(px_s, float) + A[:, 2])
    return A


def ransac_line(pts: np.ndarray, threshold: float, iterations: int = 200,
                rng: np.random.Generator | None = None) -> tuple[np.ndarray, np.ndarray,
                                                                   np.ndarray]:
    """Robust 2D line through (N, 2) points, N >= 2: (point on it, unit direction, inlier
    mask).  Hypotheses from every pair (or ``iterations`` random pairs when N > 40, drawn
    with ``rng``), the most inliers within ``threshold`` win, then a least-squares refit on
    them (cv2.fitLine).  The direction is oriented along the points' order."""
    P = np.asarray(pts, float)
    n = len(P)
    if n < 2:
        raise ValueError(f"a line needs 2 points, got {n}: {P.tolist()}")
    if n <= 40:
        pairs = list(combinations(range(n), 2))
    else:
        rng = rng if rng is not None else np.random.default_rng(0)
        pairs = [tuple(rng.choice(n, 2, replace=False)) for _ in range(iterations)]
    best = np.zeros(n, bool)
    for i, j in pairs:
        d = P[j] - P[i]
        L = np.linalg.norm(d)
        if L < 1e-9:
            continue
        nrm = np.array([-d[1], d[0]]) / L
        inl = np.abs((P - P[i]) @ nrm) <= threshold
        if inl.sum() > best.sum():
            best = inl
    if best.sum() < 2:
        best = np.ones(n, bool)
    line = cv2.fitLine(np.asarray(P[best], np.float32), cv2.DIST_L2, 0, 0.01, 0.01)
    vx, vy, x0, y0 = np.asarray(line, float).ravel()
    u = np.array([vx, vy], float)
    t = (P[best] - [x0, y0]) @ u
    if len(t) > 1 and np.ptp(t) > 0 and np.corrcoef(np.arange(len(t)), t)[0, 1] < 0:
        u = -u
    return np.array([x0, y0], float), u / np.linalg.norm(u), best


@dataclass
class Transfer:
    """The demo's affordance on the observation's crop (target crop pixels).

    ``trajectory_how``: per point, 'match' (dense correspondence) or 'similarity' (the local
    transform); ``direction_source``: 'ransac' or 'similarity'."""

    contact: Match
    trajectory_px: np.ndarray
    trajectory_confidence: np.ndarray
    trajectory_how: list[str]
    direction_px: np.ndarray
    direction_source: str
    direction_inliers: int
    similarity: np.ndarray


def transfer(src: FeatureMap, tgt: FeatureMap, contact_px: np.ndarray,
             trajectory_px: np.ndarray, direction_px: np.ndarray, lam: float = 0.6,
             min_confidence: float = 0.05, early: int = 6) -> Transfer:
    """Transfer contact, trajectory and direction from the demo's ``src`` to ``tgt``; the
    direction's line goes through the contact and the first ``early`` matched points (the
    start of the motion: a door's path curves away from its first direction)."""
    contact = match_pixel(src, tgt, contact_px, lam=lam)
    A = local_similarity(src, tgt, contact_px, contact.px, lam=lam)
    traj = np.asarray(trajectory_px, float).reshape(-1, 2)
    out_px, conf, how = [], [], []
    for p in traj:
        f = src.frac_of(p)
        ij = src.cell_of(p)
        inside = bool(np.all(f > -0.5) and f[0] < src.F.shape[0] - 0.5
                      and f[1] < src.F.shape[1] - 0.5 and src.mask[ij[0], ij[1]])
        m = match_pixel(src, tgt, p, lam=lam) if inside else None
        if m is not None and m.mutual and m.confidence >= min_confidence:
            out_px.append(m.px)
            conf.append(m.confidence)
            how.append("match")
        else:
            out_px.append(A[:, :2] @ p + A[:, 2])
            conf.append(0.0)
            how.append("similarity")
    traj_t = np.array(out_px, float).reshape(-1, 2)
    matched = [i for i, h in enumerate(how) if h == "match"][:early]
    if len(matched) >= 2:
        pts = np.vstack([contact.px[None, :], traj_t[matched]])
        _, u, inl = ransac_line(pts, threshold=1.0 * float(np.mean(tgt.cell_px)))
        return Transfer(contact, traj_t, np.array(conf), how, u, "ransac", int(inl.sum()), A)
    if len(traj_t) >= 2:        # the start of the path, every point through the transform
        pts = np.vstack([contact.px[None, :], traj_t[:early]])
        _, u, inl = ransac_line(pts, threshold=1.0 * float(np.mean(tgt.cell_px)))
        return Transfer(contact, traj_t, np.array(conf), how, u, "similarity", int(inl.sum()),
                        A)
    d = A[:, :2] @ np.asarray(direction_px, float)
    n = np.linalg.norm(d)
    if n < 1e-9:
        raise ValueError(f"direction {direction_px} maps to zero through {A.tolist()}")
    return Transfer(contact, traj_t, np.array(conf), how, d / n, "similarity", 0, A)


def transfer_images(src: ObjectImage, tgt: ObjectImage, contact_px: np.ndarray,
                    trajectory_px: np.ndarray, direction_px: np.ndarray,
                    cache: FeatureCache | None = None, **kwargs: Any) -> Transfer:
    """``transfer`` from the demo's crop ``src`` to the observation's ``tgt``, with the
    features from ``cache`` (the demo's map, and the observation's fine map that
    ``retrieve`` has already made).  On the recorded memory (leave-one-out) the fine target
    halves the contact error against the coarse one (median 3.2 vs 5.9 px)."""
    cache = cache if cache is not None else FeatureCache()
    return transfer(cache.get(src), cache.get(tgt, fine=True), contact_px, trajectory_px,
                    direction_px, **kwargs)
