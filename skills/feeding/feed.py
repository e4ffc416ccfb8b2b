"""isFeedPossible: a level transport (OMPL + optimiser, hard tilt tolerance) from above the
bowl to in front of the user's mouth, then a slow jerk-limited approach to the lips.

Only the spoon's tip may enter the user's clearance zone, and only on that final approach.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from adl_exec.geometry import rotation_about, unit
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.feeding.common import AT_MOUTH, ServoParams, check_level, motion, servo, start_q
from skills.feeding.frames import level_frame, tcp_for
from skills.motion.constraints import Constraints
from skills.motion.service import MotionError, MotionService
from skills.motion.skills import concatenate
from skills.motion.values import ArmPose, HeldObject


@dataclass(frozen=True)
class FeedParams:
    """Where and how the spoon is brought to the mouth (isFeedPossible; the spoon grasp's
    look-ahead and the trace back's retreat use it too)."""

    standoff_m: float = 0.045   # scoop centre in front of the perceived lips: the front edge
    #   1.25 cm from them, room for ~9 mm of hand-spoon error along the handle on the first
    #   bite (not yet located: a heaped scoop hides its floor).  3.5 cm put the edge at the
    #   lips, and on seed 206 the tip hit the face
    standoff_located_m: float = 0.035  # ... once refineHeldSpoon located the spoon in the hand
    #   (within ~2 mm): the front edge at the lips, 7.5 mm from the skull under them (seed
    #   245: 0 of 3 delivered at 4.5 cm)
    approach_m: float = 0.10    # the slow final approach to the mouth
    touch_stop_n: float = 3.0   # N: the approach stops at the first push this hard on the
    #   spoon (its rim meeting the lips) and eases off: before the scoop's floor is seen the
    #   spoon may sit ~1 cm deeper in the hand than estimated (seed 212: 8 mm; the rim then
    #   pressed the face with 24 N and the spoon tipped 19 deg in the grip, spilling 16 pieces)
    yaws_deg: tuple[float, ...] = (0.0, 20.0, -20.0, 35.0, -35.0)  # handle directions tried
    level_tol_deg: float = 5.0  # the planned tolerance (the task's hard limit is 10 deg)
    servo: ServoParams = field(default_factory=ServoParams)


def feed_goal(mouth: Any, standoff: float, yaw: float = 0.0) -> np.ndarray:
    """The level spoon frame ``standoff`` (m) in front of the lips, pointing at the mouth;
    ``yaw`` (rad) turns the handle about the scoop's centre (the scoop still in front of the
    mouth)."""
    f = unit(np.array([mouth.face_dir[0], mouth.face_dir[1], 0.0]))
    x = rotation_about(np.array([0.0, 0.0, 1.0]), yaw) @ f
    return level_frame(np.asarray(mouth.position, float) + f * standoff, x)


def feed_standoff(held: HeldObject, params: FeedParams = FeedParams()) -> float:
    """How far (m) in front of the lips the scoop's centre stops: nearer once the spoon's
    place in the hand has been measured, since its error then no longer has to fit the gap."""
    return params.standoff_located_m if held.located else params.standoff_m


def feed_reachable(motion: MotionService, held: HeldObject, mouth: Any, q_seed: np.ndarray,
                   params: FeedParams = FeedParams(), seed: int = 0) -> bool:
    """Look-ahead for a grasp: some feeding yaw has collision-free IK at the mouth."""
    for yaw in params.yaws_deg:
        T = tcp_for(feed_goal(mouth, feed_standoff(held, params) + params.approach_m,
                              np.radians(yaw)), held)
        seeds = motion.ik_seeds(T, q_seed, np.random.default_rng(seed))
        if motion.solve_ik(T, seeds) is not None:
            return True
    return False


class IsFeedPossible(Skill):
    name = "isFeedPossible"
    tuning: ClassVar[type] = FeedParams
    description = ("Plan feeding: a level transport (OMPL + optimiser, hard tilt tolerance) to "
                   "in front of the mouth, then a slow jerk-limited approach.")
    params = (Param("traj", "Trajectory", "out", "transport + approach"),
              Param("end", "Pose", "out", "the arm pose with the spoon at the mouth"),
              Param("start", "Any", "in", "the arm pose with the spoon lifted above the bowl"),
              Param("held", "HeldObject", "in", "the spoon in the hand"),
              Param("mouth", "MouthEstimate", "in", "the perceived mouth"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        P = params_for(FeedParams, self.ctx, self.name)
        mo, held, mouth = motion(self.ctx), inputs["held"], inputs["mouth"]
        q0 = start_q(self.ctx, inputs["start"])
        level = Constraints("level", float(np.radians(P.level_tol_deg)),
                            tool_axis=held.T_tcp_obj[:3, 2], free_yaw=False)
        why = ""
        standoff = feed_standoff(held, P)
        for yaw in P.yaws_deg:   # the handle straight out from the face first
            T_pre = tcp_for(feed_goal(mouth, standoff + P.approach_m, np.radians(yaw)), held)
            T_at = tcp_for(feed_goal(mouth, standoff, np.radians(yaw)), held)
            try:
                transport, _ = mo.plan_constrained(q0, T_pre, level)
                approach = servo(mo, transport.q[-1], T_at, AT_MOUTH, "approach", P.servo)
                traj = concatenate(transport, approach)
                traj.touch_stop = (transport.duration, P.touch_stop_n)
                worst = check_level(mo, traj, held, P.level_tol_deg)
            except MotionError as err:
                why += f"{'; ' if why else ''}yaw {yaw:+.0f} deg: {err}"
                continue
            end = ArmPose(T_at, traj.q[-1])
            return SkillResult.success(
                f"transport {transport.duration:.1f} s + approach {approach.duration:.1f} s, "
                f"handle {yaw:+.0f} deg off the face direction, spoon tilt <= {worst:.1f} deg",
                traj=traj, end=end)
        return SkillResult.failure(f"no level way to the mouth ({len(P.yaws_deg)} handle "
                                   f"directions: {why})")
