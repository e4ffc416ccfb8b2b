"""Value types produced by the perception skills (world frame, metres)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _r(v, nd: int = 4) -> list[float]:
    return [round(float(x), nd) for x in np.asarray(v, float).ravel()]


@dataclass
class HandleEstimate:
    """A perceived lever handle.

    ``pivot`` is on the lever's rotation axis at the bar's centre line; ``axis`` is the rotation
    axis = the door normal pointing toward the robot; ``bar_dir`` points from the pivot toward the
    lever's free tip; ``length`` is measured from the pivot to the tip.
    """

    pivot: np.ndarray
    axis: np.ndarray
    bar_dir: np.ndarray
    length: float
    radius: float
    confidence: float
    n_points: int
    tip_occluded: bool = False  # the tip end touches an occluder: ``length`` is a lower bound
    kind: str = "lever"  # "lever" or "knob" (a knob: pivot = knob centre, radius = knob's)

    @property
    def tip(self) -> np.ndarray:
        return np.asarray(self.pivot, float) + self.length * np.asarray(self.bar_dir, float)

    def to_log(self) -> dict:
        return {"pivot": _r(self.pivot), "axis": _r(self.axis), "bar_dir": _r(self.bar_dir),
                "length": round(float(self.length), 4), "radius": round(float(self.radius), 4),
                "confidence": round(float(self.confidence), 3), "n_points": int(self.n_points),
                "tip_occluded": bool(self.tip_occluded), "kind": self.kind}


@dataclass
class DoorEstimate:
    """A perceived door: its front-face plane and its hinge line.

    ``normal`` points toward the robot; ``point`` lies on the front face; ``hinge_point`` lies on
    the hinge axis (hinge-side edge of the door, in the front-face plane, at the handle's height);
    ``hinge_axis`` points up.
    """

    normal: np.ndarray
    point: np.ndarray
    hinge_point: np.ndarray
    hinge_axis: np.ndarray
    width: float
    n_inliers: int

    def to_log(self) -> dict:
        return {"normal": _r(self.normal), "point": _r(self.point),
                "hinge_point": _r(self.hinge_point), "hinge_axis": _r(self.hinge_axis),
                "width": round(float(self.width), 4), "n_inliers": int(self.n_inliers)}


@dataclass
class BowlEstimate:
    """A perceived bowl: the centre of its rim circle, its rim radius and the table normal."""

    centre: np.ndarray
    radius: float
    normal: np.ndarray
    confidence: float

    def to_log(self) -> dict:
        return {"centre": _r(self.centre), "radius": round(float(self.radius), 4),
                "confidence": round(float(self.confidence), 3)}


@dataclass
class SpoonEstimate:
    """A perceived spoon (thesis ch. 4): its handle's axis and a grasp along it.

    ``point`` lies on the handle's axis 3 cm from its free end (the grasp point); ``axis`` points
    from the scoop toward the handle's free ``end``; ``approach`` is the grasp approach vector --
    parallel to the table and normal to the vertical plane through the axis (sec. 4.4), pointing
    away from the camera side the robot reaches from; ``closing`` is the gripper's closing
    direction (perpendicular to the spoon's surface, in that vertical plane).
    """

    point: np.ndarray
    axis: np.ndarray
    end: np.ndarray
    approach: np.ndarray
    closing: np.ndarray
    radius: float
    length: float
    confidence: float
    n_points: int
    rejected: int = 0  # rod-like candidates rejected as not enclosed by the bowl

    def to_log(self) -> dict:
        return {"point": _r(self.point), "axis": _r(self.axis), "end": _r(self.end),
                "approach": _r(self.approach), "radius": round(float(self.radius), 4),
                "length": round(float(self.length), 4),
                "confidence": round(float(self.confidence), 3), "n_points": int(self.n_points),
                "rejected": int(self.rejected)}


@dataclass
class ObjectPose:
    """A known object's pose (MOPED-style): ``T_world_obj`` maps model to world coordinates."""

    name: str
    T_world_obj: np.ndarray
    confidence: float
    n_inliers: int
    reprojection_px: float

    @property
    def position(self) -> np.ndarray:
        return np.asarray(self.T_world_obj, float)[:3, 3]

    def to_log(self) -> dict:
        return {"name": self.name, "position": _r(self.position),
                "R": _r(np.asarray(self.T_world_obj)[:3, :3]),
                "confidence": round(float(self.confidence), 3),
                "n_inliers": int(self.n_inliers),
                "reprojection_px": round(float(self.reprojection_px), 2)}


@dataclass
class MouthEstimate:
    """The user's mouth: ``position`` = the lips' centre, ``face_dir`` = the horizontal unit
    vector out of the face (head centre -> lips), and the fitted head sphere."""

    position: np.ndarray
    face_dir: np.ndarray
    head_centre: np.ndarray
    head_radius: float
    confidence: float
    n_points: int

    def to_log(self) -> dict:
        return {"position": _r(self.position), "face_dir": _r(self.face_dir),
                "head_centre": _r(self.head_centre),
                "head_radius": round(float(self.head_radius), 4),
                "confidence": round(float(self.confidence), 3), "n_points": int(self.n_points)}


@dataclass
class FoodCheck:
    """Food on the held spoon: depth points above the scoop's floor, inside its rim."""

    has_food: bool
    n_points: int
    est_pieces: int
    height_mm: float  # the food's top above the scoop floor (95th percentile of the points)
    floor_seen: bool = False  # the scoop's floor was seen between the food (a plane fitted)
    seen: float = 1.0  # the share of the scoop's inside seen (floor or food; the arm hides some)
    shift_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)  # the scoop found this far off the
    #   hand's estimate (along the handle, across, along the normal: the last is the floor as
    #   seen, trustworthy only when floor_seen)

    def to_log(self) -> dict:
        return {"has_food": bool(self.has_food), "n_points": int(self.n_points),
                "est_pieces": int(self.est_pieces), "height_mm": round(float(self.height_mm), 1),
                "floor_seen": bool(self.floor_seen), "seen": round(float(self.seen), 2),
                "shift_mm": [round(float(v), 1) for v in self.shift_mm]}
