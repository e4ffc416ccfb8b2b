"""The user's mouth from one RGB-D frame: the lips by colour, the head as a sphere.

1. lips = strongly saturated red pixels (HSV), the largest connected blob; their 3-D points from
   the frame's depth;
2. head = skin-coloured points (low-saturation orange) near the lips, fitted with a sphere
   (RANSAC over 4-point spheres, then a least-squares refit on the inliers): ``head_centre``,
   ``head_radius``;
3. ``position`` = the lips' centroid projected radially onto the head sphere (the lips lie on
   the face's surface; their visible points are biased toward the camera), ``face_dir`` = the
   horizontal unit vector from the head centre toward the lips.

The camera must already look at the user (a ``lookAt user`` step in the tree).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, ClassVar

import cv2
import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.perception.cloud import pixel_points
from skills.perception.frame import Frame
from skills.perception.types import MouthEstimate


@dataclass(frozen=True)
class MouthParams:
    """detect_mouth's tuning (``skill_params: {detect_mouth: {...}}`` in a world file)."""

    min_lips_px: int = 12                       # a red blob smaller than this is not lips
    min_head_points: int = 150                  # skin points on the head sphere to trust it
    head_radius_m: tuple[float, float] = (0.05, 0.15)   # plausible head sizes
    search_radius_m: float = 0.25    # skin points this close to the lips are head candidates
    min_head_relief_m: float = 0.008  # a head's points stand out of their best plane by this
                                      # (RMS); a flat skin-coloured patch (a table) does not
    seed: int = 0                    # the sphere fit's draws


DEFAULTS = MouthParams()
MIN_LIPS_PX = DEFAULTS.min_lips_px
HEAD_RADIUS = DEFAULTS.head_radius_m


def _hsv(frame: Frame) -> np.ndarray:
    return cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2HSV)


def lips_blobs(frame: Frame, max_blobs: int = 4,
               min_px: int = MIN_LIPS_PX) -> list[np.ndarray]:
    """Strongly saturated red (hue within ~14 deg of red), as connected blobs, largest first:
    the lips are one of them (a red object elsewhere in view may be bigger)."""
    hsv = _hsv(frame)
    h, s, v = hsv[:, :, 0].astype(int), hsv[:, :, 1], hsv[:, :, 2]
    red = ((h <= 7) | (h >= 173)) & (s > 150) & (v > 70) & np.isfinite(frame.depth)
    n, lab, stats, _ = cv2.connectedComponentsWithStats(red.astype(np.uint8), connectivity=8)
    order = 1 + np.argsort(-stats[1:, cv2.CC_STAT_AREA])
    return [lab == k for k in order[:max_blobs] if stats[k, cv2.CC_STAT_AREA] >= min_px]


def lips_mask(frame: Frame) -> np.ndarray:
    """The largest red blob (empty when there is none)."""
    blobs = lips_blobs(frame, 1)
    return blobs[0] if blobs else np.zeros(frame.depth.shape, bool)


def skin_mask(frame: Frame) -> np.ndarray:
    """Skin: an orange hue of low-to-middle saturation, not dark (shading varies value)."""
    hsv = _hsv(frame)
    h, s, v = hsv[:, :, 0].astype(int), hsv[:, :, 1], hsv[:, :, 2]
    return (h >= 4) & (h <= 18) & (s > 35) & (s < 130) & (v > 90) & np.isfinite(frame.depth)


def _sphere_lsq(pts: np.ndarray) -> tuple[np.ndarray, float]:
    """Algebraic least-squares sphere: |p|^2 = 2 c.p + (r^2 - |c|^2)."""
    A = np.column_stack([2 * pts, np.ones(len(pts))])
    b = (pts ** 2).sum(axis=1)
    x, *_ = np.linalg.lstsq(A, b, rcond=None)
    c = x[:3]
    r2 = x[3] + c @ c
    return c, float(np.sqrt(max(r2, 0.0)))


def fit_sphere(pts: np.ndarray, rng: np.random.Generator, tol: float = 0.003,
               iters: int = 200, radius=HEAD_RADIUS) -> tuple[np.ndarray, float, np.ndarray]:
    """RANSAC sphere (4-point samples) then least-squares refits: (centre, radius, inliers)."""
    best = np.zeros(len(pts), bool)
    for _ in range(iters):
        idx = rng.choice(len(pts), 4, replace=False)
        try:
            c, r = _sphere_lsq(pts[idx])
        except np.linalg.LinAlgError:
            continue
        if not (radius[0] <= r <= radius[1]):
            continue
        inl = np.abs(np.linalg.norm(pts - c, axis=1) - r) < tol
        if inl.sum() > best.sum():
            best = inl
    if best.sum() < 4:
        return np.zeros(3), 0.0, best
    c, r = _sphere_lsq(pts[best])
    for _ in range(2):
        best = np.abs(np.linalg.norm(pts - c, axis=1) - r) < tol
        c, r = _sphere_lsq(pts[best])
    return c, r, best


def detect_mouth(frame: Frame, params: MouthParams = DEFAULTS) -> MouthEstimate | str:
    """The lips' centre, the face direction and the head sphere, or a reason string.

    Each red blob is tried (largest first); the lips are the one on the best-supported head
    sphere (a red thing on a wooden table can sit on a poor "head" of table points)."""
    blobs = lips_blobs(frame, min_px=params.min_lips_px)
    if not blobs:
        return f"no lips in view (no red blob of {params.min_lips_px} pixels)"
    why, best = "", None
    for lips in blobs:
        out = _mouth_from_lips(frame, lips, np.random.default_rng(params.seed), params)
        if isinstance(out, MouthEstimate):
            if best is None or out.n_points > best.n_points:
                best = out
        else:
            why = why or out
    if best is not None:
        return best
    return why if len(blobs) == 1 else f"{why} (and {len(blobs) - 1} other red blobs)"


def _relief(pts: np.ndarray) -> float:
    """RMS distance (m) of points from their least-squares plane: ~0 for a flat patch, a few
    cm for the visible half of a head."""
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) < 3:
        return 0.0
    X = pts - pts.mean(axis=0)
    return float(np.sqrt(max(np.linalg.eigvalsh(X.T @ X / len(X))[0], 0.0)))


def _mouth_from_lips(frame: Frame, lips: np.ndarray, rng: np.random.Generator,
                     params: MouthParams = DEFAULTS) -> MouthEstimate | str:
    n_lips = int(lips.sum())
    lp = pixel_points(frame, np.flatnonzero(lips.reshape(-1)))
    lips_c = np.median(lp, axis=0)
    skin = skin_mask(frame).reshape(-1)
    sp = pixel_points(frame, np.flatnonzero(skin))
    sp = sp[np.linalg.norm(sp - lips_c, axis=1) < params.search_radius_m]
    if len(sp) > 6000:
        sp = sp[rng.choice(len(sp), 6000, replace=False)]
    if len(sp) < params.min_head_points:
        return f"too few head points ({len(sp)} skin-coloured points near the lips)"
    c, r, inl = fit_sphere(sp, rng, radius=params.head_radius_m)
    n_in = int(inl.sum())
    if n_in < params.min_head_points or r <= 0:
        return f"too few head points ({n_in} on a sphere of {params.head_radius_m} m radius)"
    relief = _relief(sp[inl])
    if relief < params.min_head_relief_m:
        return (f"no head: the skin-coloured points near the red blob are flat ({relief * 1000:.1f}"
                f" mm from a plane, RMS), a surface rather than a face")
    d = lips_c - c
    if not (0.5 * r < np.linalg.norm(d) < 1.5 * r):
        return f"the lips are not on the head ({np.linalg.norm(d):.3f} m from its centre)"
    # the lips' centre: mid-range across and up the face (the visible lip points crowd on the
    # camera's side of the patch, so their mean is biased), at their distance from the centre
    f0 = np.array([d[0], d[1], 0.0]) / max(np.linalg.norm(d[:2]), 1e-9)
    side = np.cross([0.0, 0.0, 1.0], f0)
    rel = lp - c
    mid = (c + f0 * np.median(rel @ f0)
           + side * np.mean(np.percentile(rel @ side, [3, 97]))
           + np.array([0.0, 0.0, np.mean(np.percentile(rel[:, 2], [3, 97]))]))
    d = mid - c
    position = c + d / np.linalg.norm(d) * float(np.median(np.linalg.norm(rel, axis=1)))
    f = np.array([d[0], d[1], 0.0])
    if np.linalg.norm(f) < 1e-6:
        return "the lips are straight above or below the head centre"
    f /= np.linalg.norm(f)
    conf = min(1.0, n_lips / 60.0) * min(1.0, n_in / 600.0)
    return MouthEstimate(position=position, face_dir=f, head_centre=c, head_radius=r,
                         confidence=float(conf), n_points=n_in)


class DetectMouth(Skill):
    """Skill plug-in: capture an RGB-D frame (camera pointed at the user) and find the mouth."""

    name = "detect_mouth"
    description = "Find the user's lips (red, RGB) and head sphere (skin, depth): mouth pose."
    params = (
        Param("mouth", "MouthEstimate", "out", "the lips' centre and the face direction"),
    )
    tuning: ClassVar[type] = MouthParams

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        frame = self.ctx.camera.capture()
        t0 = time.perf_counter()
        out = detect_mouth(frame, params_for(MouthParams, self.ctx, self.name))
        dt = time.perf_counter() - t0
        if isinstance(out, str):
            return SkillResult.failure(out, detect_s=round(dt, 4))
        res = SkillResult.success(mouth=out)
        res.info = {"detect_s": round(dt, 4), "mouth": out.to_log()}
        return res
