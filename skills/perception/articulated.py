"""Articulated parts from one depth frame: the front face of a drawer, a cabinet door or a
microwave door, its handle (what protrudes from the face: a bar or a knob) and a joint
hypothesis from the geometry -- the same detector for every such object, no per-task code.

1. vertical RANSAC planes facing the robot ahead of it (cloud.ransac_planes, refined by
   least squares): the fronts of the objects, largest first;
2. for each plane: what protrudes 1.5-12 cm in front of it, clustered (DBSCAN); a cluster is
   a *bar* (elongated, 5-35 cm) or a *knob* (round, 2-9 cm) standing on that plane's face;
3. the face is the connected patch of plane points (cut at depth edges: the gaps between
   drawer fronts) under the handle; the object's front (for the planning scene) is the
   plane's largest contiguous run;
4. the handle's pose: a bar's axis from PCA along it and a circle fit across it (its
   standoff and radius), a knob's centre from a sphere fit of its cap;
5. the joint: a handle far off the face's middle (> 22 % of its width, 11 % for a vertical
   bar) hangs on a door, which turns about the face's vertical edge farther from the handle
   (hinge axis signed so the handle swings toward the robot); a handle in the middle pulls a
   drawer out along the face's normal.  A part found in front of a parallel plane of its
   object (an open drawer) is reported open by that distance;
6. a door swung open faces away from the robot: when no face facing it has a handle, faces
   turned up to ~110 deg are searched, and a door's leaf turned more than ~20 deg is
   measured against the front of the box it hinges on (skills/perception/articulated_open.py).

Nothing here reads the simulator: the frame (depth + calibration) and the robot's base only.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any, ClassVar

import cv2
import numpy as np
import open3d as o3d

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.perception.articulated_types import PartEstimate
from skills.perception.cloud import (
    UP,
    depth_edges,
    organized_normals,
    pixel_points,
    plane_heights,
    ransac_planes,
    refine_plane,
    strided_pixels,
    unit,
)
from skills.perception.frame import Frame, depth_to_points
from skills.perception.front_rect import connected_span
from skills.perception.handle_shapes import _fit_circle, _fit_sphere

SELECTIONS = ("any", "top", "bottom", "left", "right", "nearest")
JOINTS = ("auto", "prismatic", "revolute")


@dataclass(frozen=True)
class PartDetectParams:
    """detect_part's tuning (``skill_params: {detect_part: {...}}`` in a world file)."""

    roi_ahead: tuple[float, float] = (0.3, 1.6)        # m ahead of the robot's base
    roi_half_width: float = 1.0                        # m either side
    min_height: float = 0.05                           # m above the floor
    voxel: float = 0.01                                # m, plane search resolution
    plane_threshold: float = 0.008                     # m, a point this near is on the plane
    n_planes: int = 5                                  # planes tried, largest first
    protrusion: tuple[float, float] = (0.015, 0.12)    # m in front of the face
    bar_length: tuple[float, float] = (0.07, 0.35)     # m
    knob_size: tuple[float, float] = (0.012, 0.06)     # m across
    revolute_offset: float = 0.22                      # share of the face's width off centre
    min_face: tuple[float, float] = (0.12, 0.08)       # m, the smallest part face (w, h)
    max_open_m: float = 0.6                            # a drawer is out at most this far
    open_facing: float = -0.35                         # a door's leaf swung up to ~110 deg
    open_facing_closed: float = 0.94                   # a leaf facing the robot within ~20
    #   deg is taken as closed; one turned further is measured against its box's front
    open_min_deg: float = 8.0                          # opened less than this: taken closed
    seed: int = 0                                      # RANSAC's draws


@dataclass
class _Plane:
    p0: np.ndarray
    n: np.ndarray
    u: np.ndarray
    v: np.ndarray
    inliers: int
    heights: np.ndarray          # (H, W) signed distance of every pixel, NaN = no return


def _planes(frame: Frame, base: np.ndarray, p: PartDetectParams,
            facing: tuple[float, float] = (0.5, 1.0), n_planes: int | None = None
            ) -> list[_Plane]:
    """Vertical planes facing the robot in the region of interest, largest first: the cos of
    their normal's angle from the way to the robot within ``facing``."""
    sub = strided_pixels(frame, 3)
    P = pixel_points(frame, sub)
    rel = P - base
    roi = ((rel[:, 0] >= p.roi_ahead[0]) & (rel[:, 0] <= p.roi_ahead[1])
           & (np.abs(rel[:, 1]) <= p.roi_half_width) & (P[:, 2] >= p.min_height))
    pts = P[roi]
    if len(pts) < 300:
        return []
    cam = frame.T_world_cam[:3, 3]
    out = []
    for c, n, k in ransac_planes(pts, p.voxel, p.plane_threshold * 1.2,
                                 n_planes=n_planes or p.n_planes, min_inliers=80, seed=p.seed,
                                 iterations=400):
        if np.dot(n, cam - c) < 0:
            n = -n
        to_robot = unit((base - c) * np.array([1.0, 1.0, 0.0]))
        if abs(n[2]) > 0.25 or not facing[0] <= np.dot(n, to_robot) <= facing[1]:
            continue
        p0, n = refine_plane(pts, c, n, (p.plane_threshold * 1.5, p.plane_threshold))
        v = unit(UP - np.dot(UP, n) * n)
        out.append(_Plane(p0, n, np.cross(v, n), v, int(k), plane_heights(frame, p0, n)))
    return out


def _bar_pose(hp: np.ndarray, pl: _Plane, e1: np.ndarray) -> dict:
    """A bar's axis (middle), direction, length and radius from its points."""
    d1 = unit(e1[0] * pl.u + e1[1] * pl.v)
    e2 = np.cross(pl.n, d1)
    s, q, h = (hp - pl.p0) @ d1, (hp - pl.p0) @ e2, (hp - pl.p0) @ pl.n
    front = h > np.percentile(h, 98) - 0.02          # the grip, not its posts
    s_lo, s_hi = np.percentile(s[front], 1), np.percentile(s[front], 99)
    mid = (s > s_lo + 0.2 * (s_hi - s_lo)) & (s < s_hi - 0.2 * (s_hi - s_lo)) & front
    circ = _fit_circle(q[mid], h[mid]) if mid.sum() >= 8 else None
    if circ is not None and 0.004 <= circ[2] <= 0.03 and 0.0 < circ[1]:
        q_c, h_c, radius = circ
    else:
        radius = 0.01
        q_c, h_c = float(np.median(q[front])), float(np.percentile(h[front], 95)) - radius
    s_mid = 0.5 * (s_lo + s_hi)
    return {"centre": pl.p0 + s_mid * d1 + q_c * e2 + h_c * pl.n, "dir": d1,
            "length": float(max(s_hi - s_lo - 2 * radius, 0.0)), "radius": float(radius)}


def _knob_pose(hp: np.ndarray, pl: _Plane) -> tuple[np.ndarray, float] | None:
    """A knob's centre and radius: a sphere fit of its cap (the points well off the face),
    refitted without the stragglers; None when no 6-50 mm sphere fits."""
    h = (hp - pl.p0) @ pl.n
    cap = hp[h > np.percentile(h, 98) - 0.02]
    fit = _fit_sphere(cap)
    for _ in range(2):
        if fit is None:
            return None
        keep = np.abs(np.linalg.norm(cap - fit[0], axis=1) - fit[1]) < 0.003
        if keep.sum() < 20:
            break
        fit = _fit_sphere(cap[keep])
    if fit is None or not 0.006 <= fit[1] <= 0.05:
        return None
    return np.asarray(fit[0], float), float(fit[1])


def _handles(frame: Frame, pl: _Plane, roi: np.ndarray, P: np.ndarray,
             p: PartDetectParams) -> list[dict]:
    """Bars and knobs protruding from the plane ``pl``."""
    with np.errstate(invalid="ignore"):
        band = roi & (pl.heights > p.protrusion[0]) & (pl.heights < p.protrusion[1])
    pix = np.flatnonzero(band)
    if len(pix) < 25:
        return []
    if len(pix) > 40000:
        pix = pix[:: len(pix) // 40000 + 1]
    pts = P.reshape(-1, 3)[pix]
    labels = np.asarray(o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
                        .cluster_dbscan(eps=0.012, min_points=10))
    found = []
    for lab in range(labels.max() + 1 if len(labels) else 0):
        m = labels == lab
        if m.sum() < 25:
            continue
        hp = pts[m]
        if np.percentile((hp - pl.p0) @ pl.n, 98) > p.protrusion[1] - 0.015:
            continue      # it runs out of the band: a wall or an edge, not a handle on it
        ab = np.column_stack([(hp - pl.p0) @ pl.u, (hp - pl.p0) @ pl.v])
        ab_c = ab - ab.mean(axis=0)
        _, evecs = np.linalg.eigh(ab_c.T @ ab_c / len(ab_c))
        e1 = evecs[:, 1]
        ext1 = float(np.ptp(np.percentile(ab_c @ e1, [1, 99])))
        ext2 = float(np.ptp(np.percentile(ab_c @ evecs[:, 0], [1, 99])))
        if p.bar_length[0] <= ext1 <= p.bar_length[1] and ext2 <= 0.05 and ext1 > 2 * ext2:
            pose = _bar_pose(hp, pl, e1)
            kind = "bar"
            if pose["length"] < 0.6 * p.bar_length[0]:
                continue       # its grip is too short: posts or an edge, not a bar
        elif p.knob_size[0] <= ext1 <= p.knob_size[1] and ext1 <= 2.2 * ext2:
            knob = _knob_pose(hp, pl)
            if knob is None:
                continue
            pose = {"centre": knob[0], "dir": pl.v.copy(), "length": 0.0, "radius": knob[1]}
            kind = "knob"
        else:
            continue
        found.append({"kind": kind, "pix": pix[m], "n_points": int(m.sum()), **pose})
    return found


def _face(frame: Frame, pl: _Plane, roi: np.ndarray, P: np.ndarray, normals: np.ndarray,
          handle: dict, p: PartDetectParams) -> tuple[np.ndarray, np.ndarray] | None:
    """The face patch under the handle: (a range, b range) in the plane's (u, v)."""
    with np.errstate(invalid="ignore"):    # on the plane and facing as it does: not the strip
        on = (roi & (np.abs(pl.heights) < p.plane_threshold)     # where a surface crosses it
              & (np.abs(normals @ pl.n) > 0.9))
    edges = cv2.dilate(depth_edges(frame.depth).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    n_lab, lab = cv2.connectedComponents((on & ~edges).astype(np.uint8), connectivity=4)
    H, W = frame.depth.shape
    vs, us = np.divmod(handle["pix"], W)
    win = lab[max(0, vs.min() - 12):min(H, vs.max() + 13), max(0, us.min() - 12):
              min(W, us.max() + 13)]
    ids = np.unique(win[win > 0])
    if len(ids) == 0:
        return None
    # the handle's own edges may cut its face in pieces: the face is every sizeable piece of
    # the plane that reaches the handle
    sizes = np.bincount(lab.ravel(), minlength=n_lab)
    keep = ids[sizes[ids] >= 100]
    if len(keep) == 0:
        return None
    patch = np.flatnonzero(np.isin(lab, keep))
    pts = P.reshape(-1, 3)[patch[:: max(1, len(patch) // 20000)]]
    a, b = (pts - pl.p0) @ pl.u, (pts - pl.p0) @ pl.v
    return np.percentile(a, [0.5, 99.5]), np.percentile(b, [0.5, 99.5])


def _fits(pl: _Plane, h: dict, face: tuple, p: PartDetectParams) -> bool:
    """A handle stands on a face big enough to be a part's, inside it, and is shorter than
    it (an edge of something else seen past a plane is not a handle)."""
    (a_lo, a_hi), (b_lo, b_hi) = face
    if a_hi - a_lo < p.min_face[0] or b_hi - b_lo < p.min_face[1]:
        return False
    a, b = (h["centre"] - pl.p0) @ pl.u, (h["centre"] - pl.p0) @ pl.v
    if not (a_lo < a < a_hi and b_lo < b < b_hi):
        return False
    along_u = abs(h["dir"] @ pl.u) > 0.7
    return h["length"] < 0.9 * ((a_hi - a_lo) if along_u else (b_hi - b_lo))


def detect_parts(frame: Frame, base: np.ndarray, params: PartDetectParams = PartDetectParams(),
                 joint: str = "auto") -> list[PartEstimate] | str:
    """Every articulated part with a handle in view (see the module docstring), or why none."""
    from skills.perception.articulated_open import opened_parts

    p = params
    planes = _planes(frame, base, p)
    P = depth_to_points(frame)
    normals = organized_normals(P.astype(np.float32))
    rel = P - base
    with np.errstate(invalid="ignore"):
        roi = ((rel[..., 0] >= p.roi_ahead[0]) & (rel[..., 0] <= p.roi_ahead[1])
               & (np.abs(rel[..., 1]) <= p.roi_half_width) & (P[..., 2] >= p.min_height))
    parts = _parts_on(frame, planes, roi, P, normals, p, joint)
    if parts:
        return opened_parts(frame, base, parts, p.open_facing_closed, p.open_min_deg)
    # a door swung open faces away from the robot: its leaf turned sideways, found open
    turned = _planes(frame, base, p, (p.open_facing, 0.5), p.n_planes + 3)
    parts = opened_parts(frame, base, _parts_on(frame, turned, roi, P, normals, p, joint),
                         1.0, p.open_min_deg, only_measured=True)
    if parts:
        return parts
    if not planes + turned:
        return "no vertical plane facing the robot (no cabinet, drawer or door front in view)"
    return (f"no handle (bar or knob) protrudes from any of the {len(planes + turned)} "
            f"vertical faces in view (nor a door's leaf swung open from its box's front)")


def _parts_on(frame: Frame, planes: list[_Plane], roi: np.ndarray, P: np.ndarray,
              normals: np.ndarray, p: PartDetectParams, joint: str) -> list[PartEstimate]:
    """The parts whose handle stands on a face of one of ``planes``."""
    parts: list[tuple[float, PartEstimate]] = []
    for i, pl in enumerate(planes):
        for h in _handles(frame, pl, roi, P, p):
            face = _face(frame, pl, roi, P, normals, h, p)
            if face is None or not _fits(pl, h, face, p):
                continue
            standoff = float((h["centre"] - pl.p0) @ pl.n)
            if any(np.linalg.norm(h["centre"] - e.handle_centre) < 0.04 and s <= standoff
                   for s, e in parts):
                continue     # seen from a plane nearer behind it already
            parts = [(s, e) for s, e in parts
                     if np.linalg.norm(h["centre"] - e.handle_centre) >= 0.04]
            parts.append((standoff, _estimate(pl, planes[:i] + planes[i + 1:], h, face, P,
                                              roi & (np.abs(normals @ pl.n) > 0.9), p,
                                              joint)))
    return [e for _, e in parts]


def _estimate(pl: _Plane, others: list[_Plane], h: dict, face: tuple, P: np.ndarray,
              roi: np.ndarray, p: PartDetectParams, joint: str) -> PartEstimate:
    (a_lo, a_hi), (b_lo, b_hi) = face
    width, height = float(a_hi - a_lo), float(b_hi - b_lo)
    centre = pl.p0 + 0.5 * (a_lo + a_hi) * pl.u + 0.5 * (b_lo + b_hi) * pl.v
    hc = np.asarray(h["centre"], float)
    a_h, b_h = float((hc - pl.p0) @ pl.u), float((hc - pl.p0) @ pl.v)
    offset = (a_h - 0.5 * (a_lo + a_hi)) / max(width, 1e-6)
    vertical_bar = h["kind"] == "bar" and abs(unit(h["dir"]) @ pl.v) > 0.8
    hinged = abs(offset) > (p.revolute_offset / 2 if vertical_bar else p.revolute_offset)
    kind = joint if joint != "auto" else ("revolute" if hinged else "prismatic")
    if kind == "revolute":
        a_hinge = a_lo if offset > 0 else a_hi
        point = pl.p0 + a_hinge * pl.u + b_h * pl.v
        axis = pl.v if np.cross(pl.v, hc - point) @ pl.n > 0 else -pl.v
    else:
        point, axis = hc.copy(), pl.n.copy()
    # the object's front this face lies in: the plane's points facing its way (not the line
    # a table top meets it in) connected to the face (skills/perception/front_rect.py)
    with np.errstate(invalid="ignore"):
        on = np.flatnonzero(roi & (np.abs(pl.heights) < p.plane_threshold))
    pts = P.reshape(-1, 3)[on[:: max(1, len(on) // 20000)]]
    c_ab = np.array([(centre - pl.p0) @ pl.u, (centre - pl.p0) @ pl.v])
    a_run, b_run = connected_span(np.column_stack([(pts - pl.p0) @ pl.u,
                                                   (pts - pl.p0) @ pl.v]), c_ab)
    body_point = pl.p0 + 0.5 * sum(a_run) * pl.u + 0.5 * sum(b_run) * pl.v
    body_half = (0.5 * (a_run[1] - a_run[0]), 0.5 * (b_run[1] - b_run[0]))
    conf = min(1.0, h["n_points"] / 150.0)
    est = PartEstimate(point=centre, normal=pl.n.copy(), u=pl.u.copy(), v=pl.v.copy(),
                       width=width, height=height, body_point=body_point, body_half=body_half,
                       handle_kind=h["kind"], handle_centre=hc, handle_dir=unit(h["dir"]),
                       handle_length=float(h["length"]), handle_radius=float(h["radius"]),
                       joint=kind, joint_point=point, joint_axis=unit(axis),
                       hypothesis="geometry" if joint == "auto" else f"given: {joint}",
                       confidence=float(conf), n_points=int(h["n_points"]))
    if kind == "prismatic":
        # an open drawer stands in front of a parallel face of its object: closed = there
        behind = [(o.inliers, float((pl.p0 - o.p0) @ o.n)) for o in others
                  if o.n @ pl.n > np.cos(np.radians(5.0))]
        behind = [(k, d) for k, d in behind if 0.015 < d < p.max_open_m]
        if behind:
            d = max(behind)[1]
            shift = pl.n * d
            est = dataclasses.replace(est, point=centre - shift, handle_centre=hc - shift,
                                      joint_point=point - shift, q=d,
                                      body_point=body_point - shift)
            return est
    return est


def select_part(parts: list[PartEstimate], select: str, base: np.ndarray) -> PartEstimate:
    """The part the task names: top/bottom (handle height), left/right (seen from the robot:
    left = +y of its base), nearest (to the base), any (the best seen)."""
    if select == "top":
        return max(parts, key=lambda e: e.handle_centre[2])
    if select == "bottom":
        return min(parts, key=lambda e: e.handle_centre[2])
    if select in ("left", "right"):
        sign = 1.0 if select == "left" else -1.0
        return max(parts, key=lambda e: sign * (e.handle_centre[1] - base[1]))
    if select == "nearest":
        return min(parts, key=lambda e: float(np.linalg.norm(e.handle_centre - base)))
    return max(parts, key=lambda e: e.confidence * e.width * e.height)


class DetectPart(Skill):
    """Skill plug-in: capture a depth frame and find the articulated part the task names."""

    name = "detect_part"
    description = ("Detect an articulated part in depth: its front face, handle (bar or knob) "
                   "and joint hypothesis (prismatic or revolute).")
    params = (
        Param("part", "PartEstimate", "out", "the part: face, handle, joint hypothesis"),
        Param("select", "str", "in", "which part: any, top, bottom, left, right, nearest"),
        Param("joint", "str", "in", "auto (from the geometry), prismatic or revolute"),
    )
    tuning: ClassVar[type] = PartDetectParams
    reads_optional = ("part",)      # the part as a motion of it has shown it

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        select, joint = str(inputs["select"]), str(inputs["joint"])
        if select not in SELECTIONS or joint not in JOINTS:
            return SkillResult.failure(f"select {select!r} / joint {joint!r}: expected one of "
                                       f"{SELECTIONS} / {JOINTS}")
        frame = self.ctx.camera.capture()
        base = np.asarray(self.ctx.model.T_world_base[:3, 3], float)
        from skills.perception.articulated_sense import seen_moving_or_why, seen_moving_text

        seen, lost = seen_moving_or_why(frame, self.world.get("part"))   # a motion moved it
        if seen is not None:
            return SkillResult.success(seen_moving_text(seen), part=seen)
        t0 = time.perf_counter()
        out = detect_parts(frame, base, params_for(PartDetectParams, self.ctx, self.name), joint)
        dt = round(time.perf_counter() - t0, 4)
        if isinstance(out, str):
            return SkillResult.failure(out, detect_s=dt)
        part = select_part(out, select, base)
        res = SkillResult.success(f"{part.handle_kind} on a {part.width:.2f} x "
                                  f"{part.height:.2f} m face, {part.joint} ({len(out)} parts "
                                  f"seen), open {part.opening_text()}"
                                  + (f"; {lost}" if lost else ""), part=part)
        res.info = {"detect_s": dt, "part": part.to_log(), "seen": len(out)}
        return res
