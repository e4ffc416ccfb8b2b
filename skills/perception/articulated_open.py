"""A hinged part found swung open: how far, from the front of the box it hinges on.

A door's leaf seen on its own says nothing about where it closes: the detector's face is its
face *now*, and taken as the closed reference a door left ajar would be "closed".  A cabinet
or a microwave is a box whose top the camera sees from above; the top's side facing the robot
is the box's front, and a door closes flush with it.  So for a revolute part whose face is
turned away from the robot (more than ``facing_closed`` says), the box top level with the
leaf's top is found (``free_object.detect_surfaces``: horizontal RANSAC planes as
rectangles); the side of its rectangle facing the robot gives the closed face's normal, the
line where the leaf's plane meets the front's is the hinge (it must fall at an end of the
front, away from the handle), and the leaf's turn from the front about it is its opening.
The estimate is returned in the detector's convention: its closed face (the face now turned
back by the opening) and the opening ``q``.

A leaf with no such box at its hinge (a room door in a wall) is reported as seen, closed.
Nothing here reads the simulator.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from adl_exec.geometry import rotation_about, unit
from skills.perception.articulated_types import PartEstimate
from skills.perception.frame import Frame, depth_to_points
from skills.perception.free_object import FreeObjectParams, detect_surfaces
from skills.perception.free_object_types import SurfaceEstimate

HINGE_NEAR_M = 0.07          # the hinge within this of the ends of the box's front (m)
TOP_ABOVE_M = (-0.06, 0.12)  # the box's top from the leaf's top edge (m)
HANDLE_OUT_M = 0.03          # the handle at least this far in front of the box's front (m)
LEAF_M = 0.02                # prior: the leaf's thickness (an overlay door's back face closes
#                              on its box's front, its hinge at that face's edge)
FLAT = np.array([1.0, 1.0, 0.0])


def front_of(top: SurfaceEstimate, base: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """The side of ``top``'s rectangle that faces the robot: (its outward horizontal normal,
    its middle, its direction, its half length), world m."""
    u = unit(np.asarray(top.u, float) * FLAT)
    w = np.cross([0.0, 0.0, 1.0], u)
    c = np.asarray(top.centre, float)
    to_robot = unit((base - c) * FLAT)
    sides = [(s * m, half, along, half_along)
             for m, half, along, half_along in ((u, top.half[0], w, top.half[1]),
                                                (w, top.half[1], u, top.half[0]))
             for s in (1.0, -1.0)]
    n, half, along, half_along = max(sides, key=lambda side: float(side[0] @ to_robot))
    return n, c + n * half, along, float(half_along)


def refined_front(frame: Frame, top: SurfaceEstimate,
                  front: tuple[np.ndarray, np.ndarray, np.ndarray, float]
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """``front`` fitted to the top's own edge: of the top's points (within 6 mm of its height)
    the outermost across the front in every 1 cm along it, a line through them by least
    squares with the 20 % farthest from it dropped once.  The rectangle's sides (a raster's
    minimum-area box) are ~2 deg off; the edge's own points are not."""
    n, middle, along, half_along = front
    P = depth_to_points(frame).reshape(-1, 3)
    with np.errstate(invalid="ignore"):
        near = np.abs(P[:, 2] - top.z) < 0.006
    pts = P[near]
    rel = (pts - middle) * FLAT
    a, d = rel @ along, rel @ n
    keep = (np.abs(a) < half_along - 0.02) & (np.abs(d) < 0.05)
    if np.count_nonzero(keep) < 50:
        return front
    a, d = a[keep], d[keep]
    bins = np.floor(a / 0.01).astype(int)
    edge = [(float(np.mean(a[bins == b])), float(np.max(d[bins == b]))) for b in np.unique(bins)]
    if len(edge) < 8:
        return front
    E = np.array(edge)
    for _ in range(2):
        slope, offset = np.polyfit(E[:, 0], E[:, 1], 1)
        res = np.abs(E[:, 1] - (slope * E[:, 0] + offset))
        E = E[res <= np.percentile(res, 80)] if len(E) > 10 else E
    t = unit(along + n * slope)                 # the edge's direction, horizontal
    n_fit = unit(np.cross(t, [0.0, 0.0, 1.0]))
    n_fit = n_fit if n_fit @ n > 0 else -n_fit
    return n_fit, middle + n * offset, t if t @ along > 0 else -t, half_along


def hinge_at_front(part: PartEstimate, front: tuple[np.ndarray, np.ndarray, np.ndarray, float]
                   ) -> np.ndarray | None:
    """Where the plane of the leaf's back face (``LEAF_M`` behind the face seen) meets the
    box's front plane, at the handle's height: the hinge of a leaf turned away from that
    front -- if it falls at an end of the front (within ``HINGE_NEAR_M``) and the handle
    stands out in front of the box (a leaf swung open toward the robot); else None.  A leaf
    partly hidden (an arm in front of it) still gives its plane, where its seen edges would
    not."""
    n_front, middle, along, half_along = front
    n_leaf = unit(np.asarray(part.normal, float) * FLAT)
    A = np.array([n_leaf[:2], n_front[:2]])
    if abs(np.linalg.det(A)) < np.sin(np.radians(5.0)):
        return None                      # the leaf is (nearly) in the front's plane
    b = np.array([n_leaf[:2] @ np.asarray(part.point, float)[:2] - LEAF_M,
                  n_front[:2] @ middle[:2]])
    xy = np.linalg.solve(A, b)
    hinge = np.array([xy[0], xy[1], float(part.handle_centre[2])])
    off = float((hinge - middle) @ along)
    if not half_along - HINGE_NEAR_M <= abs(off) <= half_along + HINGE_NEAR_M:
        return None
    to_handle = (np.asarray(part.handle_centre, float) - hinge) * FLAT
    return hinge if float(to_handle @ n_front) > HANDLE_OUT_M else None


def opening_from_front(part: PartEstimate, n_front: np.ndarray) -> float:
    """The angle (rad) about the part's hinge from a face with normal ``n_front`` (closed) to
    the part's face now; positive opens (the hinge is signed so)."""
    axis = unit(np.asarray(part.joint_axis, float))
    n_now = unit(np.asarray(part.normal, float))
    return float(np.arctan2(axis @ np.cross(n_front, n_now), n_front @ n_now))


def hinged_at(part: PartEstimate, hinge: np.ndarray) -> PartEstimate:
    """``part`` (its face as seen now) hinged at ``hinge``: the axis signed so that opening
    swings the handle toward the face's normal, the face from the hinge to its far edge."""
    n = unit(np.asarray(part.normal, float))
    v = np.array([0.0, 0.0, 1.0])
    hc = np.asarray(part.handle_centre, float)
    axis = v if np.cross(v, hc - hinge) @ n > 0 else -v
    e = unit(np.cross(v, n))
    e = e if e @ (hc - hinge) > 0 else -e
    c = np.asarray(part.point, float)
    u = unit(np.asarray(part.u, float))
    far = max(float(e @ (c + s * u * 0.5 * part.width - hinge)) for s in (1.0, -1.0))
    point = hinge + e * 0.5 * far + n * float(n @ (c - hinge))
    point[2] = c[2]
    return replace(part, joint_point=hinge, joint_axis=axis, width=far, point=point)


def closed_estimate(part: PartEstimate, q: float, top: SurfaceEstimate,
                    front: tuple[np.ndarray, np.ndarray, np.ndarray, float]) -> PartEstimate:
    """``part`` (its face as seen now, hinged) turned back by ``q`` about its hinge: the closed
    face and handle, opened ``q``; the object's front from the box's top down to the leaf's
    foot."""
    n_front, middle, _, half_along = front
    R = rotation_about(unit(np.asarray(part.joint_axis, float)), -q)
    c = np.asarray(part.joint_point, float)

    def back(x: np.ndarray) -> np.ndarray:
        return R @ (np.asarray(x, float) - c) + c

    foot = float(part.point[2] - 0.5 * part.height)
    body_point = np.array([middle[0], middle[1], 0.5 * (foot + top.z)])
    return replace(part, point=back(part.point), normal=R @ part.normal, u=R @ part.u,
                   v=R @ part.v, handle_centre=back(part.handle_centre),
                   handle_dir=R @ part.handle_dir, body_point=body_point,
                   body_half=(half_along, 0.5 * (top.z - foot)), q=float(q),
                   hypothesis="geometry, seen open")


def box_front(frame: Frame | None, surfaces: list[SurfaceEstimate], part: PartEstimate,
              base: np.ndarray) -> tuple[SurfaceEstimate, tuple, np.ndarray] | None:
    """The top of the box ``part`` hinges on, that box's front and the hinge; or None."""
    top_edge = float(part.point[2] + 0.5 * part.height)
    for s in sorted(surfaces, key=lambda s: -s.n_points):
        if not TOP_ABOVE_M[0] <= s.z - top_edge <= TOP_ABOVE_M[1]:
            continue
        front = front_of(s, base)
        front = front if frame is None else refined_front(frame, s, front)
        hinge = hinge_at_front(part, front)
        if hinge is not None:
            return s, front, hinge
    return None


def opened_parts(frame: Frame, base: np.ndarray, parts: list[PartEstimate],
                 facing_closed: float, min_deg: float,
                 only_measured: bool = False) -> list[PartEstimate]:
    """``parts`` with every door leaf turned away from the robot measured against its box's
    front (the module docstring); drawers and leaves facing the robot are left as found --
    or, with ``only_measured`` (faces turned far from the robot, where no drawer front or
    closed door stands), dropped, as is a leaf no box front was found for."""
    turned = [k for k, e in enumerate(parts) if e.joint == "revolute"
              and float(unit(np.asarray(e.normal, float)) @ unit(
                  (base - e.point) * np.array([1.0, 1.0, 0.0]))) < facing_closed]
    surfaces = detect_surfaces(frame, base, FreeObjectParams()) if turned else []
    out: list[PartEstimate | None] = [None if only_measured else e for e in parts]
    for k in turned:
        found = box_front(frame, surfaces, parts[k], base)
        if found is None:
            continue
        top, front, hinge = found
        hinged = hinged_at(parts[k], hinge)
        q = opening_from_front(hinged, front[0])
        if q >= np.radians(min_deg):
            out[k] = closed_estimate(hinged, q, top, front)
    return [e for e in out if e is not None]
