"""The optimiser's building blocks: sparse constraint rows, rotation errors with their
Jacobians (so(3) log, left Jacobian inverse, error about all but one axis), resampling a
path to a waypoint count."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.spatial.transform import Rotation

from adl_exec.geometry import unit


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3-vector cross product (np.cross costs ~20 us of axis bookkeeping per call)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


@dataclass
class _Rows:
    """Linearised residuals r + J dx, J sparse over the stacked waypoint variables."""

    r: list[float] = field(default_factory=list)
    rows: list[int] = field(default_factory=list)
    cols: list[int] = field(default_factory=list)
    vals: list[float] = field(default_factory=list)

    def add(self, value: float, blocks: list[tuple[int, np.ndarray]]) -> None:
        k = len(self.r)
        self.r.append(float(value))
        for var0, grad in blocks:
            self.rows.append(np.full(len(grad), k))
            self.cols.append(var0 + np.arange(len(grad)))
            self.vals.append(np.asarray(grad, float))

    def matrix(self, n: int) -> sp.csc_matrix:
        if not self.rows:
            return sp.csc_matrix((len(self.r), n))
        return sp.csc_matrix((np.concatenate(self.vals), (np.concatenate(self.rows),
                                                          np.concatenate(self.cols))),
                             shape=(len(self.r), n))


def _basis_perpendicular(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    w = unit(w)
    a = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u1 = unit(np.cross(w, a))
    return u1, np.cross(w, u1)


def _rotation_log(R: np.ndarray) -> np.ndarray:
    """Rotation vector of R (world frame)."""
    return Rotation.from_matrix(R).as_rotvec()


def _left_jacobian_inverse(r: np.ndarray) -> np.ndarray:
    """Jl^-1(r): d log(exp(w) exp(r)) / dw at w = 0 -- the exact rotation-error Jacobian."""
    theta = float(np.linalg.norm(r))
    K = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    if theta < 1e-6:
        return np.eye(3) - 0.5 * K + K @ K / 12.0
    c = 1.0 / theta**2 - (1.0 + np.cos(theta)) / (2.0 * theta * np.sin(theta))
    return np.eye(3) - 0.5 * K + c * (K @ K)


def _error_but_about(R: np.ndarray, R_ref: np.ndarray,
                     axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World rotation error from R_ref to R ignoring rotation about the world ``axis``, and the
    3x3 map M such that the error's Jacobian is M @ J_w.

    The rotation about the free axis is removed first (it may be large: a yaw-free goal, a
    handle turned 45 deg), leaving a small residual r = log(Rot(axis, -psi) R R_ref') with
    psi chosen so that r is perpendicular to the axis; M accounts for psi moving with q.
    """
    E = R @ R_ref.T
    Q = np.eye(3)
    for _ in range(2):
        psi = float(_rotation_log(E) @ axis)
        step = Rotation.from_rotvec(-psi * axis).as_matrix()
        E, Q = step @ E, step @ Q
    r = _rotation_log(E)
    P = np.eye(3) - np.outer(axis, axis)
    # psi follows q so that r stays perpendicular to the axis:  a' Jl^-1 (Q w - a dpsi) = 0
    Jl = _left_jacobian_inverse(r)
    Ja = Jl @ axis
    return P @ r, P @ (Jl - np.outer(Ja, axis @ Jl) / (axis @ Ja)) @ Q


def resample(path: np.ndarray, n: int) -> np.ndarray:
    """``n`` waypoints evenly spaced by joint-space arc length along a piecewise-linear path."""
    if len(path) == 1:
        return np.repeat(path, n, axis=0)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] < 1e-9:
        return np.repeat(path[:1], n, axis=0)
    targets = np.linspace(0.0, s[-1], n)
    return np.array([np.interp(targets, s, path[:, j]) for j in range(path.shape[1])]).T
