"""Lift a transferred 2D affordance (contact pixel, post-contact direction) to 3D.

- The contact: the median of the valid depths (m) of the object's pixels in a small window
  around the contact pixel, back-projected through the crop's K and taken to the world
  through ``T_world_cam``.
- The normals: the crop's surface normals (skills.perception.cloud.organized_normals, turned
  toward the camera, then in the world frame) clustered on the unit sphere by DBSCAN
  (open3d's ``cluster_dbscan`` on the normals as points); the contact's normal is the mean of
  the cluster most of its window's normals fall in.
- The direction, by sampling (the seed's sampling-based lifting): unit directions d on the
  sphere (a Fibonacci lattice, plus the cluster normals and their opposites, then a finer
  round around the best), each scored by the cosine between its image, the projection of
  contact + ``step_m`` d minus that of the contact, and the 2D direction, plus ``w_prior``
  times a prior that prefers the contact's normal axis, ``|d.n|**sharp``, and the in-plane
  directions of its surface, ``w_inplane (1 - (d.n)**2)**(sharp/2)`` (the larger of the two):
  articulated parts move along a face's normal or in its plane, and a direction near the
  viewing ray (whose image is short but can point anywhere) is not rewarded for being near
  the normal.  ``w_inplane`` < 1 breaks the tie between the normal and the in-plane direction
  that projects onto the same image line (there always is one) toward the normal.  The best
  score wins.  On the tests' box view, a 2D direction 20 (40) deg off the image of the
  face's normal lifts 5 (11) deg off the normal, not onto the face.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d

from skills.affordance.features import camera_normals
from skills.affordance.image import ObjectImage, project


@dataclass
class Lifted:
    """The 3D affordance in the world frame: contact (m), unit direction, unit normal of the
    contact's surface, the direction's score and its image agreement (cosine), the contact's
    depth (m), and the normal clusters' means (k, 3)."""

    contact_world: np.ndarray
    direction_world: np.ndarray
    normal_world: np.ndarray
    score: float
    image_agreement: float
    depth_m: float
    cluster_normals: np.ndarray


def _need_camera(img: ObjectImage) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if img.depth is None or img.K is None or img.T_world_cam is None:
        raise ValueError("lifting needs the crop's depth, K and T_world_cam (a custom image "
                         "has none)")
    return img.depth, np.asarray(img.K, float), np.asarray(img.T_world_cam, float)


def contact_point(img: ObjectImage, px: np.ndarray, half_window: int = 3
                  ) -> tuple[np.ndarray, float]:
    """(world point (3,), depth m) of crop pixel ``px`` (u, v): the median valid depth of the
    object's pixels within ``half_window`` px (widened 4x if there are none)."""
    depth, K, T = _need_camera(img)
    u, v = float(px[0]), float(px[1])
    h, w = img.shape
    z = np.nan
    for r in (half_window, 4 * half_window):
        u0, u1 = max(int(round(u)) - r, 0), min(int(round(u)) + r + 1, w)
        v0, v1 = max(int(round(v)) - r, 0), min(int(round(v)) + r + 1, h)
        d = depth[v0:v1, u0:u1]
        ok = np.isfinite(d) & (d > 0) & img.mask[v0:v1, u0:u1]
        if ok.any():
            z = float(np.median(d[ok]))
            break
    if not np.isfinite(z):
        raise ValueError(f"no valid depth on the object within {4 * half_window} px of "
                         f"pixel ({u:.1f}, {v:.1f}) of a {w}x{h} crop")
    p_cam = z * np.array([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], 1.0])
    return T[:3, :3] @ p_cam + T[:3, 3], z


def world_normals(img: ObjectImage) -> np.ndarray:
    """(h, w, 3) unit normals in the world frame, facing the camera; NaN where unknown."""
    _, _, T = _need_camera(img)
    n = camera_normals(img)
    assert n is not None
    return n @ T[:3, :3].T


def cluster_normals(normals: np.ndarray, eps_deg: float = 8.0, min_points: int = 10,
                    max_points: int = 800) -> tuple[np.ndarray, np.ndarray]:
    """DBSCAN of (N, 3) unit normals on the sphere: (labels (N,), -1 = noise, and the (k, 3)
    unit mean of each cluster, largest first).  At most ``max_points`` evenly strided normals
    are clustered; the rest take their nearest cluster mean's label."""
    N = np.asarray(normals, float)
    step = max(1, int(np.ceil(len(N) / max_points)))
    sub = N[::step]
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(sub))
    chord = 2.0 * np.sin(np.radians(eps_deg) / 2.0)
    lab = np.asarray(pcd.cluster_dbscan(eps=chord, min_points=min_points), int)
    ids = [k for k in np.unique(lab) if k >= 0]
    ids.sort(key=lambda k: -int(np.sum(lab == k)))
    means = []
    for k in ids:
        m = sub[lab == k].mean(axis=0)
        means.append(m / np.linalg.norm(m))
    M = np.array(means, float).reshape(-1, 3)
    if len(M) == 0:
        return -np.ones(len(N), int), M
    dots = N @ M.T
    labels = np.where(dots.max(axis=1) >= np.cos(np.radians(3 * eps_deg)),
                      dots.argmax(axis=1), -1)
    return labels, M


def contact_normal(img: ObjectImage, px: np.ndarray, half_window: int = 10
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(unit normal at ``px`` in the world, (k, 3) cluster means of the object's normals):
    the mean of the cluster most normals of the window fall in, else the window's mean.
    The window (``half_window`` px) is wider than a knob or a bar's image, so the normal is
    the face the handle is on, not the handle's own surface (a knob's top faces up)."""
    nw = world_normals(img)
    ok = img.mask & np.all(np.isfinite(nw), axis=2)
    if not ok.any():
        raise ValueError("no valid normal on the object (the depth has no returns there)")
    labels_all, M = cluster_normals(nw[ok])
    lab_img = np.full(img.shape, -1, int)
    lab_img[ok] = labels_all
    h, w = img.shape
    u, v = int(round(float(px[0]))), int(round(float(px[1])))
    for r in (half_window, 4 * half_window):
        sl = (slice(max(v - r, 0), min(v + r + 1, h)), slice(max(u - r, 0), min(u + r + 1, w)))
        win_ok = ok[sl]
        if win_ok.any():
            lab = lab_img[sl][win_ok]
            if (lab >= 0).any():
                k = int(np.bincount(lab[lab >= 0]).argmax())
                return M[k], M
            m = nw[sl][win_ok].mean(axis=0)
            return m / np.linalg.norm(m), M
    raise ValueError(f"no valid normal within {4 * half_window} px of pixel ({u}, {v})")


def fibonacci_sphere(n: int, cap_rad: float = np.pi) -> np.ndarray:
    """(n, 3) near-uniform unit directions (a Fibonacci lattice; deterministic) within
    ``cap_rad`` of +z (the whole sphere by default)."""
    i = np.arange(n) + 0.5
    z = 1.0 - (1.0 - np.cos(cap_rad)) * i / n
    r = np.sqrt(1.0 - z * z)
    phi = np.pi * (3.0 - np.sqrt(5.0)) * i
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def _score(img: ObjectImage, p0: np.ndarray, D: np.ndarray, u2d: np.ndarray, n: np.ndarray,
           step_m: float, w_prior: float, w_inplane: float, sharp: float
           ) -> tuple[np.ndarray, np.ndarray]:
    uv0 = project(img, p0)
    v = project(img, p0[None, :] + step_m * D) - uv0
    L = np.linalg.norm(v, axis=1)
    cos = np.where(L > 1e-6, (v @ u2d) / np.maximum(L, 1e-12), 0.0)
    a = np.abs(D @ n)
    prior = np.maximum(a ** sharp, w_inplane * np.maximum(1.0 - a * a, 0.0) ** (sharp / 2))
    return cos + w_prior * prior, cos


def lift_direction(img: ObjectImage, contact_world: np.ndarray, direction_px: np.ndarray,
                   normal_world: np.ndarray, axes: np.ndarray | None = None,
                   n_samples: int = 4000, step_m: float = 0.05, w_prior: float = 0.5,
                   w_inplane: float = 0.6, sharp: float = 8.0
                   ) -> tuple[np.ndarray, float, float]:
    """(unit world direction, score, image cosine) of the 2D ``direction_px`` at the contact;
    see the module's docstring.  ``axes``: extra candidate directions (the cluster normals)."""
    u2d = np.asarray(direction_px, float)
    u2d = u2d / np.linalg.norm(u2d)
    n = np.asarray(normal_world, float)
    cand = [fibonacci_sphere(n_samples), n[None, :], -n[None, :]]
    if axes is not None and len(axes):
        cand += [np.asarray(axes, float), -np.asarray(axes, float)]
    D = np.vstack(cand)
    s, c = _score(img, contact_world, D, u2d, n, step_m, w_prior, w_inplane, sharp)
    b = int(np.argmax(s))
    best, best_s, best_c = D[b], float(s[b]), float(c[b])
    # a finer round: 300 directions within one lattice spacing of the best
    spacing = np.sqrt(4.0 * np.pi / n_samples)
    loc = fibonacci_sphere(300, cap_rad=spacing)
    e = np.array([1.0, 0.0, 0.0]) if abs(best[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(best, e)
    x /= np.linalg.norm(x)
    R = np.stack([x, np.cross(best, x), best], axis=1)
    D2 = loc @ R.T
    s2, c2 = _score(img, contact_world, D2, u2d, n, step_m, w_prior, w_inplane, sharp)
    if len(s2) and s2.max() > best_s:
        b2 = int(np.argmax(s2))
        best, best_s, best_c = D2[b2], float(s2[b2]), float(c2[b2])
    return best / np.linalg.norm(best), best_s, best_c


def lift(img: ObjectImage, contact_px: np.ndarray, direction_px: np.ndarray,
         **kwargs) -> Lifted:
    """The 3D affordance of a 2D one on ``img`` (crop pixels); ``kwargs`` go to
    ``lift_direction``."""
    p, z = contact_point(img, contact_px)
    n, M = contact_normal(img, contact_px)
    d, score, cos = lift_direction(img, p, direction_px, n, axes=M, **kwargs)
    return Lifted(contact_world=p, direction_world=d, normal_world=n, score=score,
                  image_agreement=cos, depth_m=z, cluster_normals=M)
