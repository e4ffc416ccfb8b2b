"""A known object's 6-D pose as an upright box on the surface under it: what the pick and
place skills take (skills/pick).  The model's box axis nearest the vertical is its height;
the other two span its footprint (the longer first, as box_fit reports a box)."""

from __future__ import annotations

import numpy as np

from skills.perception.free_object_types import BoxEstimate, SurfaceEstimate

MAX_TILT_DEG = 10.0      # farther from upright: lying askew, no box standing on a face
SUPPORT_M = 0.03         # its bottom this near a surface's height


def box_on_surface(T_world_obj: np.ndarray, size: np.ndarray,
                   surfaces: list[SurfaceEstimate]) -> BoxEstimate | str:
    """The box of ``size`` (x, y, z m; its frame at its middle) standing on one of
    ``surfaces``, or why it is none."""
    R, centre = T_world_obj[:3, :3], T_world_obj[:3, 3]
    k = int(np.argmax(np.abs(R[2])))
    tilt = float(np.degrees(np.arccos(min(1.0, abs(R[2, k])))))
    if tilt > MAX_TILT_DEG:
        return f"the object stands {tilt:.0f} deg from upright on any face"
    i, j = (a for a in range(3) if a != k)
    if size[j] > size[i]:
        i, j = j, i
    height = float(size[k])
    bottom = centre - np.array([0.0, 0.0, height / 2])
    under = [s for s in surfaces if abs(s.z - bottom[2]) < SUPPORT_M
             and bool(s.contains(bottom[:2], -0.02)[0])]
    if not under:
        return (f"no surface seen under the object's bottom at "
                f"{np.round(bottom, 3).tolist()}")
    s = min(under, key=lambda s: abs(s.z - bottom[2]))
    u = R[:, i] * np.array([1.0, 1.0, 0.0])
    return BoxEstimate(np.array([bottom[0], bottom[1], s.z]), u / np.linalg.norm(u),
                       (float(size[i] / 2), float(size[j] / 2)), height, s)
