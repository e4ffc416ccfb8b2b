"""Joint paths along a list of TCP poses: IK seeded from the previous pose, every step checked
(reach, posture jumps, joint limits, collisions).

A long Cartesian motion (a door's 25-deg pull, a cabinet door's swing) followed with the least
joint motion can drive a joint into its limit where a redundant arm (the Panda's seventh joint)
had the freedom to keep it clear.  ``self_motion`` uses that freedom: before each pose the
seed moves along the Jacobian's null space (which leaves the TCP where it is, to first order)
away from the limits of the joints within ``AVOID_WITHIN_RAD`` of one.  It does nothing on a
non-redundant arm (the JACO2: no null space) or where no joint is near its limit.

Near a singularity one Cartesian step may need a large joint step.  A step over
``max_jump`` is looked at more closely (``refine_step``): followed in ``REFINE_STEPS`` sub-steps,
it is kept when each moves the joints less than half as far -- the arm sweeping fast but
continuously through one posture -- and refused as a posture jump when one sub-step still
jumps (the IK flipped to another branch).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from skills.motion.errors import JointLimitReached, OutOfReach, StoppedAtPose
from skills.motion.kinematics import RobotKinematics

MAX_JOINT_STEP = 0.15    # rad: more between two 1-deg / 5-mm Cartesian steps is a posture jump
LIMIT_BAND_RAD = 0.01    # a pose nearer a joint limit than this is refused
AVOID_WITHIN_RAD = 0.6   # joints nearer their limit than this are pushed back by self-motion
SELF_MOTION_STEP_RAD = 0.04   # the largest self-motion of any joint per pose (rad)
REFINE_STEPS = 6         # sub-steps a jumping step is followed in


def self_motion_step(kin: RobotKinematics, q: np.ndarray, within: float = AVOID_WITHIN_RAD,
                     max_step: float = SELF_MOTION_STEP_RAD) -> np.ndarray:
    """A joint displacement (rad) in the TCP Jacobian's null space at ``q`` that moves the
    joints within ``within`` of a limit back towards the middle of their ranges, each weighed
    by how deep it is in that band; the largest joint step is ``max_step`` times the deepest
    joint's depth squared (1 at its limit).  Zero when no joint is
    near a limit or the arm has no redundancy there."""
    q = np.asarray(q, float)
    depth = np.clip((within - kin.limit_margin(q)) / within, 0.0, 1.0)
    if not depth.any():
        return np.zeros_like(q)
    want = depth ** 2 * np.sign(kin.mid - q)
    J = kin.jacobian(q)
    null = np.eye(len(q)) - np.linalg.pinv(J, rcond=1e-6) @ J
    dq = null @ want
    if float(dq @ want) <= 1e-6 * float(want @ want):   # the null space carries ~none of it
        return np.zeros_like(q)
    # as far as the deepest joint is into its band: 0 at its edge, ``max_step`` at the limit
    return dq * (max_step * float(np.max(depth)) ** 2 / float(np.max(np.abs(dq))))


def between(T0: np.ndarray, T1: np.ndarray, n: int) -> list[np.ndarray]:
    """``n`` poses from ``T0`` (excluded) to ``T1`` (included): positions interpolated,
    orientations slerped."""
    slerp = Slerp([0, 1], Rotation.from_matrix([T0[:3, :3], T1[:3, :3]]))
    out = []
    for k in range(1, n + 1):
        T = np.eye(4)
        T[:3, :3] = slerp(k / n).as_matrix()
        T[:3, 3] = T0[:3, 3] + (T1[:3, 3] - T0[:3, 3]) * (k / n)
        out.append(T)
    return out


def refine_step(kin: RobotKinematics, q_prev: np.ndarray, T_prev: np.ndarray, T: np.ndarray,
                max_jump: float, n: int = REFINE_STEPS) -> list[np.ndarray] | None:
    """The joint configurations of ``n`` sub-steps from ``q_prev`` (at ``T_prev``) to ``T``
    when each moves the joints less than ``max_jump / 2`` (a continuous sweep), else None."""
    out, q = [], np.asarray(q_prev, float)
    for T_sub in between(T_prev, T, n):
        res = kin.ik(T_sub, q, pos_tol=2e-4, rot_tol=2e-3, posture_gain=0.0)
        if not res.success or float(np.max(np.abs(res.q - q))) > max_jump / 2:
            return None
        q = res.q
        out.append(q)
    return out


def follow_poses(kin: RobotKinematics, is_hit: Callable[[np.ndarray], object], q0: np.ndarray,
                 poses: list[np.ndarray], *, kind: str,
                 before_check: Callable[[int], None] | None = None,
                 self_motion: bool = False, max_jump: float = MAX_JOINT_STEP) -> np.ndarray:
    """The joint path from ``q0`` through IK solutions of ``poses`` (4x4 world TCP poses).

    ``is_hit(q)`` returns the first collision at ``q`` (falsy if none); ``before_check(i)``
    runs before pose ``i`` is checked (obstacles carried along); more than ``max_jump`` (rad)
    of any joint between two poses is a posture jump.  Raises OutOfReach,
    JointLimitReached or MotionError (a posture jump, a collision) with the pose it failed at.
    """
    path = [np.asarray(q0, float)]
    for i, T in enumerate(poses):
        seed = path[-1] + (self_motion_step(kin, path[-1]) if self_motion else 0.0)
        seed = np.clip(seed, kin.lower, kin.upper)
        # tight tolerances: IK residual noise between waypoints makes a wiggly spline
        res = kin.ik(T, seed, pos_tol=2e-4, rot_tol=2e-3, posture_gain=0.0)
        q = res.q
        if not res.success:
            raise OutOfReach(kind, i + 1, len(poses), float(res.position_error),
                             float(np.degrees(res.rotation_error)))
        jump = float(np.max(np.abs(q - path[-1])))
        sweep: list[np.ndarray] = []
        if jump > max_jump:
            T_prev = poses[i - 1] if i > 0 else kin.fk(path[-1])
            sweep = refine_step(kin, path[-1], T_prev, T, max_jump) or []
            if not sweep:
                raise StoppedAtPose(kind, i + 1, len(poses), f"the arm would jump {jump:.2f} "
                                    f"rad between poses {i} and {i + 1} (near a singularity)")
            q = sweep[-1]
        for q_k in (*sweep[:-1], q):
            if not kin.within_limits(q_k, LIMIT_BAND_RAD):
                joint = int(np.argmin(kin.limit_margin(q_k)))
                raise JointLimitReached(kind, i + 1, len(poses), joint, float(q_k[joint]))
        if before_check is not None:
            before_check(i)
        for q_k in (*sweep[:-1], q):       # a sweep's sub-steps are checked too
            hit = is_hit(q_k)
            if hit:
                raise StoppedAtPose(kind, i + 1, len(poses),
                                    f"collision at pose {i + 1}/{len(poses)}: {hit}")
        path += [*sweep[:-1], q]
    return np.array(path)
