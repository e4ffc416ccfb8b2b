"""The grasp strategy for a PartEstimate (entry point ``adl_exec.grasp_strategies``): close
the fingers on the handle of a drawer, cabinet or microwave door -- across a bar, around a
knob -- approaching along the face's inward normal, and keep the first reachable grasp from
which the arm can also move the part along its hypothesised joint and back off."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from adl_exec.geometry import rotation_about, unit
from adl_exec.skill import SkillContext, SkillResult
from adl_exec.skillparams import params_for
from adl_exec.worldmodel import WorldView
from skills.manipulation.paths import HELD, MOVING, goal_q, joint_path, retreat_failure
from skills.motion.carried import CarriedObstacles
from skills.motion.service import MotionError, grasp_postures, motion_service
from skills.motion.values import ArmPose, Grasp
from skills.perception.articulated_types import PartEstimate


@dataclass(frozen=True)
class PartGraspParams:
    """The part grasp's tuning (``skill_params: {isGraspPossible.part: {...}}``)."""

    pre_grasp_m: float = 0.10                 # m back along the approach
    tilts_deg: tuple[float, ...] = (0.0, 20.0, -20.0, 35.0)   # about the bar (a knob: across)
    shifts_m: tuple[float, ...] = (0.0, 0.025, -0.025)        # along a bar from its middle
    lookahead_prismatic_m: float = 0.25       # the pull the grasp must allow (drawer)
    lookahead_revolute_deg: float = 45.0      # the swing it must allow (door)
    retreat_m: float = 0.06
    min_retreat_m: float = 0.04               # ... or at least this (the trees' shorter let-go)
    max_postures: int = 16                    # the cheapest this many are looked ahead from


def part_grasp_candidates(part: PartEstimate, p: PartGraspParams) -> list[tuple[np.ndarray,
                                                                             np.ndarray]]:
    """(grasp pose 4x4, approach) candidates on the part's handle where it stands now."""
    hc, d, n = part.handle_now()
    a0 = -unit(n)
    if part.handle_kind == "bar":
        closings = [unit(np.cross(n, d))]
        shifts = [s for s in p.shifts_m if abs(s) < 0.5 * part.handle_length - 0.01] or [0.0]
        tilt_axes = [unit(d)]
    else:                  # a ball: any approach within the tilts, fingers either way
        _, _, u = part.face_now()
        closings = [unit(np.cross(n, u)), unit(u)]
        shifts, tilt_axes = [0.0], [unit(u), unit(np.cross(n, u))]
    out = []
    for tilt_axis, tilt in ((ax, t) for ax in tilt_axes for t in p.tilts_deg
                            if t != 0.0 or ax is tilt_axes[0]):
        R = rotation_about(tilt_axis, np.radians(tilt))
        a = R @ a0
        for shift in shifts:
            point = hc + unit(d) * shift
            for y0 in closings:
                for y in (R @ y0, -(R @ y0)):
                    T = np.eye(4)
                    T[:3, :3] = np.column_stack([np.cross(y, a), y, a])
                    T[:3, 3] = point
                    out.append((T, a))
    return out


def task_ends(part: PartEstimate, p: PartGraspParams) -> list[list[float]]:
    """The openings a grasp must be able to move the part to, in order of preference.
    Closed: opened by the look-ahead.  Open already (a task that closes it, or an attempt
    that left it half open): back to closed and a little further open -- or, failing that,
    back to closed alone (a task that opens it further then finds its own motion refused by
    its check, before the arm moves; a drawer far out brings its handle so near the arm that
    pulling it further meets the pedestal or a joint limit, close-drawer seeds 150 and 155)."""
    look = goal_q(part, p.lookahead_prismatic_m, p.lookahead_revolute_deg)
    if part.q < 0.2 * look:
        return [[part.q + look]]
    return [[0.0, part.q + 0.3 * look], [0.0]]


def part_task_failure(motion: Any, q_grasp: np.ndarray, part: PartEstimate,
                      p: PartGraspParams, ends: list[float]) -> str | None:
    """From this grasp, can the arm move the part to each of ``ends`` and back off?  None if
    so, else why not."""
    scene = motion.scene
    try:
        with CarriedObstacles(scene, MOVING, keep=False) as rest:
            for q_to in ends:   # the part stays moved for the retreat's checks, then goes back
                path, _ = joint_path(motion, q_grasp, part, part.q, q_to, keep_moved=True)
                retreat_failure(motion, path[-1], (p.retreat_m, p.min_retreat_m))
                for name, pose in rest.items():
                    scene.move(name, pose)
    except MotionError as err:
        return str(err)
    return None


def part_handle_grasp(ctx: SkillContext, world: WorldView, part: PartEstimate) -> SkillResult:
    """A grasp on the part's handle from which the part can be moved along its joint."""
    p = params_for(PartGraspParams, ctx, "isGraspPossible.part")
    motion = motion_service(ctx)
    q_now, _ = ctx.arm.joint_state()
    candidates = part_grasp_candidates(part, p)
    options = grasp_postures(motion, candidates, q_now, ctx.rng, p.pre_grasp_m, allowed=HELD)
    first = ""
    for ends in task_ends(part, p):
        for rank, (_, T, T_pre, q, q_pre, approach) in enumerate(options[:p.max_postures],
                                                                 start=1):
            failure = part_task_failure(motion, q, part, p, ends)
            first = first or (failure or "")
            if failure is None:
                grasp = Grasp("handle", ArmPose(T_pre, q_pre), ArmPose(T, q), approach,
                              width=2 * float(part.handle_radius))
                only = "; from it the part can be closed, not opened further" \
                    if ends == [0.0] else ""
                return SkillResult.success(f"grasp posture {rank} of {len(options)} "
                                           f"({len(candidates)} grasp poses){only}",
                                           grasp=grasp)
    return SkillResult.failure(
        f"no grasp on the {part.handle_kind} at {np.round(part.handle_now()[0], 3).tolist()} "
        f"lets the arm move the part along its {part.joint} joint: the cheapest "
        f"{min(len(options), p.max_postures)} of {len(options)} reachable postures of "
        f"{len(candidates)} grasp poses" + (f"; from the cheapest: {first}" if first else ""))


part_handle_grasp.tuning = {"isGraspPossible.part": PartGraspParams}  # type: ignore[attr-defined]
