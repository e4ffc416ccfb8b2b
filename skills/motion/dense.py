"""Configurations densely along a joint path, for the collision re-checks of both checkers."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np


def dense_configurations(path: np.ndarray, resolution: float) -> Iterator[tuple[int, np.ndarray]]:
    """(segment index, q) with at most ``resolution`` rad of any joint between two, along the
    polyline ``path`` (K, dof), its last configuration included."""
    for i in range(len(path) - 1):
        steps = max(1, int(np.ceil(np.max(np.abs(path[i + 1] - path[i])) / resolution)))
        for s in range(steps + (1 if i == len(path) - 2 else 0)):
            yield i, path[i] + (path[i + 1] - path[i]) * (s / steps)
