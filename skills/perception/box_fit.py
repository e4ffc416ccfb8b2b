"""An upright box from the points of one cluster standing on a surface: its footprint is the
minimum-area rectangle (OpenCV) of the points seen from above -- the top face's (which an
elevated camera sees whole) and the visible sides' (on the footprint's edges) -- its height
from its top to the surface.  The fit's residual is the side points' distance to the
rectangle's nearest edge (the nearest 90 %): a cylinder's sides bulge from it, a box's lie on
it."""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from skills.perception.cluster_parts import cap_and_side
from skills.perception.free_object_types import BoxEstimate, SurfaceEstimate


def edge_distance(xy: np.ndarray, centre: np.ndarray, u: np.ndarray,
                  half: tuple[float, float]) -> np.ndarray:
    """The (N, 2) points' distance to the rectangle's boundary (m): inside or out."""
    d = np.asarray(xy, float) - centre
    v = np.array([-u[1], u[0]])
    a, b = np.abs(d @ u) - half[0], np.abs(d @ v) - half[1]
    outside = np.hypot(np.maximum(a, 0.0), np.maximum(b, 0.0))
    return np.where((a <= 0) & (b <= 0), np.minimum(-a, -b), outside)


def fit_box(pts: np.ndarray, s: SurfaceEstimate, p: Any) -> BoxEstimate | str:
    """The box the cluster ``pts`` (N, 3, world m) is, standing on ``s``, or why it is none.

    ``p`` holds ``max_box_half_m`` (a side's half length, at most) and ``max_box_rms_m``."""
    top, cap, side, at = cap_and_side(pts, s)
    if len(cap) < 10 or len(side) < 20:
        return f"{len(cap)} top and {len(side)} side points {at}: no flat-topped box"
    xy = np.vstack([cap[:, :2], side[:, :2]])
    _, _, angle = cv2.minAreaRect(xy.astype(np.float32))
    a = np.radians(angle)
    u = np.array([np.cos(a), np.sin(a)])
    v = np.array([-u[1], u[0]])
    # the sides from percentiles (a few stray edge pixels do not widen it)
    (a_lo, a_hi), (b_lo, b_hi) = (np.percentile(xy @ d, [1.0, 99.0]) for d in (u, v))
    centre = 0.5 * (a_lo + a_hi) * u + 0.5 * (b_lo + b_hi) * v
    half = (float(0.5 * (a_hi - a_lo)), float(0.5 * (b_hi - b_lo)))
    if half[0] < half[1]:            # u along the longer side: one convention for the grasp
        u, half = v, (half[1], half[0])
    if max(half) > p.max_box_half_m:
        return f"no box {at}: a side {2 * max(half) * 100:.0f} cm long"
    d = np.sort(edge_distance(side[:, :2], centre, u, half) ** 2)
    rms = float(np.sqrt(np.mean(d[:max(1, int(0.9 * len(d)))])))   # flying edge pixels out
    if rms > p.max_box_rms_m:
        return f"no upright box {at} (its sides {rms * 1000:.1f} mm rms off a rectangle)"
    return BoxEstimate(np.array([centre[0], centre[1], s.z]), np.append(u, 0.0), half,
                       top - s.z, s, rms, int(len(pts)))
