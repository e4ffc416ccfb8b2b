"""A known object's sparse model (SIFT keypoints with 3-D positions in the object frame, built
offline from rendered views) and the matching and clustering of image features against it;
used by skills/perception/known_object.py."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from skills.perception.frame import Frame, depth_to_points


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
