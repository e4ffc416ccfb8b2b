"""What every feeding skill shares: the allowed-contact sets, the start configuration, the
jerk-limited slow servo move and the level check of a planned trajectory."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from skills.motion.service import MotionError, MotionService, line_poses, motion_service
from skills.motion.timing import servo_move
from skills.motion.types import Trajectory
from skills.motion.values import HeldObject, start_config

IN_BOWL = frozenset({"spoon~bowl"})
CLEAR: frozenset[str] = frozenset()  # nothing may touch: the planning bowl is hollow
# the drag through the food: the scoop slides on the bowl's floor and up its wall (the planning
# scene's box around the curved scoop grazes them); its handle and the hand may not touch it
SCOOPING = frozenset({"spoon:tip~bowl"})
AT_MOUTH = frozenset({"spoon:tip~user_zone"})


@dataclass(frozen=True)
class ServoParams:
    """The slow, jerk-limited (ruckig) straight move near the user: fractions of the arm's
    joint velocity, acceleration and jerk limits; ``check_every`` samples are collision
    checked, ``step_m`` apart the Cartesian line's poses."""

    speed_frac: float = 0.08
    acc_frac: float = 0.1
    jerk_frac: float = 0.05
    step_m: float = 0.01
    check_every: int = 6


def motion(ctx: Any) -> MotionService:
    """The shared planning scene and planner of this run."""
    return motion_service(ctx)


def start_q(ctx: Any, value: Any) -> np.ndarray:
    """Where a motion planned from the symbolic pose ``value`` starts (the encoders' reading
    when the arm is there already)."""
    return start_config(value, ctx.arm.joint_state()[0])


def check_level(motion: MotionService, traj: Trajectory, held: HeldObject,
                tol_deg: float) -> float:
    """The held object's worst tilt (deg) of its z axis from vertical along ``traj`` (every
    third sample); a MotionError over ``tol_deg``."""
    axis = held.T_tcp_obj[:3, 2]
    worst = 0.0
    for q in traj.q[::3]:
        z = motion.kin.fk(q)[:3, :3] @ axis
        worst = max(worst, float(np.degrees(np.arccos(np.clip(z[2], -1.0, 1.0)))))
    if worst > tol_deg:
        raise MotionError(f"the spoon would tilt {worst:.1f} deg > {tol_deg:.1f}")
    return worst


def servo(motion: MotionService, q0: np.ndarray, T_goal: np.ndarray, allowed: frozenset[str],
          kind: str, params: ServoParams) -> Trajectory:
    """Slow, jerk-limited (ruckig) straight-ish move to the TCP pose ``T_goal``; collision
    checked with the held spoon."""
    kin = motion.kin
    path = motion.cartesian_path(q0, line_poses(kin.fk(q0), T_goal, params.step_m), kind=kind,
                                 allowed=allowed)
    traj = servo_move(q0, path[-1], kin.vel_limits * params.speed_frac,
                      kin.acc_limits * params.acc_frac, kin.jerk_limits * params.jerk_frac,
                      dt=motion.dt, kind=kind, allowed=allowed)
    for k in range(0, len(traj.q), max(1, params.check_every)):
        hits = motion.scene.collisions(traj.q[k], allowed)
        if hits:
            raise MotionError(f"{kind}: collision at t={traj.t[k]:.2f} s: {hits[0]}")
    traj.end_pose = kin.fk(path[-1])
    return traj
