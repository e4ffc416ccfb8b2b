"""The front an articulated part's face lies in: the connected patch of the face plane's
points that holds the face, as a rectangle in the plane's (u, v) coordinates.

Two 1-D runs (the densest contiguous span along u, then along v, separately) joined what
merely lines up: a side table whose back face lay in a cabinet door's plane, 25 cm to its
right, made the cabinet's front 0.89 m wide and reach down to the floor.  The patch is
found on a raster instead (OpenCV), gaps up to ``bridge_m`` closed (a handle's shadow)."""

from __future__ import annotations

import cv2
import numpy as np


def connected_span(ab: np.ndarray, seed_ab: np.ndarray, cell_m: float = 0.01,
                   bridge_m: float = 0.08) -> tuple[tuple[float, float], tuple[float, float]]:
    """((a_lo, a_hi), (b_lo, b_hi)), m: the extent of the (N, 2) points ``ab`` connected to
    the point nearest ``seed_ab`` on a ``cell_m`` raster closed over ``bridge_m`` gaps
    (the 0.05 / 99.95 percentiles of the patch's own points)."""
    ab = np.asarray(ab, float).reshape(-1, 2)
    lo = ab.min(axis=0) - bridge_m
    ij = np.floor((ab - lo) / cell_m).astype(int)
    grid = np.zeros(ij.max(axis=0) + int(np.ceil(bridge_m / cell_m)) + 2, np.uint8)
    grid[ij[:, 0], ij[:, 1]] = 1
    k = 2 * int(np.ceil(bridge_m / cell_m / 2)) + 1
    grid = cv2.morphologyEx(grid, cv2.MORPH_CLOSE, np.ones((k, k), np.uint8))
    _, labels = cv2.connectedComponents(grid, connectivity=4)
    nearest = int(np.argmin(np.linalg.norm(ab - np.asarray(seed_ab, float), axis=1)))
    mine = labels[ij[:, 0], ij[:, 1]] == labels[ij[nearest, 0], ij[nearest, 1]]
    a, b = ab[mine, 0], ab[mine, 1]
    return ((float(np.percentile(a, 0.05)), float(np.percentile(a, 99.95))),
            (float(np.percentile(b, 0.05)), float(np.percentile(b, 99.95))))
