"""The side grasp's shared geometry: its height on an upright object, and the grasp poses of
a hand approaching level along ``a_flat`` -- or pitched down by each of ``pitches_deg`` about
the finger axis -- its fingers closing along ``y0`` (either way round)."""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.geometry import rotation_about


def grasp_z(obj: Any, p: Any, height: float | None) -> float:
    """The grasp's world height (m): ``height`` (default ``p.grasp_height``) as a share of the
    object's, at least ``p.min_grasp_z_m`` above its base and 1.5 cm below its top."""
    share = p.grasp_height if height is None else float(height)
    return float(obj.base[2]) + float(np.clip(share * obj.height, p.min_grasp_z_m,
                                              max(obj.height - 0.015, p.min_grasp_z_m)))


def level_grasps(point: np.ndarray, a_flat: np.ndarray, y0: np.ndarray,
                 pitches_deg: tuple[float, ...]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(TCP pose 4x4 at ``point``, approach) for each pitch and finger direction."""
    out = []
    for pitch in pitches_deg:
        a = rotation_about(y0, np.radians(pitch)) @ a_flat    # positive pitch: down
        if a[2] > 0:
            a = rotation_about(y0, -np.radians(pitch)) @ a_flat
        for y in (y0, -y0):
            T = np.eye(4)
            T[:3, :3] = np.column_stack([np.cross(y, a), y, a])
            T[:3, 3] = point
            out.append((T, a))
    return out
