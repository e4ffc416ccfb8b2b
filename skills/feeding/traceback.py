"""The way back: out of the mouth slowly and level (isTraceBackPossible, also
isLevelRetreatPossible after a stop), level above the bowl, and down into it, level, to the
wait pose over where the spoon rested (isDescentPossible, also after an empty scoop)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from adl_exec.geometry import unit
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.feeding.bowl import BowlPrior, HandleClearance, bowl_floor, clear_handle
from skills.feeding.common import (
    AT_MOUTH,
    IN_BOWL,
    ServoParams,
    check_level,
    motion,
    servo,
    start_q,
)
from skills.feeding.frames import level_frame, spoon_poses, tcp_for
from skills.motion.constraints import Constraints
from skills.motion.service import MotionError, MotionService
from skills.motion.skills import concatenate
from skills.motion.types import Trajectory
from skills.motion.values import ArmPose, HeldObject, config_of


@dataclass(frozen=True)
class TraceBackParams:
    """The retreat from the mouth, the level return and the descent into the bowl."""

    retreat_m: float = 0.10                 # out of the mouth: the approach's length ...
    retreat_shares: tuple[float, ...] = (1.0, 0.7, 0.5)  # ... else these shares of it
    retreat_rise_m: float = 0.01            # the retreat rises this much on its way out
    level_tol_deg: float = 5.0              # the level return's tilt tolerance
    descent_level_m: float = 0.0            # the waiting scoop's floor this far above the rim
    descent_speed_frac: float = 0.10        # of the joint velocity limits
    servo: ServoParams = field(default_factory=ServoParams)
    bowl: BowlPrior = field(default_factory=BowlPrior)
    clearance: HandleClearance = field(default_factory=HandleClearance)


def descent_goal(S_rest: np.ndarray, bowl: Any, floor: float,
                 params: TraceBackParams = TraceBackParams()) -> np.ndarray:
    """Where the spoon waits in the bowl between scoops: level, its handle the rest's way, the
    scoop over where it rested with its floor ``descent_level_m`` above the rim (pushed up
    until the handle clears the rim prior).  Level, so food left on the spoon after a bite does
    not slide off while it goes down; above the food, so the compliant arm is not pushed off
    the pose the next scoop starts from.  It depends on the rest's position and heading only,
    so a wait pose maps to itself."""
    c = np.asarray(bowl.centre, float)
    x = S_rest[:3, 0]
    centre = np.array([S_rest[0, 3], S_rest[1, 3], c[2] + params.descent_level_m])
    T = level_frame(centre, unit(np.array([x[0], x[1], 0.0])))
    return clear_handle(T, c, float(bowl.radius), floor, params.bowl, params.clearance)


def descend_into_bowl(motion: MotionService, q_above: np.ndarray, q_rest: np.ndarray,
                      held: HeldObject, bowl: Any, table_z: float | None,
                      params: TraceBackParams = TraceBackParams()) -> Trajectory:
    """A slow straight line, level, from above the bowl down to the wait pose over where the
    spoon rested (``descent_goal``); the bowl and the held spoon are the planning scene's."""
    floor = bowl_floor(table_z, bowl, params.bowl)
    S_above = held.frame_at(motion.kin.fk(q_above))
    S_goal = descent_goal(held.frame_at(motion.kin.fk(q_rest)), bowl, floor, params)
    poses = [tcp_for(S, held) for S in spoon_poses(S_above, S_goal)]
    return motion.cartesian(q_above, poses, kind="descend", allowed=IN_BOWL,
                            speed=params.descent_speed_frac)


def level_return(motion: MotionService, q0: np.ndarray, q_above: np.ndarray, held: HeldObject,
                 params: TraceBackParams = TraceBackParams()) -> tuple[Trajectory, str]:
    """From the mouth back above the bowl, level like the way there: the user rarely takes
    every piece, and what is left on the spoon must not be tipped onto the user or the table.
    When no level way is found, the unconstrained one (said so in the result)."""
    level = Constraints("level", float(np.radians(params.level_tol_deg)),
                        tool_axis=held.T_tcp_obj[:3, 2], free_yaw=True)
    try:
        traj, _ = motion.plan_constrained(q0, motion.kin.fk(q_above), level)
        check_level(motion, traj, held, params.level_tol_deg)
        return traj, "level return"
    except MotionError as err:
        free, _ = motion.plan_free(q0, q_above)
        return free, f"no level return ({err}): unconstrained"


def retreat_level(motion: MotionService, q0: np.ndarray, distance: float, mouth: Any,
                  params: TraceBackParams = TraceBackParams()) -> Trajectory:
    """Back the spoon out, level, slowly: straight away from the face the way the approach
    came in (the perceived face direction).  With the handle turned at the mouth the spoon's
    axis is not the way in, and backing along it ran the elbow into the robot's own links
    (seed 209)."""
    T0 = motion.kin.fk(q0)
    x = np.asarray(mouth.face_dir, float)
    x = unit(np.array([x[0], x[1], 0.0]))
    goal = T0.copy()
    goal[:3, 3] += x * distance + np.array([0, 0, params.retreat_rise_m])
    return servo(motion, q0, goal, AT_MOUTH | IN_BOWL, "retreat", params.servo)


def first_retreat(motion: MotionService, q0: np.ndarray, mouth: Any,
                  params: TraceBackParams = TraceBackParams()) -> Trajectory:
    """Out of the mouth level and slowly: the full ``retreat_m`` back, else shorter (the arm's
    own links may be in the way of the longest)."""
    err: MotionError | None = None
    for share in params.retreat_shares:
        try:
            return retreat_level(motion, q0, params.retreat_m * share, mouth, params)
        except MotionError as exc:
            err = exc
    raise err if err is not None else MotionError("no retreat distance to try")


class IsTraceBackPossible(Skill):
    name = "isTraceBackPossible"
    tuning: ClassVar[type] = TraceBackParams
    description = "Plan the way back: out of the mouth slowly, above the bowl, into the food."
    params = (Param("traj", "Trajectory", "out", "retreat + transport + descent"),
              Param("end", "Pose", "out", "the arm pose with the spoon back in the bowl"),
              Param("start", "Any", "in", "the arm pose at the mouth"),
              Param("above", "Any", "in", "the arm pose above the bowl (end of the scoop)"),
              Param("goal", "Any", "in", "the pose the spoon rests in the bowl at"),
              Param("held", "HeldObject", "in", "the spoon in the hand"),
              Param("bowl", "BowlEstimate", "in", "the perceived bowl"),
              Param("mouth", "MouthEstimate", "in", "the perceived mouth (the way out)"))
    reads: ClassVar[tuple[str, ...]] = ("table_z",)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        P = params_for(TraceBackParams, self.ctx, self.name)
        mo = motion(self.ctx)
        held = inputs["held"]
        q0 = start_q(self.ctx, inputs["start"])
        try:
            back = first_retreat(mo, q0, inputs["mouth"], P)
            transport, how = level_return(mo, back.q[-1], config_of(inputs["above"]), held, P)
            descent = descend_into_bowl(mo, transport.q[-1], config_of(inputs["goal"]), held,
                                        inputs["bowl"], self.world.get("table_z"), P)
        except MotionError as err:
            return SkillResult.failure(str(err))
        traj = concatenate(concatenate(back, transport), descent)
        out = ArmPose(mo.kin.fk(traj.q[-1]), traj.q[-1])
        return SkillResult.success(f"trace back {traj.duration:.1f} s ({how})", traj=traj,
                                   end=out)


class IsDescentPossible(Skill):
    name = "isDescentPossible"
    description = "Lower the spoon straight back into the bowl, level, over where it rested."
    params = (Param("traj", "Trajectory", "out", "the descent"),
              Param("end", "Pose", "out", "the arm pose with the spoon waiting in the bowl"),
              Param("start", "Any", "in", "the arm pose above the bowl"),
              Param("goal", "Any", "in", "the pose the spoon rests in the bowl at"),
              Param("held", "HeldObject", "in", "the spoon in the hand"),
              Param("bowl", "BowlEstimate", "in", "the perceived bowl"))
    reads: ClassVar[tuple[str, ...]] = ("table_z",)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        P = params_for(TraceBackParams, self.ctx, "isTraceBackPossible")  # one descent
        mo = motion(self.ctx)
        q0 = start_q(self.ctx, inputs["start"])
        try:
            traj = descend_into_bowl(mo, q0, config_of(inputs["goal"]), inputs["held"],
                                     inputs["bowl"], self.world.get("table_z"), P)
        except MotionError as err:
            return SkillResult.failure(str(err))
        end = ArmPose(mo.kin.fk(traj.q[-1]), traj.q[-1])
        return SkillResult.success(f"descent {traj.duration:.1f} s", traj=traj, end=end)


class IsLevelRetreatPossible(Skill):
    name = "isLevelRetreatPossible"
    description = "Back the held spoon away from the user, level and slow (after a stop)."
    params = (Param("traj", "Trajectory", "out", "the retreat"),
              Param("start", "Any", "in", "the arm pose now"),
              Param("distance", "float", "in", "metres"),
              Param("mouth", "MouthEstimate", "in", "the perceived mouth (the way out)"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        P = params_for(TraceBackParams, self.ctx, "isTraceBackPossible")
        try:
            traj = retreat_level(motion(self.ctx), start_q(self.ctx, inputs["start"]),
                                 float(inputs["distance"]), inputs["mouth"], P)
        except MotionError as err:
            return SkillResult.failure(str(err))
        return SkillResult.success(f"level retreat {traj.duration:.1f} s", traj=traj)
