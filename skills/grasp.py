"""Grasp synthesis: isGraspPossible(grasp, obj), and the strategy for a lever handle.

The hand approaches along the door's inward normal, closes its fingers across the bar (the
finger axis perpendicular to the bar in the door plane), at a point towards the lever's tip for
torque.  A grasp is possible when both the pre-grasp and the grasp have a collision-free IK
solution (the fingers may touch the handle, nothing else may).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from adl_exec.geometry import rotation_about, unit
from adl_exec.skill import Param, Skill, SkillContext, SkillResult
from adl_exec.worldmodel import WorldView
from skills.grasp_strategies import strategies, strategy_for
from skills.motion.errors import JointLimitReached
from skills.motion.service import (
    MotionError,
    MotionService,
    OutOfReach,
    arc_poses,
    grasp_postures,
    line_poses,
    motion_service,
)
from skills.motion.skills import pull_path, retreat_pose, returned_handle_line, turn_axis
from skills.motion.values import ArmPose, Grasp, SweptMotion

PRE_GRASP_DISTANCE = 0.10
ALLOWED = frozenset({"handle"})
TILTS_DEG = (0.0, 35.0, 20.0, 50.0, -20.0)
LOOKAHEAD_TURN_DEG = 45.0   # a lever needs about this much to unlatch
LOOKAHEAD_PULL_DEG = 25.0   # and the door this much swing to count as open
LOOKAHEAD_RETREAT_M = 0.06
LOOKAHEAD_PHASES = ("turn", "pull", "return", "retreat")
REACH_SHORTFALL_M = 0.01    # an IK miss by more than this is distance; less, joint limits


def handle_grasp_candidates(handle: Any) -> list[tuple[np.ndarray, np.ndarray]]:
    """(grasp pose 4x4, approach) candidates: along the bar, both finger orientations."""
    axis, bar = unit(handle.axis), unit(handle.bar_dir)
    approach = -axis
    fingers = unit(np.cross(axis, bar))
    out = []
    for tilt in TILTS_DEG:   # the bar is round: the approach may pitch about it
        a = rotation_about(bar, np.radians(tilt)) @ approach
        for s in (handle.length - 0.035, handle.length - 0.05):
            s = float(np.clip(s, 0.03, handle.length - 0.015))
            point = np.asarray(handle.pivot, float) + bar * s
            for y0 in (fingers, -fingers):
                y = rotation_about(bar, np.radians(tilt)) @ y0
                T = np.eye(4)
                T[:3, :3] = np.column_stack([np.cross(y, a), y, a])
                T[:3, 3] = point
                out.append((T, a))
    return out


@dataclass(frozen=True)
class LookaheadFailure:
    """Where the look-ahead from one grasp posture stopped: the phase, how much of the whole
    task it had done (0..1), and the motion error (an OutOfReach carries the shortfall)."""

    phase: str
    progress: float
    error: MotionError

    def describe(self) -> str:
        err = self.error
        if isinstance(err, OutOfReach) and err.position_error_m >= REACH_SHORTFALL_M:
            span = {"turn": (LOOKAHEAD_TURN_DEG, "of lever turn"),
                    "pull": (LOOKAHEAD_PULL_DEG, "of door swing")}.get(self.phase)
            where = (f" at {span[0] * err.pose / err.poses:.0f} deg {span[1]}" if span
                     else f" at pose {err.pose}/{err.poses}")
            return (f"the {self.phase} needs the hand {err.position_error_m:.2f} m beyond "
                    f"reach{where}")
        return f"{err} (in reach, but not in a posture the joints allow)" \
            if isinstance(err, OutOfReach) else str(err)

    def shortfall_m(self) -> float | None:
        """How far beyond reach the hand had to go (m), or None when that is not why."""
        err = self.error
        if isinstance(err, OutOfReach) and err.position_error_m >= REACH_SHORTFALL_M:
            return float(err.position_error_m)
        return None


def lever_task_failure(motion: MotionService, q_grasp: np.ndarray, handle: Any,
                       door: Any | None) -> LookaheadFailure | None:
    """Look ahead: from this grasp, can the arm do the whole lever task?  None if so.

    Turn the lever, swing the door (if the planning scene knows it), turn the lever back and
    back the hand out.  A grasp the arm cannot finish the task from is no grasp for this task.
    """
    held = ALLOWED
    phase = "turn"

    def failed(err: MotionError) -> LookaheadFailure:
        done = (err.pose / err.poses if isinstance(err, OutOfReach | JointLimitReached)
                else 0.0)
        return LookaheadFailure(phase, (LOOKAHEAD_PHASES.index(phase) + done)
                                / len(LOOKAHEAD_PHASES), err)

    try:
        T = motion.kin.fk(q_grasp)
        axis = turn_axis(handle)
        angle = np.radians(LOOKAHEAD_TURN_DEG)
        q = motion.cartesian_path(q_grasp, arc_poses(T, handle.pivot, axis, angle), kind="turn",
                                  allowed=held, avoid_limits=True)[-1]
        turn = SweptMotion(np.asarray(handle.pivot, float), axis, angle)
        pull = None
        phase = "pull"
        if door is not None:
            path, pull = pull_path(motion, q, door, np.radians(LOOKAHEAD_PULL_DEG),
                                   keep_moved=False)
            q = path[-1]
        phase = "return"
        pivot, axis_now = returned_handle_line(turn, pull)
        q = motion.cartesian_path(q, arc_poses(motion.kin.fk(q), pivot, axis_now, -angle),
                                  kind="return", allowed=held, avoid_limits=True)[-1]
        phase = "retreat"
        T = motion.kin.fk(q)
        motion.cartesian_path(q, line_poses(T, retreat_pose(T, LOOKAHEAD_RETREAT_M)),
                              kind="retreat", allowed=held)
    except MotionError as err:
        return failed(err)
    return None


class IsGraspPossible(Skill):
    name = "isGraspPossible"
    description = ("Find a reachable, collision-free grasp (and pre-grasp) on a perceived object, "
                   "with the grasp strategy registered for its type.")
    params = (Param("grasp", "Grasp", "out", "the grasp, with joint solutions"),
              Param("obj", "HandleEstimate|SpoonEstimate|PartEstimate", "in",
                    "the handle, spoon or articulated part to grasp"))
    reads_optional = ("door", "bowl", "mouth", "table_z")   # what the strategies look at

    @classmethod
    def tuning_tables(cls) -> dict[str, type]:
        """The grasp strategies' tuning sets by their skill_params keys (a strategy function
        may carry them as its ``tuning`` attribute)."""
        out: dict[str, type] = {}
        for fn in strategies().values():
            out.update(getattr(fn, "tuning", {}) or {})
        return out

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        obj = inputs["obj"]
        strategy = strategy_for(obj)
        if strategy is None:
            return SkillResult.failure(
                f"no grasp strategy for a {type(obj).__name__} (strategies: "
                f"{', '.join(sorted(strategies())) or 'none'})")
        return strategy(self.ctx, self.world, obj)


def ik_best_miss(motion: MotionService, candidates: list[tuple[np.ndarray, np.ndarray]],
                 q_now: np.ndarray, rng: np.random.Generator
                 ) -> tuple[float, float, np.ndarray | None]:
    """The IK's best miss over the candidates and the usual seeds: (m, deg, its posture)."""
    best: tuple[float, float, np.ndarray | None] = (np.inf, np.inf, None)
    for T, _ in candidates:
        for k, seed in enumerate(motion.ik_seeds(T, q_now, rng)):
            res = motion.kin.ik(T, seed, fallback=k == 0)
            miss = (float(res.position_error), float(np.degrees(res.rotation_error)))
            if miss < best[:2]:
                best = (*miss, res.q)
    return best


def reach_shortfall(motion: MotionService, candidates: list[tuple[np.ndarray, np.ndarray]],
                    q_now: np.ndarray, rng: np.random.Generator) -> str:
    """Why no grasp pose has a posture, as the IK's best miss over the candidates and the usual
    seeds: the hand short of the pose (m), or at it but turned (deg), or neither (then the
    postures collide or meet the joint limits)."""
    return miss_reason(motion, ik_best_miss(motion, candidates, q_now, rng))


def miss_reason(motion: MotionService, best: tuple[float, float, np.ndarray | None]) -> str:
    """``reach_shortfall``'s words for an IK best miss."""
    pos, rot, q = best
    if pos >= REACH_SHORTFALL_M:
        return f"the nearest grasp pose is {pos:.2f} m beyond reach"
    if rot >= 1.0:
        return f"the grasp poses are in reach, but the hand stays {rot:.0f} deg off them"
    if q is not None and not motion.kin.within_limits(q, 0.02):
        joint = int(np.argmin(motion.kin.limit_margin(q)))
        return f"the grasp poses are in reach only with joint {joint + 1} at its limit"
    hits = motion.scene.collisions(q, ALLOWED) if q is not None else []
    return (f"the grasp poses are in reach, but the arm would collide ({hits[0]})" if hits
            else "the grasp poses are in reach, but no posture with a reachable pre-grasp")


def lever_handle_grasp(ctx: SkillContext, world: WorldView, handle: Any) -> SkillResult:
    """A grasp on a lever handle from which the whole lever task can be done."""
    motion = motion_service(ctx)
    q_now, _ = ctx.arm.joint_state()
    candidates = handle_grasp_candidates(handle)
    # 1) every reachable grasp posture with a reachable pre-grasp, cheapest first: close
    #    to the current posture and clear of the joint limits
    options = grasp_postures(motion, candidates, q_now, ctx.rng, PRE_GRASP_DISTANCE,
                             allowed=ALLOWED)
    # 2) the first from which the whole task can be done
    furthest: LookaheadFailure | None = None
    for rank, (_, T, T_pre, q_grasp, q_pre, approach) in enumerate(options, start=1):
        failure = lever_task_failure(motion, q_grasp, handle, world.get("door"))
        if failure is None:
            grasp = Grasp("handle", ArmPose(T_pre, q_pre), ArmPose(T, q_grasp), approach,
                          width=2 * float(handle.radius))
            return SkillResult.success(f"grasp posture {rank} of {len(options)} "
                                       f"({len(candidates)} grasp poses)", grasp=grasp)
        if furthest is None or failure.progress > furthest.progress:
            furthest = failure
    if furthest is not None:
        why = f"; the furthest got {furthest.progress:.0%} of the way: {furthest.describe()}"
        short = furthest.shortfall_m()
    else:
        best = ik_best_miss(motion, candidates, q_now, ctx.rng)
        why = f"; {miss_reason(motion, best)}"
        short = best[0] if best[0] >= REACH_SHORTFALL_M else None
    info = {} if short is None else {"out_of_reach_m": round(short, 4)}  # adl_exec/reach.py
    return SkillResult.failure(
        f"no grasp on the handle at {np.round(handle.pivot, 3).tolist()} lets the arm turn it "
        f"and open the door: {len(options)} reachable postures of {len(candidates)} grasp "
        f"poses, none feasible for the whole task{why}", **info)
