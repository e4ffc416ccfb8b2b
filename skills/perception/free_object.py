"""Free objects on surfaces from one depth frame: the horizontal surfaces in front of the robot
(a table top, a shelf) and the upright cylinders standing on them (a mug, a bottle, a can) --
generic, no per-task code, nothing read from a simulator.

1. horizontal RANSAC planes in the region ahead of the robot (cloud.ransac_planes); a plane's
   surface is its points that face up, rasterised on a 1 cm grid, the largest connected patch
   and its minimum-area rectangle (OpenCV);
2. the points above a surface (over its rectangle, 6 mm to 35 cm above it, not on the sides of
   a higher surface standing on it, nor over a higher surface and above it: those stand on
   that one), clustered (open3d DBSCAN) -- what stands under a roof (in a cabinet) is kept;
3. a cluster is an upright cylinder when its top is flat: the centre from a least-squares
   circle fit (scipy) of its side points started at its top cap's centroid, the radius from
   that fit, the height from its top to the surface -- or, when a circle does not fit its
   sides (or a rectangle fits them better), an upright box (skills/perception/box_fit.py).
   A cluster too wide or too ragged for either is left out.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, ClassVar

import cv2
import numpy as np
import open3d as o3d
from scipy.optimize import least_squares

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.perception.box_fit import fit_box
from skills.perception.cloud import organized_normals, ransac_planes
from skills.perception.cluster_parts import cap_and_side
from skills.perception.frame import Frame, depth_to_points
from skills.perception.free_object_types import BoxEstimate, CylinderEstimate, SurfaceEstimate

SURFACE_SELECT = ("highest", "lowest", "largest", "empty")
OBJECT_SELECT = ("nearest", "largest", "any")


@dataclass(frozen=True)
class FreeObjectParams:
    """detect_free_object's and detect_surface's tuning (``skill_params``)."""

    roi_ahead: tuple[float, float] = (0.25, 1.4)     # m ahead of the robot's base
    roi_half_width: float = 0.9                      # m either side
    min_height: float = 0.05                         # m above the floor
    plane_threshold: float = 0.006                   # m
    n_planes: int = 4
    grid_m: float = 0.01                             # surface raster, m
    min_surface_m2: float = 0.02                     # smaller patches are not surfaces: a
    #   place to set things on is ~14 x 14 cm at least; a smaller flat top is an object's
    #   (a packet's top, 7 x 12 cm, counts ~100 cells of 1 cm)
    above: tuple[float, float] = (0.006, 0.35)       # m above a surface: an object's points
    side_clearance_m: float = 0.015                  # off a higher surface's rectangle
    side_band_m: float = 0.03                        # its sides: this far inside its edges
    cluster_eps_m: float = 0.012
    min_points: int = 60
    max_radius_m: float = 0.08
    max_rms_m: float = 0.004                         # of the circle fit
    min_rim_m: float = 0.03                          # an open container's rim radius, m
    max_rim_m: float = 0.15
    inside_depth_m: float = 0.015                    # its inside this far below the rim
    min_inside: int = 12                             # points seen there (a small deep bowl
    #   seen from the side shows ~20)
    max_box_half_m: float = 0.15                     # a box's side, half of it at most
    max_box_rms_m: float = 0.005                     # its side points off the rectangle
    #   (the nearest 90 %: flying pixels at its edges are left out)
    seed: int = 0


def _roi(P: np.ndarray, base: np.ndarray, p: FreeObjectParams) -> np.ndarray:
    rel = P - base
    with np.errstate(invalid="ignore"):
        return ((rel[..., 0] >= p.roi_ahead[0]) & (rel[..., 0] <= p.roi_ahead[1])
                & (np.abs(rel[..., 1]) <= p.roi_half_width) & (P[..., 2] >= p.min_height))


def _surface(xy: np.ndarray, z: float, p: FreeObjectParams) -> SurfaceEstimate | None:
    """The largest connected patch of ``xy`` on a ``grid_m`` raster, as a rectangle."""
    lo = xy.min(axis=0) - p.grid_m
    ij = np.floor((xy - lo) / p.grid_m).astype(int)
    grid = np.zeros(ij.max(axis=0) + 2, np.uint8)
    grid[ij[:, 0], ij[:, 1]] = 1
    grid = cv2.morphologyEx(grid, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    n, lab, stats, _ = cv2.connectedComponentsWithStats(grid, connectivity=4)
    if n < 2:
        return None
    best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    cells = np.argwhere(lab == best).astype(np.float32)
    if len(cells) * p.grid_m ** 2 < p.min_surface_m2:
        return None
    _, _, angle = cv2.minAreaRect(cells)
    a = np.radians(angle)
    u = np.array([np.cos(a), np.sin(a)])          # the rectangle's first side, grid (i, j)
    v = np.array([-u[1], u[0]])
    # the sides from the patch's own points (not the raster's cells): 0.5/99.5 percentiles
    mine = xy[lab[ij[:, 0], ij[:, 1]] == best]
    (a_lo, a_hi), (b_lo, b_hi) = (np.percentile(mine @ d, [0.5, 99.5]) for d in (u, v))
    centre = 0.5 * (a_lo + a_hi) * u + 0.5 * (b_lo + b_hi) * v
    return SurfaceEstimate(np.array([centre[0], centre[1], z]), np.append(u, 0.0),
                           (float(0.5 * (a_hi - a_lo)), float(0.5 * (b_hi - b_lo))),
                           int(len(mine)))


def detect_surfaces(frame: Frame, base: np.ndarray, p: FreeObjectParams = FreeObjectParams()
                    ) -> list[SurfaceEstimate]:
    """Every horizontal surface ahead of the robot, lowest first."""
    P = depth_to_points(frame)
    roi = _roi(P, base, p)
    normals = organized_normals(P.astype(np.float32))
    with np.errstate(invalid="ignore"):
        up = roi & (np.abs(normals[..., 2]) > 0.9)
    pts = P[up]
    if len(pts) < 200:
        return []
    sub = pts[:: max(1, len(pts) // 30000)]
    found: list[SurfaceEstimate] = []
    for c, n, _ in ransac_planes(sub, 0.01, p.plane_threshold, n_planes=p.n_planes,
                                 min_inliers=60, seed=p.seed, iterations=300):
        if abs(n[2]) < 0.97:
            continue
        near = np.abs(pts[:, 2] - c[2]) < 2 * p.plane_threshold
        if not near.any():      # a plane tilted within the 0.97 bound: no level band at c
            continue
        z = float(np.median(pts[near, 2]))
        on = pts[np.abs(pts[:, 2] - z) < p.plane_threshold]
        if len(on) < 10 or any(abs(s.z - z) < 0.02 for s in found):
            continue
        s = _surface(on[:, :2], z, p)
        if s is not None:
            found.append(s)
    return sorted(found, key=lambda s: s.z)


def _circle(xy: np.ndarray, guess: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Least-squares circle through (N, 2) points from a centre guess: (centre, r, rms)."""
    r0 = float(np.median(np.linalg.norm(xy - guess, axis=1)))
    res = least_squares(lambda v: np.linalg.norm(xy - v[:2], axis=1) - v[2],
                        np.array([guess[0], guess[1], r0]), loss="soft_l1", f_scale=0.002)
    centre, r = res.x[:2], float(abs(res.x[2]))
    rms = float(np.sqrt(np.mean((np.linalg.norm(xy - centre, axis=1) - r) ** 2)))
    return centre, r, rms


def _open_top(pts: np.ndarray, cap: np.ndarray, s: SurfaceEstimate, p: FreeObjectParams
              ) -> CylinderEstimate | None:
    """An open container (a bowl): its top a ring (the rim: a circle fits the top's points
    within ``max_rms_m``) around points seen well below it (its inside).  None otherwise."""
    centre, r, rms = _circle(cap[:, :2], np.median(cap[:, :2], axis=0))
    if rms > p.max_rms_m or not p.min_rim_m <= r <= p.max_rim_m:
        return None
    top = float(np.max(cap[:, 2]))
    inside = np.linalg.norm(pts[:, :2] - centre, axis=1) < 0.6 * r
    below = pts[inside, 2] < top - p.inside_depth_m
    if np.count_nonzero(below) < p.min_inside or np.count_nonzero(below) < 0.25 * len(below):
        return None    # a solid top has none below it; a deep bowl seen obliquely, few
    return CylinderEstimate(np.array([centre[0], centre[1], s.z]), r, top - s.z, s, rms,
                            int(len(pts)), open_top=True)


Upright = CylinderEstimate | BoxEstimate


def _upright(pts: np.ndarray, s: SurfaceEstimate, p: FreeObjectParams) -> Upright | str:
    """The cluster as a cylinder (an open container first), else as a box, or why neither."""
    cylinder = _cylinder(pts, s, p)
    if isinstance(cylinder, CylinderEstimate) and cylinder.open_top:
        return cylinder
    box = fit_box(pts, s, p)
    if isinstance(box, str):
        return cylinder if isinstance(cylinder, CylinderEstimate) else f"{cylinder}; {box}"
    if isinstance(cylinder, CylinderEstimate) and cylinder.rms_m <= box.rms_m:
        return cylinder
    return box


def _cylinder(pts: np.ndarray, s: SurfaceEstimate, p: FreeObjectParams
              ) -> CylinderEstimate | str:
    top, cap, side, at = cap_and_side(pts, s)
    if len(cap) < 10 or len(side) < 20:
        return f"{len(cap)} top and {len(side)} side points {at}: no flat-topped object"
    container = _open_top(pts, cap, s, p)
    if container is not None:
        return container
    centre, r, rms = _circle(side[:, :2], np.median(cap[:, :2], axis=0))
    if r > p.max_radius_m or rms > p.max_rms_m:
        return (f"no upright cylinder {at} (radius {r * 1000:.0f} mm, fit rms "
                f"{rms * 1000:.1f} mm)")
    return CylinderEstimate(np.array([centre[0], centre[1], s.z]), r, top - s.z, s, rms,
                            int(len(pts)))


def detect_cylinders(frame: Frame, base: np.ndarray, surfaces: list[SurfaceEstimate],
                     p: FreeObjectParams = FreeObjectParams()
                     ) -> tuple[list[CylinderEstimate], list[str]]:
    """The upright cylinders standing on the surfaces, and why the other clusters are not."""
    return keep_shape(*detect_upright(frame, base, surfaces, p), CylinderEstimate)


def keep_shape(found: list[Upright], rejected: list[str], shape: type
               ) -> tuple[list[Any], list[str]]:
    """The objects of ``shape`` (CylinderEstimate or BoxEstimate), and the reasons with each
    object of the other shape added ("a box at [...], not a cylinder")."""
    words = {CylinderEstimate: "cylinder", BoxEstimate: "box"}
    others = [f"a {words[type(o)]} at {np.round(o.base, 3).tolist()}, not a {words[shape]}"
              for o in found if not isinstance(o, shape)]
    return [o for o in found if isinstance(o, shape)], rejected + others


def detect_upright(frame: Frame, base: np.ndarray, surfaces: list[SurfaceEstimate],
                   p: FreeObjectParams = FreeObjectParams()
                   ) -> tuple[list[Upright], list[str]]:
    """The upright cylinders and boxes standing on the surfaces, and why the other clusters
    are neither."""
    P = depth_to_points(frame)
    roi = _roi(P, base, p)
    pts = P[roi]
    found: list[Upright] = []
    rejected: list[str] = []
    for k, s in enumerate(surfaces):
        higher = surfaces[k + 1:]
        with np.errstate(invalid="ignore"):
            m = (s.contains(pts[:, :2]) & (pts[:, 2] > s.z + p.above[0])
                 & (pts[:, 2] < s.z + p.above[1]))
        for h in higher:
            over = h.contains(pts[:, :2], -p.side_clearance_m)
            # the sides of a surface standing on this one: near its rectangle's edges (a
            # solid block shows nothing further in below its top; a roof, a cabinet's top,
            # covers what stands under it, which is kept)
            side = over & ~h.contains(pts[:, :2], p.side_band_m)
            m &= ~((side & (pts[:, 2] < h.z + 0.01)) | (over & (pts[:, 2] >= h.z - 0.01)))
        cand = pts[m]
        if len(cand) < p.min_points:
            continue
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cand))
        labels = np.asarray(cloud.cluster_dbscan(eps=p.cluster_eps_m, min_points=10))
        for lab in range(labels.max() + 1 if len(labels) else 0):
            c = cand[labels == lab]
            if len(c) < p.min_points:
                continue
            out = _upright(c, s, p)
            if isinstance(out, str):
                rejected.append(out)
            else:
                found.append(out)
    return found, rejected


def select_object(objs: list[Any], select: str, base: np.ndarray) -> Any:
    """nearest (its middle to ``base``), largest (by volume) or any (most points seen)."""
    if select == "nearest":
        return min(objs, key=lambda o: float(np.linalg.norm(o.centre - base)))
    if select == "largest":
        return max(objs, key=lambda o: volume(o))
    return max(objs, key=lambda o: o.n_points)


def volume(o: Upright) -> float:
    """m^3 of the cylinder or box."""
    if isinstance(o, BoxEstimate):
        return 4.0 * o.half[0] * o.half[1] * o.height
    return float(np.pi * o.radius ** 2 * o.height)


def select_surface(surfaces: list[SurfaceEstimate], select: str,
                   objs: list[Any]) -> SurfaceEstimate:
    """highest / lowest / largest, or ``empty``: the largest with no object on it."""
    if select == "highest":
        return max(surfaces, key=lambda s: s.z)
    if select == "lowest":
        return min(surfaces, key=lambda s: s.z)
    if select == "empty":
        bare = [s for s in surfaces if not any(o.support is s for o in objs)]
        surfaces = bare or surfaces
    return max(surfaces, key=lambda s: s.half[0] * s.half[1])


class _FreeObjectSkill(Skill):
    tuning: ClassVar[type] = FreeObjectParams

    def perceive(self, boxes: bool = False) -> tuple[list[SurfaceEstimate], list[Any],
                                                     list[str], np.ndarray, float]:
        """(surfaces, the cylinders -- or with ``boxes`` the boxes -- on them, why the other
        clusters are not, the robot's base, seconds)."""
        p = params_for(FreeObjectParams, self.ctx, "detect_free_object")
        frame = self.ctx.camera.capture()
        base = np.asarray(self.ctx.model.T_world_base[:3, 3], float)
        t0 = time.perf_counter()
        surfaces = detect_surfaces(frame, base, p)
        objs, rejected = keep_shape(*detect_upright(frame, base, surfaces, p),
                                    BoxEstimate if boxes else CylinderEstimate)
        return surfaces, objs, rejected, base, round(time.perf_counter() - t0, 4)


    def detect(self, select: str, boxes: bool) -> SkillResult:
        """detect_free_object's and detect_box's result: the ``select``-ed cylinder or box."""
        if select not in OBJECT_SELECT:
            return SkillResult.failure(f"select {select!r}: expected one of {OBJECT_SELECT}")
        surfaces, objs, rejected, base, dt = self.perceive(boxes)
        if not surfaces:
            return SkillResult.failure("no horizontal surface in view", detect_s=dt)
        if not objs:
            why = f" ({'; '.join(rejected[:3])})" if rejected else ""
            return SkillResult.failure(f"no upright {'box' if boxes else 'object'} on the "
                                       f"{len(surfaces)} surfaces in view{why}", detect_s=dt)
        obj = select_object(objs, select, base)
        res = SkillResult.success(f"{seen_words(obj)} ({len(objs)} seen)", obj=obj)
        res.info = {"detect_s": dt, "obj": obj.to_log(), "seen": len(objs)}
        return res


class DetectFreeObject(_FreeObjectSkill):
    name = "detect_free_object"
    description = ("Detect an upright cylinder (mug, bottle, can) standing on a surface in "
                   "depth: its base centre, radius, height and the surface under it.")
    params = (Param("obj", "CylinderEstimate", "out", "the object and its support"),
              Param("select", "str", "in", "which object: nearest, largest, any"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        return self.detect(str(inputs["select"]), boxes=False)


def seen_words(obj: Upright) -> str:
    """An object's size and place, for a skill's reason."""
    where = np.round(obj.base, 3).tolist()
    if isinstance(obj, BoxEstimate):
        return (f"a {200 * obj.half[0]:.1f} x {200 * obj.half[1]:.1f} cm box, "
                f"{obj.height * 100:.1f} cm tall at {where}")
    return f"a {obj.radius * 200:.1f} cm wide, {obj.height * 100:.1f} cm tall object at {where}"


class DetectSurface(_FreeObjectSkill):
    name = "detect_surface"
    description = "Detect a horizontal surface to put something on (a shelf, a table spot)."
    params = (Param("surface", "SurfaceEstimate", "out", "the surface's top rectangle"),
              Param("select", "str", "in", "which: highest, lowest, largest, empty"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        select = str(inputs["select"])
        if select not in SURFACE_SELECT:
            return SkillResult.failure(f"select {select!r}: expected one of {SURFACE_SELECT}")
        surfaces, objs, _, _, dt = self.perceive()
        if not surfaces:
            return SkillResult.failure("no horizontal surface in view", detect_s=dt)
        s = select_surface(surfaces, select, objs)
        res = SkillResult.success(f"a {2 * s.half[0]:.2f} x {2 * s.half[1]:.2f} m surface at "
                                  f"{s.z:.3f} m ({len(surfaces)} seen)", surface=s)
        res.info = {"detect_s": dt, "surface": s.to_log(), "seen": len(surfaces)}
        return res
