"""Time parameterisation: toppra (time-optimal under joint velocity and acceleration limits) for
planned paths, ruckig (jerk-limited) for short servo moves.

toppra enforces limits at its grid points only (accelerations may overshoot between them), so
limits are scaled down and the grid is made dense in proportion to the path length.
"""

from __future__ import annotations

import numpy as np
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint
from ruckig import InputParameter, OutputParameter, Result, Ruckig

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
                 allowed: frozenset[str] = frozenset(), sample_dt: float = 0.01) -> Trajectory:
    """A time-optimal trajectory through the waypoints ``path`` (K x 7).

    Sampled every ``sample_dt`` (the controller interpolates linearly between samples at the
    physics rate ``dt``; at these accelerations the error is ~1e-4 rad).  The grid has 40
    points per radian of path (150 to 300).
    """
    del dt  # the physics rate does not change the sampling; kept for callers' clarity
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
    # "natural" ends (zero curvature): with "clamped" ends (zero path slope) a coarse grid can
    # pinch the path speed to ~0 at the last grid point -- a 2 s motion took 98 s
    spline = ta.SplineInterpolator(ss, path, bc_type="natural")
    gridpoints = int(np.clip(40 * np.sum(seg), 150, 300))
    cons = [constraint.JointVelocityConstraint(np.vstack([-vel_limits, vel_limits]).T),
            constraint.JointAccelerationConstraint(np.vstack([-acc_limits, acc_limits]).T)]
    solver = algo.TOPPRA(cons, spline, gridpoints=np.linspace(0, 1, gridpoints),
                         parametrizer="ParametrizeSpline")
    jnt = solver.compute_trajectory(0.0, 0.0)
    if jnt is None:
        raise RuntimeError("toppra found no feasible time parameterisation")
    duration = float(jnt.duration)
    t = np.append(np.arange(0.0, duration, sample_dt), duration)
    q = np.asarray(jnt(t))
    qd = np.asarray(jnt(t, 1))
    q[-1], qd[-1], qd[0] = path[-1], 0.0, 0.0
    return Trajectory(t, q, qd, kind, allowed, stats={"toppra_duration_s": round(duration, 3)})


def servo_move(q0: np.ndarray, q1: np.ndarray, vmax: np.ndarray, amax: np.ndarray,
               jmax: np.ndarray, *, dt: float = 1.0 / 240.0, kind: str = "servo",
               allowed: frozenset[str] = frozenset()) -> Trajectory:
    """A short jerk-limited point-to-point move with ruckig (rest to rest, time-synchronised).

    For small corrections and slow final approaches (to the mouth) where a planned path is not
    needed; ruckig's community version computes point-to-point moves offline.
    """
    q, qd, result = rest_to_rest(q0, q1, vmax, amax, jmax, dt, 100_000)
    if result != Result.Finished:
        raise RuntimeError(f"ruckig could not compute the move ({result})")
    t = np.arange(len(q)) * dt
    return Trajectory(t, q, qd, kind, allowed,
                      stats={"ruckig_duration_s": round(float(t[-1]), 3)})


def rest_to_rest(q0: np.ndarray, q1: np.ndarray, vmax: np.ndarray, amax: np.ndarray,
                 jmax: np.ndarray, dt: float, max_steps: int
                 ) -> tuple[np.ndarray, np.ndarray, Result]:
    """ruckig from rest at ``q0`` to rest at ``q1`` within the limits (rad, rad/s, rad/s^2,
    rad/s^3), stepped every ``dt`` s: positions, velocities and ruckig's final result."""
    dof = len(q0)
    otg, inp, out = Ruckig(dof, dt), InputParameter(dof), OutputParameter(dof)
    inp.current_position = [float(v) for v in q0]
    inp.current_velocity = [0.0] * dof
    inp.current_acceleration = [0.0] * dof
    inp.target_position = [float(v) for v in q1]
    inp.target_velocity = [0.0] * dof
    inp.target_acceleration = [0.0] * dof
    inp.max_velocity = [float(v) for v in vmax]
    inp.max_acceleration = [float(v) for v in amax]
    inp.max_jerk = [float(v) for v in jmax]
    return ruckig_rollout(otg, inp, out, np.asarray(q0, float), np.zeros(dof), max_steps)


def ruckig_rollout(otg: Ruckig, inp: InputParameter, out: OutputParameter, q0: np.ndarray,
                   qd0: np.ndarray, max_steps: int) -> tuple[np.ndarray, np.ndarray, Result]:
    """Step ruckig's online generator to the end of its profile: positions and velocities at
    every control cycle, starting with (q0, qd0), and ruckig's final result."""
    qs, vs = [q0], [qd0]
    result = Result.Working
    while result == Result.Working and len(qs) < max_steps:
        result = otg.update(inp, out)
        qs.append(np.array(out.new_position))
        vs.append(np.array(out.new_velocity))
        out.pass_to_input(inp)
    return np.array(qs), np.array(vs), result
