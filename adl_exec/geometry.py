"""Rigid transforms shared by the executive and the skills (numpy only, quaternions x-y-z-w).

pybullet uses the x-y-z-w order too, so poses pass to it without reordering.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation


@dataclass(frozen=True)
class Pose:
    """A pose in the world frame: position (m) and orientation quaternion (x, y, z, w)."""

    position: np.ndarray
    quat: np.ndarray

    @staticmethod
    def from_matrix(T: np.ndarray) -> Pose:
        return Pose(np.asarray(T[:3, 3], float).copy(), Rotation.from_matrix(T[:3, :3]).as_quat())

    @staticmethod
    def from_rotation(position: np.ndarray, R: np.ndarray) -> Pose:
        return Pose(np.asarray(position, float).copy(), Rotation.from_matrix(R).as_quat())

    @property
    def rotation(self) -> np.ndarray:
        return Rotation.from_quat(self.quat).as_matrix()

    def matrix(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = self.rotation
        T[:3, 3] = self.position
        return T

    def to_dict(self) -> dict[str, list[float]]:
        return {"position": [round(float(v), 5) for v in self.position],
                "quat_xyzw": [round(float(v), 5) for v in self.quat]}


def rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    """3x3 rotation of ``angle`` radians about the unit vector ``axis``."""
    axis = np.asarray(axis, float)
    return Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle).as_matrix()


def rotate_pose_about_line(pose: Pose, point: np.ndarray, axis: np.ndarray, angle: float) -> Pose:
    """The pose carried by a rotation of ``angle`` about the line (``point``, ``axis``)."""
    R = rotation_about(axis, angle)
    point = np.asarray(point, float)
    return Pose.from_rotation(point + R @ (pose.position - point), R @ pose.rotation)


def angle_between_rotations(Ra: np.ndarray, Rb: np.ndarray) -> float:
    """Geodesic angle (radians) between two rotation matrices."""
    c = (np.trace(Ra.T @ Rb) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between two vectors, degrees (90 when either is zero)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    c = float(a @ b / max(float(np.linalg.norm(a) * np.linalg.norm(b)), 1e-12))
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, float)
    n = np.linalg.norm(v)
    if n < 1e-12:
        raise ValueError("cannot normalise a zero vector")
    return v / n
