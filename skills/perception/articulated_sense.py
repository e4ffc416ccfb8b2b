"""Where an articulated part stands now, from one depth frame, and what its motion says about
its joint.

Given the part as estimated (its closed face, joint hypothesis and expected opening ``q``),
the points of its face are taken where the hypothesis puts them (a door's whole leaf; a
drawer's front beside and around the handle, as it may be flush with its chest's front; from
5 cm behind to 10 cm in front of the expected face: a part moved
further than expected has come toward the robot; the handle and the fingers on it left
out), a RANSAC plane is fitted to them (cloud.segment_plane, refined by least squares), and
compared with the closed face:

* the normal has not turned (< ``turn_deg``): the face moved straight along its normal by
  the plane's offset -- a prismatic joint, or a revolute one barely opened;
* it has turned: a revolute joint, whose hinge is the line where the closed face's plane and
  the face's plane now meet (signed so that a positive angle swings the handle toward the
  robot), opened by the angle between the normals.

So a wrong hypothesis (a drawer taken for a door, the hinge on the wrong side) is corrected
by what the part did.  No simulator truth is read here.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from adl_exec.geometry import unit
from skills.perception.articulated_types import PartEstimate
from skills.perception.cloud import pixel_points, refine_plane, segment_plane, strided_pixels
from skills.perception.frame import Frame


@dataclass(frozen=True)
class PartSenseParams:
    """Tuning of the part sensing (``skill_params: {followPart: {...}}`` and the sensors)."""

    region_m: tuple[float, float] = (0.20, 0.12)   # m either side of the handle (across, up)
    depth_m: tuple[float, float] = (-0.05, 0.10)   # m behind / in front of the expected face
    handle_clear_m: float = 0.05                   # m around the handle left out (fingers)
    plane_threshold: float = 0.005                 # m
    min_points: int = 60                           # face points to trust a fit
    turn_deg: float = 3.0                          # a face turned more than this: revolute
    hinge_refit_deg: float = 8.0                   # the hinge is refitted past this turn
    refit_points: int = 150                        # and on at least this many face points
    seed: int = 0


@dataclass
class PartSensing:
    """The part as sensed: the updated estimate (joint and opening), the face's fit."""

    part: PartEstimate
    n_points: int
    turned_deg: float          # the face normal's turn from closed
    offset_m: float            # the face's offset along the closed normal
    switched: str = ""         # why the joint hypothesis changed, if it did

    def to_log(self) -> dict:
        return {"q": round(float(self.part.q), 4), "joint": self.part.joint,
                "n_points": self.n_points, "turned_deg": round(self.turned_deg, 2),
                "offset_m": round(self.offset_m, 4), "switched": self.switched}


def face_points(frame: Frame, part: PartEstimate, q: float,
                p: PartSenseParams = PartSenseParams()) -> np.ndarray:
    """Depth points of the face around the handle where opening ``q`` puts it."""
    c, n, u = part.face_now(q)
    hc, _, _ = part.handle_now(q)
    v = unit(np.cross(n, u))
    if v[2] < 0:
        v = -v
    P = pixel_points(frame, strided_pixels(frame, 2))
    if part.joint == "revolute":    # a door leaf is its whole face: less of it is hidden
        a, b = (P - c) @ u, (P - c) @ v
        half_a, half_b = 0.5 * part.width - 0.03, 0.5 * part.height - 0.03
    else:                           # a drawer's front may be flush with its chest's: near
        a, b = (P - hc) @ u, (P - hc) @ v                               # the handle only
        half_a = min(p.region_m[0], 0.5 * part.width - 0.01)
        half_b = min(p.region_m[1], 0.5 * part.height - 0.01)
    d = (P - c) @ n
    near = (np.abs(a) < half_a) & (np.abs(b) < half_b) & (d > p.depth_m[0]) & (d < p.depth_m[1])
    ah, bh = (P - hc) @ u, (P - hc) @ v
    handle = ((np.abs(ah) < 0.5 * part.handle_length + p.handle_clear_m)
              & (np.abs(bh) < p.handle_clear_m) & (d > 0.012))
    return P[near & ~handle]


def sense_part(frame: Frame, part: PartEstimate, q_expected: float,
               p: PartSenseParams = PartSenseParams()) -> PartSensing | str:
    """The part's opening now and its joint as its motion shows it (module docstring)."""
    pts = face_points(frame, part, q_expected, p)
    if len(pts) < p.min_points:
        return (f"the part's face is not in view around its handle ({len(pts)} points where "
                f"it should be at {part.opening_text(q_expected)})")
    rng = np.random.default_rng(p.seed)
    model, inl = segment_plane(pts, p.plane_threshold, 300, rng)
    if len(inl) < p.min_points:
        return f"no plane on the part's face ({len(inl)} of {len(pts)} points on one)"
    n1 = np.asarray(model[:3], float)
    c_exp, n_exp, _ = part.face_now(q_expected)
    if n1 @ n_exp < 0:
        n1 = -n1
    p1, n1 = refine_plane(pts, pts[inl].mean(axis=0), n1,
                          (2 * p.plane_threshold, p.plane_threshold))
    n0, c0 = unit(np.asarray(part.normal, float)), np.asarray(part.point, float)
    turned = float(np.degrees(np.arccos(np.clip(n0 @ n1, -1.0, 1.0))))
    offset = float((p1 - c0) @ n0)
    n_on = int(np.count_nonzero(np.abs((pts - p1) @ n1) < p.plane_threshold))
    if turned < p.turn_deg:
        if part.joint == "prismatic":
            moved = part.q > 0.03 and part.hypothesis == "geometry"
            return PartSensing(part.at(offset, "seen sliding" if moved else None), n_on,
                               turned, offset)
        # a revolute hypothesis: the angle that puts the handle's face where it is now
        R = float(np.linalg.norm(np.cross(part.joint_axis, part.handle_centre
                                          - part.joint_point)))
        return PartSensing(part.at(offset / max(R, 0.05)), n_on, turned, offset)
    if part.joint == "revolute" and (turned < p.hinge_refit_deg or n_on < p.refit_points):
        axis = unit(np.asarray(part.joint_axis, float))   # too little turn to place the hinge
        angle = float(np.arctan2(axis @ np.cross(n0, n1), n0 @ n1))
        return PartSensing(part.at(angle, "seen turning" if turned > 5.0 else None), n_on,
                           turned, offset)
    w = unit(np.cross(n0, n1))
    hc = np.asarray(part.handle_centre, float)
    A = np.vstack([n0, n1, w])
    hinge = np.linalg.solve(A, np.array([n0 @ c0, n1 @ p1, w @ hc]))
    axis = w if np.cross(w, hc - hinge) @ n0 > 0 else -w
    angle = float(np.arctan2(axis @ np.cross(n0, n1), n0 @ n1))
    switched = ""
    moved = float(np.linalg.norm(hinge - part.joint_point)) if part.joint == "revolute" else 0.0
    if part.joint != "revolute":
        switched = f"the face turned {turned:.1f} deg: a hinged part, not a drawer"
    elif moved > 0.03:
        switched = f"the hinge is {moved * 100:.0f} cm from where the geometry put it"
    now = replace(part, joint="revolute", joint_point=hinge, joint_axis=axis, q=angle,
                  hypothesis="seen turning")
    return PartSensing(now, n_on, turned, offset, switched)


def as_seen_moving(frame: Frame, known: PartEstimate | None) -> PartEstimate | None:
    """The part an earlier motion of it showed (its hypothesis ``seen sliding/turning``, or
    any hypothesis -- the affordance memory's -- it was moved along, open now), sensed where
    it stands in ``frame``; None when there is none or it is not seen.  A detector asked again
    after a motion starts from this: a door left half open is no closed face to start from."""
    return seen_moving_or_why(frame, known)[0]


def seen_moving_or_why(frame: Frame, known: PartEstimate | None
                       ) -> tuple[PartEstimate | None, str]:
    """``as_seen_moving`` and, when it finds nothing, why not ('' when nothing moved yet)."""
    if known is None or not (known.hypothesis.startswith("seen") or abs(known.q) > 0.01):
        return None, ""
    sensed = sense_part(frame, known, known.q)
    if isinstance(sensed, str):
        return None, f"the part open {known.opening_text()} before is not seen again: {sensed}"
    return sensed.part, ""


def seen_moving_text(part: PartEstimate) -> str:
    return f"the part as its motion showed it ({part.joint}), open {part.opening_text()}"
