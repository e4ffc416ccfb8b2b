"""Time parameterisation with toppra: time-optimal under joint velocity and acceleration limits.

toppra enforces limits at its grid points only (accelerations may overshoot between them), so
limits are scaled down and the grid is made dense in proportion to the path length.
"""

from __future__ import annotations

import numpy as np
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

from skills.motion.types import Trajectory

ta.setup_logging("WARNING")


def densify(path: np.ndarray, max_step: float) -> np.ndarray:
    """Insert points on each straight joint-space segment so no step exceeds ``max_step`` rad.

    A spline through a dense polyline stays close to the collision-checked straight segments.
    """
    out = [path[0]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / max_step)))
        out.extend(a + (b - a) * (k / n) for k in range(1, n + 1))
    return np.array(out)


def parameterise(path: np.ndarray, vel_limits: np.ndarray, acc_limits: np.ndarray, *,
                 dt: float = 1.0 / 240.0, max_step: float = 0.05, kind: str = "free",
                 allowed: frozenset[str] = frozenset()) -> Trajectory:
    """A time-optimal trajectory through the waypoints ``path`` (K x 7), sampled every ``dt``."""
    path = np.asarray(path, float)
    keep = [0]
    for i in range(1, len(path)):       # toppra needs strictly increasing path parameters
        if np.linalg.norm(path[i] - path[keep[-1]]) > 1e-6:
            keep.append(i)
    path = densify(path[keep], max_step)
    if len(path) < 2:
        q = path[:1]
        return Trajectory(np.array([0.0]), q.copy(), np.zeros_like(q), kind, allowed)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    ss = np.concatenate([[0.0], np.cumsum(seg)])
    ss /= ss[-1]
    spline = ta.SplineInterpolator(ss, path, bc_type="clamped")
    gridpoints = max(100, int(60 * np.sum(seg)) + 2 * len(path))
    cons = [constraint.JointVelocityConstraint(np.vstack([-vel_limits, vel_limits]).T),
            constraint.JointAccelerationConstraint(np.vstack([-acc_limits, acc_limits]).T)]
    solver = algo.TOPPRA(cons, spline, gridpoints=np.linspace(0, 1, gridpoints),
                         parametrizer="ParametrizeConstAccel")
    jnt = solver.compute_trajectory(0.0, 0.0)
    if jnt is None:
        raise RuntimeError("toppra found no feasible time parameterisation")
    duration = float(jnt.duration)
    t = np.arange(0.0, duration + dt, dt)
    t[-1] = min(t[-1], duration)
    q = jnt(t)
    qd = jnt(t, 1)
    q[-1], qd[-1] = path[-1], 0.0
    return Trajectory(t, q, qd, kind, allowed, stats={"toppra_duration_s": round(duration, 3)})
