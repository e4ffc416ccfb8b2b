"""An object's image as the affordance memory keeps and compares it: a crop of one RGB-D frame
around the object, its mask, and the camera that took it.

A demonstration stores one (the first frame of the run that made it); retrieval makes one from
what the camera sees now.  Pixel coordinates are the crop's (u right, v down, pixels); ``K`` is
the crop's intrinsics (the frame's, shifted by the crop's corner), so a crop pixel with a depth
lifts to the camera frame and, through ``T_world_cam``, to the world.  ``depth`` and ``K`` are
None for a hand-annotated image (source ``custom``): it transfers in 2D only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skills.perception.frame import RGBDFrame


@dataclass
class ObjectImage:
    """A crop: rgb (h, w, 3) uint8, depth (h, w) float32 m (NaN = no return) or None, mask
    (h, w) bool (the object's pixels), K (3, 3) or None, T_world_cam (4, 4) or None, and the
    crop's corner in the frame it came from, ``origin_px`` (u0, v0)."""

    rgb: np.ndarray
    mask: np.ndarray
    depth: np.ndarray | None = None
    K: np.ndarray | None = None
    T_world_cam: np.ndarray | None = None
    origin_px: tuple[int, int] = (0, 0)

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.mask.shape[0]), int(self.mask.shape[1])


def crop(frame: RGBDFrame, mask: np.ndarray, margin_px: int = 8) -> ObjectImage:
    """The object's crop of ``frame``: the mask's bounding box grown by ``margin_px``."""
    mask = np.asarray(mask, bool)
    vs, us = np.nonzero(mask)
    if len(us) == 0:
        raise ValueError("the object mask is empty")
    h, w = mask.shape
    u0, u1 = max(int(us.min()) - margin_px, 0), min(int(us.max()) + margin_px + 1, w)
    v0, v1 = max(int(vs.min()) - margin_px, 0), min(int(vs.max()) + margin_px + 1, h)
    K = np.array(frame.K, float).copy()
    K[0, 2] -= u0
    K[1, 2] -= v0
    return ObjectImage(rgb=np.ascontiguousarray(frame.rgb[v0:v1, u0:u1, :3]),
                       mask=mask[v0:v1, u0:u1].copy(),
                       depth=np.ascontiguousarray(frame.depth[v0:v1, u0:u1]).astype(np.float32),
                       K=K, T_world_cam=np.array(frame.T_world_cam, float),
                       origin_px=(u0, v0))


def project(img: ObjectImage, p_world: np.ndarray) -> np.ndarray:
    """Crop pixel(s) (u, v) of world point(s) ``p_world`` (..., 3); needs K and the pose."""
    if img.K is None or img.T_world_cam is None:
        raise ValueError("a custom image has no camera to project with")
    P = np.atleast_2d(np.asarray(p_world, float))
    T_cam_world = np.linalg.inv(img.T_world_cam)
    pc = P @ T_cam_world[:3, :3].T + T_cam_world[:3, 3]
    uv = (pc @ np.asarray(img.K, float).T)[:, :2] / pc[:, 2:3]
    return uv.reshape(np.asarray(p_world).shape[:-1] + (2,))
