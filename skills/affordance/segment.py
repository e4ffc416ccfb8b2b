"""An object's mask from depth alone: what a demonstration's image and an observation share.

The pixels kept are the points ahead of the robot's base inside a region of interest, above
the floor plane (the lowest horizontal plane in view), not a wall behind the object; they are
split where the depth jumps and the connected component nearest ``near_world`` (or the
largest) is the object.  Given a perceived articulated part, the region is the slab of the
object its face belongs to (the face's plane, the front's rectangle ``body_point`` /
``body_half`` grown by a margin), so the table a microwave stands on is not part of it.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from skills.perception.articulated_types import PartEstimate
from skills.perception.frame import RGBDFrame, depth_to_points


@dataclass(frozen=True)
class SegmentParams:
    """object_mask's tuning (metres unless named)."""

    roi_ahead: tuple[float, float] = (0.3, 1.8)   # ahead of the base (its x)
    roi_half_width: float = 1.0                   # either side of the base (its y)
    above_floor: float = 0.02                     # a point this high above the floor plane
    depth_jump: float = 0.03                      # a neighbour this much farther: an edge
    behind_m: float = 0.8                         # an object's depth behind its near point
    front_m: float = 0.65                         # a part's reach in front of its face (open)
    margin_m: float = 0.03                        # around a part's front rectangle
    min_pixels: int = 200


def floor_height(P: np.ndarray) -> float:
    """The floor plane's height (world z, m): the mode of the lowest points' heights."""
    z = P[..., 2][np.isfinite(P[..., 2])]
    if z.size == 0:
        raise ValueError("the depth image has no returns")
    low = z[z <= np.percentile(z, 5) + 0.05]
    hist, edges = np.histogram(low, bins=max(1, int((low.max() - low.min()) / 0.005) + 1))
    i = int(np.argmax(hist))
    return float(0.5 * (edges[i] + edges[i + 1]))


def _edges(depth: np.ndarray, jump: float) -> np.ndarray:
    """Pixels next to a depth jump of more than ``jump`` m between two returns (a missing
    return is no edge: the sensor drops speckles on surfaces seen at a grazing angle)."""
    d = depth.astype(np.float64)
    e = np.zeros(d.shape, bool)
    with np.errstate(invalid="ignore"):
        dv = np.abs(np.diff(d, axis=0)) > jump
        du = np.abs(np.diff(d, axis=1)) > jump
    e[1:, :] |= dv
    e[:-1, :] |= dv
    e[:, 1:] |= du
    e[:, :-1] |= du
    return e


def support_height(P: np.ndarray, part: PartEstimate, floor: float,
                   p: SegmentParams) -> float:
    """The height (world z, m) the part's object stands on: the floor, or a table whose top
    is what most of the points in front of the object's lower edge (and of an open part)
    lie on."""
    n, u, v = (np.asarray(x, float) for x in (part.normal, part.u, part.v))
    rel = P - np.asarray(part.body_point, float)
    c_now = max(0.0, float((part.face_now()[0] - part.body_point) @ n))
    with np.errstate(invalid="ignore"):
        a, b, c = rel @ u, rel @ v, rel @ n
        sel = ((np.abs(a) <= part.body_half[0]) & (c > c_now + 0.05) & (c < p.front_m)
               & (b < -part.body_half[1] + 0.03) & (P[..., 2] > floor + p.above_floor))
    z = P[..., 2][sel]
    if z.size < p.min_pixels:
        return floor
    hist, edges = np.histogram(z, bins=np.arange(z.min(), z.max() + 0.02, 0.01))
    i = int(np.argmax(hist))
    top = float(edges[i + 1])
    return top if hist[i] >= p.min_pixels and top > floor + 0.05 else floor


def _part_region(P: np.ndarray, part: PartEstimate, p: SegmentParams) -> np.ndarray:
    """Pixels in the slab of the object ``part``'s face belongs to."""
    n, u, v = (np.asarray(x, float) for x in (part.normal, part.u, part.v))
    rel = P - np.asarray(part.body_point, float)
    with np.errstate(invalid="ignore"):
        a, b, c = rel @ u, rel @ v, rel @ n
        return ((np.abs(a) <= part.body_half[0] + p.margin_m)
                & (b <= part.body_half[1] + p.margin_m)
                & (c <= p.front_m) & (c >= -p.behind_m))


def object_mask(frame: RGBDFrame, T_world_base: np.ndarray,
                near_world: np.ndarray | None = None, part: PartEstimate | None = None,
                params: SegmentParams = SegmentParams()) -> np.ndarray:
    """(H, W) bool: the object's pixels in ``frame``, from its depth alone.

    ``near_world`` (3,) world m picks the component nearest it (default: a part's face
    centre, else the largest); ``part`` bounds the region to its object.  Raises ValueError
    when no component of ``min_pixels`` is left."""
    p = params
    P = depth_to_points(frame)
    T_base_world = np.linalg.inv(np.asarray(T_world_base, float))
    rel = P @ T_base_world[:3, :3].T + T_base_world[:3, 3]
    floor = floor_height(P)
    if part is not None:
        floor = support_height(P, part, floor, p)
    with np.errstate(invalid="ignore"):
        keep = ((rel[..., 0] >= p.roi_ahead[0]) & (rel[..., 0] <= p.roi_ahead[1])
                & (np.abs(rel[..., 1]) <= p.roi_half_width)
                & (P[..., 2] >= floor + p.above_floor))
    if near_world is None and part is not None:
        near_world = np.asarray(part.face_now()[0], float)
    if part is not None:
        keep &= _part_region(P, part, p)
    elif near_world is not None:      # a wall behind: farther from the base than the object
        near_rel = T_base_world[:3, :3] @ np.asarray(near_world, float) + T_base_world[:3, 3]
        with np.errstate(invalid="ignore"):
            keep &= rel[..., 0] <= near_rel[0] + p.behind_m
    allowed = keep | ~np.isfinite(frame.depth)    # what growing the mask back may take
    kernel = np.ones((5, 5), np.uint8)     # bridge the speckles of missing returns
    keep = cv2.morphologyEx(keep.astype(np.uint8), cv2.MORPH_CLOSE, kernel).astype(bool)
    keep &= ~_edges(frame.depth, p.depth_jump)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(keep.astype(np.uint8), connectivity=4)
    big = [i for i in range(1, n) if stats[i, cv2.CC_STAT_AREA] >= p.min_pixels]
    if not big:
        raise ValueError(f"no object of {p.min_pixels} px in view ({int(keep.sum())} px kept)")
    if near_world is not None:
        pts = P.reshape(-1, 3)
        lab = labels.ravel()

        def dist(i: int) -> float:
            sel = pts[lab == i]
            return float(np.nanmin(np.linalg.norm(sel - near_world, axis=1)))

        best = min(big, key=dist)
    else:
        best = max(big, key=lambda i: int(stats[i, cv2.CC_STAT_AREA]))
    mask = labels == best
    if part is not None:     # the object's region: its pieces split by depth jumps (an open
        mask |= np.isin(labels, big)    # drawer in front of its carcass) are all of it
    # the edge pixels taken out to split objects go back where they border the object
    grown = cv2.dilate(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    mask = grown & (np.isfinite(frame.depth) | mask)
    closed = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_CLOSE, kernel).astype(bool)
    # a missing return (speckles on a side seen at a grazing angle) among the object's pixels
    # is the object's
    share = cv2.blur(closed.astype(np.float32), (9, 9))
    closed |= ~np.isfinite(frame.depth) & (share > 0.5)
    return closed & allowed
