"""A cluster standing on a surface split the way both upright fits read it (a cylinder's in
free_object.py, a box's in box_fit.py): its top (99th percentile of height), the points of its
top face (within 6 mm of it) and of its sides (1.2 cm below the top down to 1 cm above the
surface), and where it is, for messages."""

from __future__ import annotations

import numpy as np

from skills.perception.free_object_types import SurfaceEstimate


def cap_and_side(pts: np.ndarray, s: SurfaceEstimate
                 ) -> tuple[float, np.ndarray, np.ndarray, str]:
    """(top z m, top-face points, side points, "at [x, y, z], N cm tall")."""
    top = float(np.percentile(pts[:, 2], 99))
    cap = pts[pts[:, 2] > top - 0.006]
    side = pts[(pts[:, 2] < top - 0.012) & (pts[:, 2] > s.z + 0.01)]
    at = f"at {np.round(np.median(pts, axis=0), 3).tolist()}, {(top - s.z) * 100:.0f} cm tall"
    return top, cap, side, at
