"""An object's front frame from its depth crop, and affordances carried from one object's front
to another's (world frame, metres).

The front is the largest near-vertical plane of the object's masked depth points that faces
the camera (the front of a chest with its drawer fronts, a cabinet's door, a microwave's door
and panel): a RANSAC plane, its axes ``u`` (horizontal, in the plane: ``v x n``, as the part
detector's), ``v`` (up, in the plane) and ``n`` (toward the camera), and the extent of its
inliers (the 1st to 99th percentile along ``u`` and ``v``).

A point on one object is carried to another by its place on the front in units of the front's
half-size (so a contact on the top drawer's handle lands on the top drawer's handle of a
bigger, turned chest) and its height off the front in metres (a handle's standoff); a
direction by its components along (u, v, n).  This is the coarse, depth-based transfer the
dense correspondence of transfer.py refines or replaces: with the offline hand-made features
(no pretrained weights here) dense matching alone confuses look-alike parts (measured in the
closing note of issue 17).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skills.affordance.image import ObjectImage
from skills.perception.cloud import UP, ransac_planes, refine_plane, unit
from skills.perception.frame import camera_rays

MAX_TILT = 0.3          # |n_z| of a front: near vertical
THRESHOLD_M = 0.008     # m, a point this near the plane is on it


@dataclass(frozen=True)
class FrontFrame:
    """``centre`` (3,), unit ``u``, ``v``, ``n`` (toward the camera), ``half`` (u, v) m,
    ``inliers`` the plane's points."""

    centre: np.ndarray
    u: np.ndarray
    v: np.ndarray
    n: np.ndarray
    half: tuple[float, float]
    inliers: int

    def to_front(self, p_world: np.ndarray) -> np.ndarray:
        """(a, b, h): place on the front in half-sizes (-1..1) and height off it, m."""
        r = np.asarray(p_world, float) - self.centre
        return np.array([r @ self.u / self.half[0], r @ self.v / self.half[1], r @ self.n])

    def from_front(self, abh: np.ndarray) -> np.ndarray:
        a, b, h = (float(x) for x in abh)
        return self.centre + a * self.half[0] * self.u + b * self.half[1] * self.v + h * self.n

    def vector_to_front(self, d_world: np.ndarray) -> np.ndarray:
        d = np.asarray(d_world, float)
        return np.array([d @ self.u, d @ self.v, d @ self.n])

    def vector_from_front(self, c: np.ndarray) -> np.ndarray:
        return unit(c[0] * self.u + c[1] * self.v + c[2] * self.n)


def masked_points(img: ObjectImage, stride: int = 2) -> np.ndarray:
    """World points (N, 3) of the object's pixels with a depth return."""
    if img.depth is None or img.K is None or img.T_world_cam is None:
        raise ValueError("a front frame needs the image's depth and camera")
    h, w = img.shape
    rays = camera_rays(np.asarray(img.K, float), h, w)[::stride, ::stride]
    z = np.asarray(img.depth, float)[::stride, ::stride]
    keep = np.asarray(img.mask, bool)[::stride, ::stride] & np.isfinite(z) & (z > 0)
    pc = rays[keep] * z[keep][:, None]
    T = np.asarray(img.T_world_cam, float)
    return pc @ T[:3, :3].T + T[:3, 3]


def front_frame(img: ObjectImage, seed: int = 0) -> FrontFrame | None:
    """The object's front (see the module docstring), None when no vertical plane facing the
    camera holds enough of its points."""
    P = masked_points(img)
    if len(P) < 200:
        return None
    cam = np.asarray(img.T_world_cam, float)[:3, 3]
    best = None
    for c, n, k in ransac_planes(P, 0.01, THRESHOLD_M, n_planes=3, min_inliers=80, seed=seed,
                                 iterations=300):
        n = n if np.dot(n, cam - c) > 0 else -n
        if abs(n[2]) <= MAX_TILT and (best is None or k > best[2]):
            best = (c, n, k)
    if best is None:
        return None
    c, n = refine_plane(P, best[0], best[1], (THRESHOLD_M * 1.5, THRESHOLD_M))
    v = unit(UP - np.dot(UP, n) * n)
    u = np.cross(v, n)
    on = P[np.abs((P - c) @ n) < THRESHOLD_M * 1.5]
    a, b = (on - c) @ u, (on - c) @ v
    a_lo, a_hi = np.percentile(a, [1, 99])
    b_lo, b_hi = np.percentile(b, [1, 99])
    centre = c + 0.5 * (a_lo + a_hi) * u + 0.5 * (b_lo + b_hi) * v
    half = (max(0.5 * float(a_hi - a_lo), 1e-3), max(0.5 * float(b_hi - b_lo), 1e-3))
    return FrontFrame(centre, u, v, n, half, int(len(on)))


def leaving_direction(path_world: np.ndarray, min_m: float = 0.04) -> np.ndarray | None:
    """The unit direction a path leaves its first point in: toward its first point at least
    ``min_m`` away (its last, if none is); None for a path that does not move."""
    P = np.asarray(path_world, float).reshape(-1, 3)
    if len(P) < 2:
        return None
    dist = np.linalg.norm(P - P[0], axis=1)
    far = np.flatnonzero(dist >= min_m)
    k = int(far[0]) if len(far) else len(P) - 1
    if dist[k] < 1e-4:
        return None
    return unit(P[k] - P[0])


PATCH_HALF_M = 0.08     # m, the local shape compared around a contact, either side
PATCH_CELL_M = 0.01     # m
PROTRUDES_M = 0.015     # m off the front: a handle, a knob (what a contact is on)
SEARCH_ABOVE = 0.5      # a searched placement must be at least this like the demo's shape
SEARCH_GAIN = 0.25      # and this much more like it than where the fronts put the contact
SEARCH_COST = 1.0       # per m searched, in mismatch: choosing the side, a near match wins
SEARCH_M = (0.15, 0.10)  # m either side along u, v: how far the search looks


@dataclass(frozen=True)
class HeightMap:
    """The object's height off its front (m, the highest point per cell; NaN = no point) on a
    grid of ``cell`` m cells over the front and ``margin`` around it; cell (0, 0)'s corner is
    at ``corner`` = (a, b) m from the front's centre along (u, v)."""

    h: np.ndarray
    corner: tuple[float, float]
    cell: float

    def patch(self, at_m: tuple[float, float], half_m: float = PATCH_HALF_M) -> np.ndarray:
        """The square of cells ``half_m`` either side of ``at_m`` (NaN off the map)."""
        n = int(round(2 * half_m / self.cell))
        j0 = int(np.floor((at_m[0] - half_m - self.corner[0]) / self.cell))
        i0 = int(np.floor((at_m[1] - half_m - self.corner[1]) / self.cell))
        out = np.full((n, n), np.nan)
        rows, cols = self.h.shape
        ri, rj = slice(max(i0, 0), min(i0 + n, rows)), slice(max(j0, 0), min(j0 + n, cols))
        if ri.start < ri.stop and rj.start < rj.stop:
            out[ri.start - i0:ri.stop - i0, rj.start - j0:rj.stop - j0] = self.h[ri, rj]
        return out


def height_map(img: ObjectImage, front: FrontFrame, cell: float = PATCH_CELL_M,
               margin: float = 0.25, mirrored: bool = False,
               points: np.ndarray | None = None) -> HeightMap:
    """The object's height map over its front (see HeightMap); ``mirrored``: of the object
    reflected across the front's vertical midline (a -> -a); ``points``: the image's masked
    points when already at hand (masked_points, stride 1)."""
    P = masked_points(img, stride=1) if points is None else points
    r = P - front.centre
    a, b, h = r @ front.u, r @ front.v, r @ front.n
    if mirrored:
        a = -a
    corner = (-front.half[0] - margin, -front.half[1] - margin)
    cols = int(np.ceil(2 * (front.half[0] + margin) / cell))
    rows = int(np.ceil(2 * (front.half[1] + margin) / cell))
    j = np.floor((a - corner[0]) / cell).astype(int)
    i = np.floor((b - corner[1]) / cell).astype(int)
    ok = (i >= 0) & (i < rows) & (j >= 0) & (j < cols)
    out = np.full(rows * cols, -np.inf)
    np.maximum.at(out, i[ok] * cols + j[ok], h[ok])
    out[~np.isfinite(out)] = np.nan
    return HeightMap(out.reshape(rows, cols), corner, cell)


def patch_error(demo: np.ndarray, obs: np.ndarray, min_overlap: float = 0.3) -> float:
    """How unlike two local shapes are, 0..1: one minus the intersection over union of their
    protruding cells (higher than PROTRUDES_M off the front: the handle the contact is on;
    a demo's protruding cell the observation did not see counts as a miss), over the cells
    the demo saw; when neither protrudes, the mean height difference in cm over the cells
    both saw (capped at 1); 1 when they share fewer than ``min_overlap`` of the cells."""
    seen = np.isfinite(demo)
    both = seen & np.isfinite(obs)
    if both.mean() < min_overlap:
        return 1.0
    with np.errstate(invalid="ignore"):
        up_d, up_o = demo[seen] > PROTRUDES_M, obs[seen] > PROTRUDES_M
    union = int((up_d | up_o).sum())
    if union == 0:
        return float(min(1.0, 100.0 * np.mean(np.abs(demo[both] - obs[both]))))
    return 1.0 - int((up_d & up_o).sum()) / union


@dataclass(frozen=True)
class FrontTransfer:
    """A contact and direction carried from a demo's front to an observation's: world
    contact (3,) and unit direction (3,), whether the demo was reflected across its front's
    vertical midline (a door hinged on the other side), the local shapes' mismatch (0..1,
    patch_error) and how far a search moved the contact from where the front put it, m."""

    contact_world: np.ndarray
    direction_world: np.ndarray
    reflected: bool
    shape_mismatch: float
    searched_m: float = 0.0


def _search(shape: np.ndarray, hm: HeightMap, at: tuple[float, float]
            ) -> tuple[tuple[float, float], float]:
    """The placement within SEARCH_M of ``at`` where the observation's local shape is most
    like ``shape``: the centre of the placements within 0.02 of the best mismatch (whole
    cells shift the patch; their plateau's centre is the sub-cell answer); (placement,
    mismatch)."""
    steps_a = np.arange(-SEARCH_M[0], SEARCH_M[0] + 1e-9, hm.cell)
    steps_b = np.arange(-SEARCH_M[1], SEARCH_M[1] + 1e-9, hm.cell)
    tried = [((at[0] + float(da), at[1] + float(db)),
              patch_error(shape, hm.patch((at[0] + float(da), at[1] + float(db)))))
             for da in steps_a for db in steps_b]
    best = min(err for _, err in tried)
    near = np.array([p for p, err in tried if err <= best + 0.02])
    centre = near.mean(axis=0)
    return (float(centre[0]), float(centre[1])), best


def carry(front_demo: FrontFrame, img_demo: ObjectImage, contact_demo: np.ndarray,
          direction_demo: np.ndarray, front_obs: FrontFrame, img_obs: ObjectImage
          ) -> FrontTransfer:
    """The demo's contact and direction on the observation, as demonstrated or reflected
    (whichever lands on the local shape the demo's contact sat on: a handle where the demo
    had one, judged by the best match within SEARCH_M of either placement); the contact moves
    to the searched placement when that matches clearly better (the two fronts' extents
    disagree: a door seen with or without the panel beside it), else stays where the fronts
    put it (a bar demonstrated, a knob observed: no placement matches well)."""
    abh = front_demo.to_front(contact_demo)
    at_demo = (abh[0] * front_demo.half[0], abh[1] * front_demo.half[1])
    hm = height_map(img_obs, front_obs)
    P_demo = masked_points(img_demo, stride=1)       # once, for both of its maps
    options = []
    for sign in (1.0, -1.0):
        shape = height_map(img_demo, front_demo, mirrored=sign < 0, points=P_demo).patch(
            (sign * at_demo[0], at_demo[1]))
        at0 = (sign * abh[0] * front_obs.half[0], abh[1] * front_obs.half[1])
        err0 = patch_error(shape, hm.patch(at0))
        at1, err1 = _search(shape, hm, at0)
        moved_m = float(np.hypot(at1[0] - at0[0], at1[1] - at0[1]))
        options.append((min(err0, err1 + SEARCH_COST * moved_m), sign, at0, err0, at1, err1))
    _, sign, at0, err0, at1, err1 = min(options, key=lambda o: o[0])   # the side
    moved = err1 <= SEARCH_ABOVE and err1 <= err0 - SEARCH_GAIN        # and the place
    at, err = (at1, err1) if moved else (at0, err0)
    c = front_demo.vector_to_front(direction_demo)
    c[0] *= sign
    contact = front_obs.centre + at[0] * front_obs.u + at[1] * front_obs.v + abh[2] * front_obs.n
    return FrontTransfer(contact, front_obs.vector_from_front(c), sign < 0, float(err),
                         float(np.hypot(at[0] - at0[0], at[1] - at0[1])))
