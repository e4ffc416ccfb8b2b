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

    @property
    def tip(self) -> np.ndarray:
        return np.asarray(self.pivot, float) + self.length * np.asarray(self.bar_dir, float)

    def to_log(self) -> dict:
        return {"pivot": _r(self.pivot), "axis": _r(self.axis), "bar_dir": _r(self.bar_dir),
                "length": round(float(self.length), 4), "radius": round(float(self.radius), 4),
                "confidence": round(float(self.confidence), 3), "n_points": int(self.n_points),
                "tip_occluded": bool(self.tip_occluded)}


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
