"""The estimate of an articulated part (drawer, cabinet door, microwave door) from depth:
its front face, its handle and a joint hypothesis, world frame, metres and radians.

The estimate keeps the part's *closed* face (the reference) and its opening ``q`` along the
joint (m for a prismatic joint, rad for a revolute one); the face and handle where they stand
now are the reference moved by ``q`` (``face_now``, ``handle_now``).  Registered as the value
type ``PartEstimate`` (entry-point group ``adl_exec.value_types``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from adl_exec.geometry import rotation_about, unit

VALUE_TYPES: dict[str, str] = {
    "PartEstimate": "a perceived articulated part: front face, handle (bar or knob) and joint "
                    "hypothesis (skills.perception.articulated_types.PartEstimate)",
}


def _r(v: np.ndarray, nd: int = 4) -> list[float]:
    return [round(float(x), nd) for x in np.asarray(v, float).ravel()]


@dataclass
class PartEstimate:
    """A perceived articulated part.

    Face (closed): ``point`` (its centre), ``normal`` (toward the robot), ``u`` (horizontal,
    in the face), ``v`` (up), ``width`` x ``height``.  ``body_point``/``body_half`` (u, v):
    the rectangle of the object's front the face lies in (the carcass, for the planning
    scene).  Handle (closed): ``handle_kind`` bar or knob, ``handle_centre`` (the bar's axis
    at its middle, a knob's centre), ``handle_dir`` (the bar's direction; a knob: ``v``),
    ``handle_length``, ``handle_radius``.  Joint: ``joint`` prismatic or revolute,
    ``joint_point`` (on the hinge line, or the handle centre), ``joint_axis`` (unit; a positive
    motion opens: along ``normal`` for a drawer, the hinge signed so the handle swings toward
    the robot), ``q`` the opening now (m or rad), ``hypothesis`` how the joint was found.
    """

    point: np.ndarray
    normal: np.ndarray
    u: np.ndarray
    v: np.ndarray
    width: float
    height: float
    body_point: np.ndarray
    body_half: tuple[float, float]
    handle_kind: str
    handle_centre: np.ndarray
    handle_dir: np.ndarray
    handle_length: float
    handle_radius: float
    joint: str
    joint_point: np.ndarray
    joint_axis: np.ndarray
    q: float = 0.0
    hypothesis: str = "geometry"
    confidence: float = 1.0
    n_points: int = 0

    # ------------------------------------------------------------------ moved along the joint
    def transform(self, q: float) -> tuple[np.ndarray, np.ndarray]:
        """(R, t): x_now = R x_closed + t for opening ``q`` (m or rad)."""
        axis = unit(np.asarray(self.joint_axis, float))
        if self.joint == "prismatic":
            return np.eye(3), axis * q
        R = rotation_about(axis, q)
        c = np.asarray(self.joint_point, float)
        return R, c - R @ c

    def face_now(self, q: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(centre, normal, u) of the face at opening ``q`` (default: the estimate's)."""
        R, t = self.transform(self.q if q is None else q)
        return R @ self.point + t, R @ self.normal, R @ self.u

    def handle_now(self, q: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(centre, direction, outward normal) of the handle at opening ``q``."""
        R, t = self.transform(self.q if q is None else q)
        return R @ self.handle_centre + t, R @ self.handle_dir, R @ self.normal

    def at(self, q: float, hypothesis: str | None = None) -> PartEstimate:
        """The same part, opened to ``q``."""
        return replace(self, q=float(q), hypothesis=hypothesis or self.hypothesis)

    @property
    def standoff(self) -> float:
        """The handle's centre in front of the face, m."""
        return float((np.asarray(self.handle_centre) - self.point) @ self.normal)

    def opening_text(self, q: float | None = None) -> str:
        q = self.q if q is None else q
        return f"{q * 100:.1f} cm" if self.joint == "prismatic" else f"{np.degrees(q):.1f} deg"

    def to_log(self) -> dict:
        return {"point": _r(self.point), "normal": _r(self.normal), "width": round(self.width, 3),
                "height": round(self.height, 3), "handle_kind": self.handle_kind,
                "handle_centre": _r(self.handle_centre), "handle_dir": _r(self.handle_dir),
                "handle_length": round(self.handle_length, 3),
                "handle_radius": round(self.handle_radius, 4), "joint": self.joint,
                "joint_point": _r(self.joint_point), "joint_axis": _r(self.joint_axis),
                "q": round(float(self.q), 4), "hypothesis": self.hypothesis,
                "confidence": round(self.confidence, 3), "n_points": self.n_points}
