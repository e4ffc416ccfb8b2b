"""isBasePlacementPossible(obj, out base): where the wheelchair could stand to do the task.

The task's own feasibility decides: the grasp strategy registered for the object's type (the
one ``isGraspPossible`` uses; for a door handle it keeps a grasp only if the whole turn, pull,
return and retreat can be done from it) is run with the planning model's base moved to each
candidate pose.  Candidates are drawn (from the run's random generator) around where the base
stands, within the drive's search radius and yaw.  Dropped unchecked: those outside the drive's
region; those whose footprint (the wheelchair's boxes, the arm on it) comes closer than the
drive's clearance to the planning scene or to the door's swing; those from which the robot
itself (arm or wheelchair) would hide the object from the camera; those that put the object
beyond the arm's reach; and those that do not bring the arm's first joint nearer the object
than from here and than from every candidate found infeasible so far (the task is out of reach
there: reach is taken to fall with the distance).  The rest are checked nearest first (planar
distance plus turning).  The nearest feasible pose lies at the edge of the workspace, where a
grasp slips in the pull: the answer is ``approach_margin_m`` nearer the object than it, when
the task is feasible there too.  The planning model's base is put back where it was before the
skill returns.

When the task is already feasible from where the base stands, the check fails: the tree
repositions only when the task is out of reach, not when it failed for another reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any, ClassVar

import numpy as np

from adl_exec.interfaces import PlanarPose
from adl_exec.skill import Param, Skill, SkillContext, SkillResult, Status
from adl_exec.skillparams import params_for
from adl_exec.worldmodel import WorldView
from skills.base.planar import base_pose, footprint_hits, place_base, planar_of, sight_blocked
from skills.grasp_strategies import strategies, strategy_for
from skills.motion.service import MotionService, motion_service


@dataclass(frozen=True)
class BasePlacementParams:
    """isBasePlacementPossible's tuning (``skill_params: {isBasePlacementPossible: {...}}``)."""

    yaw_weight_m: float = 0.3      # m of driving one radian of turning costs
    max_checks: int = 12           # candidates checked with the task's feasibility, at most
    door_swing_deg: float = 45.0   # deg: the base keeps out of the door's way this far open
    reach_slack_m: float = 0.0     # m beyond the arm's measured reach a target is still tried
    min_gain_m: float = 0.05       # m nearer the target's point a candidate must bring the arm
    #   than from here, and than from every candidate found infeasible
    approach_margin_m: float = 0.08   # m further toward the target than the nearest feasible
    #   pose, when the task is feasible there too: a grasp at the edge of the workspace slips


@dataclass(frozen=True)
class Candidate:
    pose: PlanarPose
    cost: float                    # m: distance + yaw_weight * |turn|


@cache
def _reach(urdf: str, joints: tuple[str, ...], tool: str, lower: tuple[float, ...],
           upper: tuple[float, ...]) -> float:
    from skills.robots.measure import reach

    return reach(urdf, joints, tool, np.array(lower), np.array(upper))


def arm_reach(motion: MotionService) -> tuple[float, np.ndarray]:
    """The arm's reach (m, from its first joint) and that joint's origin in the base frame."""
    kin = motion.kin
    desc = kin.description
    r = _reach(kin.urdf, tuple(desc.arm_joints), desc.tool_frame, tuple(kin.lower.tolist()),
               tuple(kin.upper.tolist()))
    return r, np.asarray(kin.model.jointPlacements[1].translation, float).copy()


def target_point(obj: Any) -> np.ndarray | None:
    """A point of the object the hand must get to (world, m), if the estimate names one."""
    for attr in ("pivot", "grasp_point", "centre", "position", "point"):
        v = getattr(obj, attr, None)
        if v is not None and np.shape(v) == (3,):
            return np.asarray(v, float)
    return None


def sample_candidates(here: PlanarPose, rng: np.random.Generator, n: int, radius: float,
                      yaw: float, yaw_weight: float) -> list[Candidate]:
    """``n`` poses uniform in the disc of ``radius`` m about ``here`` and within ``yaw`` rad
    of its heading, cheapest first."""
    out = []
    for _ in range(n):
        r, a = radius * math.sqrt(float(rng.uniform())), float(rng.uniform(-math.pi, math.pi))
        dyaw = float(rng.uniform(-yaw, yaw)) if yaw > 0 else 0.0
        pose = PlanarPose(here.x + r * math.cos(a), here.y + r * math.sin(a), here.yaw + dyaw)
        out.append(Candidate(pose, r + yaw_weight * abs(dyaw)))
    return sorted(out, key=lambda c: c.cost)


def step_toward(pose: PlanarPose, T_world_base: np.ndarray, first_joint: np.ndarray,
                point: np.ndarray, margin: float) -> PlanarPose:
    """``pose`` moved ``margin`` m (heading kept) along the floor toward ``point``, seen from
    the arm's first joint (``first_joint`` in the base frame; the base standing at
    ``T_world_base``, which is ``pose``)."""
    joint = T_world_base[:3, :3] @ first_joint + T_world_base[:3, 3]
    d = np.asarray(point, float)[:2] - joint[:2]
    n = float(np.linalg.norm(d))
    if n < 1e-6:
        return pose
    return PlanarPose(pose.x + margin * d[0] / n, pose.y + margin * d[1] / n, pose.yaw)


def sight_points(obj: Any, point: np.ndarray) -> list[np.ndarray]:
    """Points of the object the camera must see: its target point, and along a lever's bar."""
    pts = [point]
    bar, length = getattr(obj, "bar_dir", None), getattr(obj, "length", None)
    if bar is not None and length is not None and np.shape(bar) == (3,):
        pts += [point + np.asarray(bar, float) * float(length) * s for s in (0.5, 0.9)]
    return pts


def _region_ok(pose: PlanarPose, region: Any) -> bool:
    if region is None:
        return True
    (x0, x1), (y0, y1) = region
    return x0 <= pose.x <= x1 and y0 <= pose.y <= y1


def task_feasible(ctx: SkillContext, world: WorldView, obj: Any) -> SkillResult:
    """The grasp strategy for ``obj`` from the planning model's base as it stands now."""
    strategy = strategy_for(obj)
    if strategy is None:
        return SkillResult.failure(
            f"no grasp strategy for a {type(obj).__name__} (strategies: "
            f"{', '.join(sorted(strategies())) or 'none'})")
    return strategy(ctx, world, obj)


class IsBasePlacementPossible(Skill):
    name = "isBasePlacementPossible"
    description = ("Search planar base poses near where the mobile base stands from which the "
                   "whole task on the object is kinematically feasible; the nearest one.")
    params = (Param("obj", "HandleEstimate|SpoonEstimate|PartEstimate", "in",
                    "the perceived object the task acts on"),
              Param("base", "BasePose", "out", "where the base should stand"))
    reads_optional = ("door", "bowl", "mouth", "table_z")   # what the strategies look at
    tuning: ClassVar[type] = BasePlacementParams

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        base = self.ctx.base
        if base is None:
            return SkillResult.failure("the robot's mount is fixed: no base to move (a "
                                       "wheelchair mount with a drive: section can)")
        obj = inputs["obj"]
        if strategy_for(obj) is None:
            return task_feasible(self.ctx, self.world, obj)
        motion = motion_service(self.ctx)
        home = planar_of(motion.kin.T_world_base)
        try:
            return self._search(obj, motion, base.pose())
        finally:
            place_base(motion, home)

    def _search(self, obj: Any, motion: MotionService, here: PlanarPose) -> SkillResult:
        spec = self.ctx.base.spec if self.ctx.base is not None else None
        assert spec is not None
        tuning = params_for(BasePlacementParams, self.ctx, self.name)
        place_base(motion, here)
        if task_feasible(self.ctx, self.world, obj).status is Status.SUCCESS:
            return SkillResult.failure(
                f"the task is feasible from where the base stands ({_fmt(here)}): "
                "nothing to reposition for")
        q, _ = self.ctx.arm.joint_state() if self.ctx.arm is not None else (None, None)
        q = motion.kin.mid if q is None else q
        door = self.world.get("door")
        reach, first_joint = arm_reach(motion)
        point = target_point(obj)
        cands = sample_candidates(here, self.ctx.rng, spec.samples, spec.search_radius,
                                  spec.search_yaw, tuning.yaw_weight_m)
        counts = {"outside the region": 0, "beyond the arm's reach": 0,
                  "not nearer the target": 0,
                  "too close to an obstacle or the door's swing": 0,
                  "the object hidden from the camera": 0, "checked": 0}
        d_here = None if point is None else self._target_distance(motion, point, first_joint)
        d_bound = math.inf if d_here is None else d_here   # nearest distance found infeasible
        tried: list[dict[str, Any]] = []
        for cand in cands:
            if not _region_ok(cand.pose, spec.region):
                counts["outside the region"] += 1
                continue
            place_base(motion, cand.pose)
            if point is not None and d_here is not None:
                d = self._target_distance(motion, point, first_joint)
                if d > reach + tuning.reach_slack_m:
                    counts["beyond the arm's reach"] += 1
                    continue
                if d > d_bound - tuning.min_gain_m:   # out of reach there: come nearer
                    counts["not nearer the target"] += 1
                    continue
            if footprint_hits(motion, q, spec.clearance, door, tuning.door_swing_deg):
                counts["too close to an obstacle or the door's swing"] += 1
                continue
            if self._hidden(motion, q, here, cand.pose, spec.carries_cameras, obj, point):
                counts["the object hidden from the camera"] += 1
                continue
            if counts["checked"] >= tuning.max_checks:
                break
            counts["checked"] += 1
            res = task_feasible(self.ctx, self.world, obj)
            tried.append({"pose": _fmt(cand.pose), "ok": res.status is Status.SUCCESS,
                          "reason": res.reason[:160]})
            if res.status is not Status.SUCCESS and point is not None:
                d_bound = min(d_bound, self._target_distance(motion, point, first_joint))
            if res.status is Status.SUCCESS:
                best, note = cand.pose, ""
                if point is not None and tuning.approach_margin_m > 0:
                    inner = step_toward(cand.pose, motion.kin.T_world_base, first_joint, point,
                                        tuning.approach_margin_m)
                    place_base(motion, inner)
                    why = ("outside the region" if not _region_ok(inner, spec.region) else
                           "too close to an obstacle" if footprint_hits(
                               motion, q, spec.clearance, door, tuning.door_swing_deg) else
                           "the object hidden from the camera" if self._hidden(
                               motion, q, here, inner, spec.carries_cameras, obj, point) else
                           "" if task_feasible(self.ctx, self.world, obj).status
                           is Status.SUCCESS else "the task infeasible")
                    if not why:
                        best = inner
                        note = f", then {tuning.approach_margin_m:g} m nearer the target"
                    else:
                        note = f", not {tuning.approach_margin_m:g} m nearer the target ({why})"
                turn = math.degrees(best.yaw - here.yaw)
                out = SkillResult.success(
                    f"base pose {_fmt(best)}: {here.distance(best):.3f} m and {turn:+.1f} deg "
                    f"from {_fmt(here)}; the nearest feasible is candidate {counts['checked']} "
                    f"checked of {len(cands)} sampled ({res.reason}){note}", base=best)
                out.info = {"counts": counts, "distance_m": round(here.distance(best), 4),
                            "tried": tried}
                return out
        summary = ", ".join(f"{v} {k}" for k, v in counts.items())
        return SkillResult.failure(
            f"no base pose within {spec.search_radius:g} m and "
            f"{math.degrees(spec.search_yaw):g} deg of {_fmt(here)} lets the arm do the task: "
            f"{len(cands)} sampled ({summary}; at most {tuning.max_checks} checked), none "
            "feasible", counts=counts, tried=tried)

    def _hidden(self, motion: MotionService, q: np.ndarray, here: PlanarPose,
                pose: PlanarPose, carried: bool, obj: Any, point: np.ndarray | None) -> bool:
        """With the planning model's base at ``pose``: would the robot hide the object from
        the camera (riding on the base when ``carried``), so perception fails after the drive?"""
        camera = self.ctx.camera
        if camera is None or point is None:
            return False
        eye = np.asarray(camera.current_view().position, float)
        if carried:   # the camera keeps its pose relative to the base
            T_here = base_pose(here, float(motion.kin.T_world_base[2, 3])).matrix()
            eye_base = np.linalg.inv(T_here) @ np.append(eye, 1.0)
            eye = (motion.kin.T_world_base @ eye_base)[:3]
        return sight_blocked(motion, q, eye, sight_points(obj, point)) is not None

    @staticmethod
    def _target_distance(motion: MotionService, point: np.ndarray,
                         first_joint: np.ndarray) -> float:
        """From the arm's first joint, where the planning model's base stands, to ``point``."""
        T = motion.kin.T_world_base
        return float(np.linalg.norm(point - (T[:3, :3] @ first_joint + T[:3, 3])))


def _fmt(pose: PlanarPose) -> str:
    return f"x {pose.x:.3f} m, y {pose.y:.3f} m, yaw {math.degrees(pose.yaw):.1f} deg"
