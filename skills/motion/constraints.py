"""Task constraints on a motion (the thesis' setConstraints): keep a tool level, or rotate
only about one axis, within a tolerance, along the whole trajectory.

A ``Constraints`` value is what ``setConstraints`` binds and ``isConstrainedMotionPossible``
consumes; it turns itself into the optimiser's path constraints and measures how far a
trajectory strays from it (the tolerance is hard: a trajectory beyond it is rejected).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from adl_exec.geometry import angle_between_rotations, unit
from skills.motion.kinematics import RobotKinematics
from skills.motion.optimizer import PathConstraint

KINDS = ("level", "axis", "none")


@dataclass(frozen=True)
class Constraints:
    """``level``: the TCP's ``tool_axis`` stays within ``tolerance`` of world vertical;
    ``axis``: the TCP rotates only about world ``axis``; ``none``: free motion."""

    kind: str
    tolerance: float                     # rad
    tool_axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    free_yaw: bool = True                # a level goal may spin about the vertical

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown constraint kind {self.kind!r}, expected one of {KINDS}")

    @property
    def goal_free_axis(self) -> np.ndarray | None:
        """A level goal may spin about the vertical: yaw is not constrained."""
        return np.array([0.0, 0.0, 1.0]) if self.kind == "level" and self.free_yaw else None

    def path_constraints(self, kin: RobotKinematics, q_start: np.ndarray,
                         tighten: float = 1.0) -> list[PathConstraint]:
        """The optimiser's constraints, with the tolerance scaled by ``tighten`` (< 1 leaves a
        margin for the splined motion between waypoints)."""
        if self.kind == "level":
            return [PathConstraint("level", np.array([0.0, 0.0, 1.0]), self.tolerance * tighten,
                                   tool_axis=unit(self.tool_axis))]
        if self.kind == "axis":
            return [PathConstraint("axis", unit(self.axis), self.tolerance * tighten,
                                   reference=kin.fk(q_start)[:3, :3])]
        return []

    def deviation(self, kin: RobotKinematics, q: np.ndarray, q_start: np.ndarray) -> float:
        """How far (rad) configuration ``q`` is from satisfying the constraint."""
        R = kin.fk(q)[:3, :3]
        if self.kind == "level":
            a = R @ unit(self.tool_axis)
            return float(np.arccos(np.clip(abs(a[2]), -1.0, 1.0)))
        if self.kind == "axis":
            R0 = kin.fk(q_start)[:3, :3]
            from scipy.spatial.transform import Rotation

            r = Rotation.from_matrix(R @ R0.T).as_rotvec()
            u = unit(self.axis)
            return float(np.linalg.norm(r - u * (u @ r)))
        return 0.0

    def worst_violation(self, kin: RobotKinematics, path: np.ndarray, q_start: np.ndarray) -> float:
        return max((self.deviation(kin, q, q_start) for q in path), default=0.0)

    def to_log(self) -> dict:
        return {"kind": self.kind, "tolerance_deg": round(float(np.degrees(self.tolerance)), 3),
                "tool_axis": np.round(self.tool_axis, 3).tolist(),
                "axis": np.round(self.axis, 3).tolist()}


def tilt_deg(kin: RobotKinematics, q: np.ndarray, tool_axis: np.ndarray) -> float:
    """Angle (deg) between the tool axis and the vertical."""
    a = kin.fk(q)[:3, :3] @ unit(tool_axis)
    return float(np.degrees(np.arccos(np.clip(abs(a[2]), -1.0, 1.0))))


__all__ = ["Constraints", "KINDS", "tilt_deg", "angle_between_rotations"]
