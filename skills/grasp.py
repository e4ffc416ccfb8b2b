"""Grasp synthesis: isGraspPossible(grasp, obj), and the strategy for a lever handle.

The hand approaches along the door's inward normal, closes its fingers across the bar (the
finger axis perpendicular to the bar in the door plane), at a point towards the lever's tip for
torque.  A grasp is possible when both the pre-grasp and the grasp have a collision-free IK
solution (the fingers may touch the handle, nothing else may).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.geometry import rotation_about, unit
from adl_exec.skill import Param, Skill, SkillContext, SkillResult
from adl_exec.worldmodel import WorldView
from skills.grasp_strategies import strategies, strategy_for
from skills.motion.service import (
    MotionError,
    MotionService,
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


def lever_task_feasible(motion: MotionService, q_grasp: np.ndarray, handle: Any,
                        door: Any | None) -> bool:
    """Look ahead: from this grasp, can the arm do the whole lever task?

    Turn the lever, swing the door (if the planning scene knows it), turn the lever back and
    back the hand out.  A grasp the arm cannot finish the task from is no grasp for this task.
    """
    held = ALLOWED
    try:
        T = motion.kin.fk(q_grasp)
        axis = turn_axis(handle)
        angle = np.radians(LOOKAHEAD_TURN_DEG)
        q = motion.cartesian_path(q_grasp, arc_poses(T, handle.pivot, axis, angle), kind="turn",
                                  allowed=held)[-1]
        turn = SweptMotion(np.asarray(handle.pivot, float), axis, angle)
        pull = None
        if door is not None:
            path, pull = pull_path(motion, q, door, np.radians(LOOKAHEAD_PULL_DEG),
                                   keep_moved=False)
            q = path[-1]
        pivot, axis_now = returned_handle_line(turn, pull)
        q = motion.cartesian_path(q, arc_poses(motion.kin.fk(q), pivot, axis_now, -angle),
                                  kind="return", allowed=held)[-1]
        T = motion.kin.fk(q)
        motion.cartesian_path(q, line_poses(T, retreat_pose(T, LOOKAHEAD_RETREAT_M)),
                              kind="retreat", allowed=held)
    except MotionError:
        return False
    return True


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
    for rank, (_, T, T_pre, q_grasp, q_pre, approach) in enumerate(options, start=1):
        if lever_task_feasible(motion, q_grasp, handle, world.get("door")):
            grasp = Grasp("handle", ArmPose(T_pre, q_pre), ArmPose(T, q_grasp), approach,
                          width=2 * float(handle.radius))
            return SkillResult.success(f"grasp posture {rank} of {len(options)} "
                                       f"({len(candidates)} grasp poses)", grasp=grasp)
    return SkillResult.failure(
        f"no grasp on the handle at {np.round(handle.pivot, 3).tolist()} lets the arm turn it "
        f"and open the door: {len(options)} reachable postures of {len(candidates)} grasp "
        f"poses, none feasible for the whole task")
