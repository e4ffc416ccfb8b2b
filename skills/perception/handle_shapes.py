"""Shapes of a door handle in a depth frame: lever bar and stem (circle fits, runs along the
bar, edge line pairs), a knob's cap (sphere fit); helpers of skills/perception/handle.py."""

from __future__ import annotations

import math

import cv2
import numpy as np

from skills.perception.cloud import (
    curvature_edges,
    depth_edges,
    organized_normals,
    unit,
)
from skills.perception.frame import Frame, camera_rays


def _fit_circle(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float] | None:
    """Algebraic (Kasa) circle fit followed by a few Gauss-Newton steps: (cx, cy, r)."""
    if len(x) < 8:
        return None
    A = np.column_stack([x, y, np.ones_like(x)])
    b = x * x + y * y
    try:
        sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    except np.linalg.LinAlgError:
        return None
    cx, cy = sol[0] / 2, sol[1] / 2
    r2 = sol[2] + cx * cx + cy * cy
    if not np.isfinite(r2) or r2 <= 0:
        return None
    r = float(np.sqrt(r2))
    for _ in range(10):  # geometric refinement
        dx, dy = x - cx, y - cy
        d = np.hypot(dx, dy)
        d = np.where(d < 1e-9, 1e-9, d)
        res = d - r
        J = np.column_stack([-dx / d, -dy / d, -np.ones_like(d)])
        try:
            step, *_ = np.linalg.lstsq(J, -res, rcond=None)
        except np.linalg.LinAlgError:
            break
        cx, cy, r = cx + step[0], cy + step[1], r + step[2]
        if np.linalg.norm(step) < 1e-7:
            break
    if not (np.isfinite(cx) and np.isfinite(cy) and np.isfinite(r)) or r <= 0:
        return None
    return float(cx), float(cy), float(r)


def _largest_run(values: np.ndarray, bin_size: float, max_gap: float) -> tuple[float, float]:
    """The [lo, hi] span of the densest contiguous run of 1-D values (gaps <= max_gap)."""
    lo0 = values.min()
    idx = np.floor((values - lo0) / bin_size).astype(int)
    counts = np.bincount(idx)
    occupied = np.flatnonzero(counts > 0)
    gap_bins = int(np.ceil(max_gap / bin_size))
    splits = np.flatnonzero(np.diff(occupied) > gap_bins)
    starts = np.concatenate([[0], splits + 1])
    ends = np.concatenate([splits, [len(occupied) - 1]])
    best, best_n = (0, len(occupied) - 1), -1
    for s, e in zip(starts, ends, strict=True):
        n = counts[occupied[s]:occupied[e] + 1].sum()
        if n > best_n:
            best, best_n = (s, e), n
    lo_bin, hi_bin = occupied[best[0]], occupied[best[1]]
    sel = values[(idx >= lo_bin) & (idx <= hi_bin)]
    return float(np.percentile(sel, 0.05)), float(np.percentile(sel, 99.95))


def _bar_part(s: np.ndarray, s_lo: float, s_hi: float) -> np.ndarray:
    """Points of the bar alone: past the stem (~2.5 cm across) and short of the tip's face."""
    bar = (s > s_lo + 0.035) & (s < s_hi - 0.008)
    if bar.sum() < 20:
        span = s_hi - s_lo
        bar = (s > s_lo + 0.35 * span) & (s < s_hi - 0.08 * span)
    return bar


def _occluded(occluder: np.ndarray, pix: np.ndarray, window: int = 7) -> np.ndarray:
    """For flat pixel indices ``pix``: is an occluder pixel within a ``window`` square?"""
    H, W = occluder.shape
    r = window // 2
    vs, us = np.divmod(pix, W)
    hit = np.zeros(len(pix), bool)
    for dv in range(-r, r + 1):
        for du in range(-r, r + 1):
            hit |= occluder[np.clip(vs + dv, 0, H - 1), np.clip(us + du, 0, W - 1)]
    return hit

def _lever_pose(hp, m, e1, bpix, dist_img, p0, n, u, v, a_lo, a_hi, protrusion):
    """Pivot, bar direction, length and radius of a lever from its cluster (thesis 3.5 + fits).

    PCA of the cluster in the door plane gives the bar's line; the pivot end is the end with
    the stem (closer to the door); a circle fit of the bar's cross-section gives its standoff
    and radius; the stem's far side gives the pivot along the bar.
    """
    d1 = unit(e1[0] * u + e1[1] * v)
    e2 = np.cross(n, d1)
    s = (hp - p0) @ d1
    q = (hp - p0) @ e2
    h = (hp - p0) @ n

    # ---- 5. which end is the pivot: the stem's points lie closer to the door
    s_lo, s_hi = np.percentile(s, 1.0), np.percentile(s, 99.0)
    span = s_hi - s_lo
    end_lo = s < s_lo + 0.25 * span
    end_hi = s > s_hi - 0.25 * span
    h_cue = float(np.mean(h[end_lo]) - np.mean(h[end_hi]))  # < 0: the low-s end is the stem
    a_mid = float(np.mean((hp - p0) @ u))
    # prior: the pivot end is nearer to the door's nearer vertical edge (the free edge)
    edge_sign = -1.0 if (a_mid - a_lo) < (a_hi - a_mid) else 1.0  # +1: free edge at +u
    lo_end_a = float(np.dot(d1, u)) * -1.0  # moving toward low s moves along u by this sign
    edge_cue = lo_end_a * edge_sign  # > 0: the low-s end points toward the free edge
    pivot_low = h_cue < 0 if abs(h_cue) > 0.004 else edge_cue > 0
    cues_agree = (h_cue < 0) == (edge_cue > 0)
    if not pivot_low:  # orient so that s grows from the pivot toward the tip
        d1, e2, s, q = -d1, -e2, -s, -q
        s_lo, s_hi = -s_hi, -s_lo
    # ---- refine the bar's direction on the bar-only part (away from the stem and the tip):
    # its visible surface is symmetric along the bar, so the in-plane slope is unbiased.
    span = s_hi - s_lo
    bar = _bar_part(s, s_lo, s_hi)
    if bar.sum() >= 20:
        k = np.polyfit(s[bar], q[bar], 1)[0]
        if abs(k) < 0.3:
            d1 = unit(d1 + k * e2)
            e2 = np.cross(n, d1)
            s = (hp - p0) @ d1
            q = (hp - p0) @ e2
            s_lo, s_hi = np.percentile(s, 1.0), np.percentile(s, 99.0)
            span = s_hi - s_lo
            bar = _bar_part(s, s_lo, s_hi)
    # ---- bar cross-section: circle fit -> the bar's axis (standoff from the door) and radius
    circ = _fit_circle(q[bar], h[bar]) if bar.sum() >= 8 else None
    if circ is not None and 0.004 <= circ[2] <= 0.025 and 0.0 < circ[1] < protrusion[1]:
        q_c, h_c, radius = circ
        fit_ok = True
    else:  # fallback: the bar's front surface minus a typical radius
        radius = 0.01
        q_c = float(np.median(q[bar])) if bar.any() else float(np.median(q))
        h_c = float(np.percentile(h[bar] if bar.any() else h, 95)) - radius
        fit_ok = False
    # ---- the pivot: the stem's axis. Its visible far side is the extreme at the pivot end.
    stem = (h < h_c - radius - 0.004) & (s < s_lo + min(0.035, 0.35 * span))
    s_pivot = float(np.percentile(s, 0.5)) + radius
    if stem.sum() >= 15:
        sc = _fit_circle(s[stem], q[stem])
        if sc is not None and 0.004 <= sc[2] <= 0.03 and abs(sc[0] - s_pivot) < 0.012:
            s_pivot = sc[0]
    s_tip = float(np.percentile(s, 99.5))
    length = s_tip - s_pivot
    pivot = p0 + s_pivot * d1 + q_c * e2 + h_c * n
    # ---- is an end hidden behind something nearer (e.g. the arm)?
    with np.errstate(invalid="ignore"):  # anything well in front of the handle's zone
        occluder = dist_img > protrusion[1] + 0.02
    occ = _occluded(occluder, bpix[m])
    tip_occluded = bool(np.any(occ & (s > s_tip - 0.015)))
    pivot_occluded = bool(np.any(occ & (s < s_lo + 0.02)))

    return {"pivot": pivot, "bar_dir": d1, "length": float(length), "radius": float(radius),
            "fit_ok": fit_ok, "cues_agree": cues_agree, "tip_occluded": tip_occluded,
            "pivot_occluded": pivot_occluded}


def _edge_segments(frame: Frame, band: np.ndarray, crop: tuple[int, int, int, int],
                   max_len_px: float) -> np.ndarray:
    """Probabilistic Hough segments (x1, y1, x2, y2, full-image px) on the 3-D edges near the
    protrusion band: depth discontinuities plus Canny on the 8-neighbour normal images."""
    r0, r1, c0, c1 = crop
    depth = frame.depth[r0:r1, c0:c1]
    Pc = camera_rays(frame.K, frame.height, frame.width)[r0:r1, c0:c1] * depth[:, :, None]
    normals = organized_normals(Pc.astype(np.float32))
    edges = depth_edges(depth) | curvature_edges(normals)
    near = cv2.dilate(band[r0:r1, c0:c1].astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    img = ((edges & near) * 255).astype(np.uint8)
    segs = cv2.HoughLinesP(img, 1, np.pi / 180, threshold=10, minLineLength=10, maxLineGap=3)
    if segs is None:
        return np.zeros((0, 4))
    segs = segs.reshape(-1, 4).astype(float) + [c0, r0, c0, r0]
    lengths = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1])
    return segs[lengths <= max_len_px]  # long lines are door edges, not a handle


def _parallel_pairs(segs: np.ndarray, gap_px: tuple[float, float],
                    max_angle_deg: float = 6.0) -> list[tuple[float, np.ndarray]]:
    """Pairs of near-parallel segments a bar's width apart: (overlap px, midpoint px)."""
    out = []
    d = segs[:, 2:] - segs[:, :2]
    ln = np.linalg.norm(d, axis=1)
    t = d / ln[:, None]
    for i in range(len(segs)):
        for j in range(i + 1, len(segs)):
            if abs(float(t[i] @ t[j])) < math.cos(math.radians(max_angle_deg)):
                continue
            nrm = np.array([-t[i][1], t[i][0]])
            mid_j = (segs[j, :2] + segs[j, 2:]) / 2
            gap = abs(float((mid_j - segs[i, :2]) @ nrm))
            if not gap_px[0] <= gap <= gap_px[1]:
                continue
            s = sorted([0.0, float(ln[i])])
            pj = [float((segs[j, :2] - segs[i, :2]) @ t[i]), float((segs[j, 2:] - segs[i, :2])
                                                                   @ t[i])]
            overlap = min(s[1], max(pj)) - max(s[0], min(pj))
            if overlap > 0.5 * min(ln[i], ln[j]):
                mid = (segs[i, :2] + segs[i, 2:] + segs[j, :2] + segs[j, 2:]) / 4
                out.append((overlap, mid))
    return out


def _fit_sphere(pts: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Algebraic least-squares sphere: (centre, radius)."""
    if len(pts) < 20:
        return None
    A = np.column_stack([2 * pts, np.ones(len(pts))])
    b = (pts * pts).sum(axis=1)
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    c = sol[:3]
    r2 = sol[3] + c @ c
    if r2 <= 0:
        return None
    return c, float(np.sqrt(r2))


def _knob_pose(hp: np.ndarray, p0: np.ndarray, n: np.ndarray) -> dict | None:
    """A ball knob's centre from a sphere fit of its cap (points well in front of the stem)."""
    h = (hp - p0) @ n
    cap = hp[h > h.max() - 0.03]
    fit = _fit_sphere(cap)
    if fit is None:
        return None
    c, r = fit
    for _ in range(2):  # drop stragglers (stem, rosette edges) and refit
        keep = np.abs(np.linalg.norm(cap - c, axis=1) - r) < 0.004
        if keep.sum() < 20:
            break
        fit = _fit_sphere(cap[keep])
        if fit is None:
            return None
        c, r = fit
    # a knob's cap, not the stub of a lever whose bar is hidden (its stem and bar root fit a
    # ~1.4 cm sphere; ball knobs fit 2-3 cm)
    if not 0.019 <= r <= 0.05:
        return None
    return {"pivot": c, "radius": r, "n_points": int(len(cap))}
