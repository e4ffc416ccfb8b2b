"""Our motion stack and plain OMPL on a MotionBenchMaker problem, through the public API.

``ours``: ``MotionService.plan_free`` (OMPL RRTConnect seed with a 1 cm margin -> trajectory
optimiser -> toppra, every sample re-checked).  ``ompl``: ``plan_joint_path`` (RRTConnect +
simplify, dense re-check, no margin) + toppra at the same speed.  Both plan in a
``PlanningScene`` built from the problem's primitives; the same scene measures validity and the
executed clearance of every planner's timed path.
"""

from __future__ import annotations

import time
from typing import Protocol

import numpy as np
import pybullet as p

from adl_exec.geometry import Pose
from benchmarks.mbm_problems import MbmProblem, Primitive
from skills.motion.coal_scene import CoalScene
from skills.motion.kinematics import PandaKinematics
from skills.motion.planner import plan_joint_path
from skills.motion.scene import PlanningScene
from skills.motion.service import ACC_SCALE, FREE_SPEED, MotionService
from skills.motion.timing import parameterise

ORIGIN = Pose(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))
DT = 1.0 / 240.0          # s: the simulation's physics step (trajectories sample every 10 ms)
CLEARANCE_CAP = 0.3       # m: distances beyond this are reported as this


class Planner(Protocol):
    name: str

    def set_scene(self, primitives: list[Primitive]) -> None: ...

    def plan(self, q_start: np.ndarray, q_goal: np.ndarray) -> dict: ...


def our_kinematics() -> PandaKinematics:
    """The Panda model we plan with, base at the origin (the problems' base frame)."""
    return PandaKinematics(ORIGIN)


def fill_scene(scene: PlanningScene | CoalScene, primitives: list[Primitive]) -> None:
    """Replace the obstacles of ``scene`` with the problem's primitives."""
    for name in list(scene.obstacles):
        scene.remove(name)
    for prim in primitives:
        pose = Pose(np.asarray(prim.position, float), np.asarray(prim.quat_xyzw, float))
        if prim.kind == "box":
            scene.add_box(prim.name, pose, np.asarray(prim.dims, float) / 2.0)
        elif prim.kind == "cylinder":
            scene.add_cylinder(prim.name, pose, radius=prim.dims[1], length=prim.dims[0])
        else:
            scene.add_sphere(prim.name, pose.position, prim.dims[0])


def link_name(scene: PlanningScene, link: int) -> str:
    if link < 0:
        return "the held object"
    return p.getJointInfo(scene.robot, link, physicsClientId=scene.client)[12].decode()


def invalid_reason(scene: PlanningScene, kin: PandaKinematics, problem: MbmProblem) -> str:
    """Why the problem is not valid for our Panda model ("" if it is): a start or goal outside
    the joint limits or in collision (self-collision included) in ``scene``."""
    for label, q in (("start", problem.q_start), ("goal", problem.q_goal)):
        below, above = q < kin.lower, q > kin.upper
        if below.any() or above.any():
            j = int(np.argmax(below | above))
            side, lim = ("below its lower", kin.lower[j]) if below[j] else \
                ("above its upper", kin.upper[j])
            return f"{label}: joint {j + 1} at {q[j]:.4f} rad, {side} limit {lim:.4f}"
        hits = scene.collisions(q)
        if hits:
            h = hits[0]
            other = h.other if h.other != "robot" else f"robot {link_name(scene, h.other_link)}"
            return (f"{label} in collision: {link_name(scene, h.link)} vs {other} "
                    f"({h.distance * 1000:.1f} mm)")
    return ""


def path_length(q: np.ndarray) -> float:
    """Joint-space length (rad) of a sampled path."""
    return float(np.sum(np.linalg.norm(np.diff(q, axis=0), axis=1))) if len(q) > 1 else 0.0


def clearance(scene: PlanningScene, q: np.ndarray) -> float:
    """Smallest signed distance (m) between the robot and an obstacle over every sample of a
    timed path (negative: penetration), at most ``CLEARANCE_CAP``."""
    best = CLEARANCE_CAP
    for qk in q:
        for _, sd, _, _ in scene.closest(qk, frozenset(), CLEARANCE_CAP):
            best = min(best, sd)
    return float(best)


class OursPlanner:
    """``MotionService.plan_free``: OMPL seed -> optimiser -> toppra.  With a ``checker``
    (a CoalScene) the seed planner checks with it; optimiser and re-checks use ``scene``."""

    name = "ours"

    def __init__(self, scene: PlanningScene, kin: PandaKinematics, budget_s: float,
                 checker: CoalScene | None = None) -> None:
        self.scene, self.kin, self.budget_s, self.checker = scene, kin, budget_s, checker

    def set_scene(self, primitives: list[Primitive]) -> None:
        fill_scene(self.scene, primitives)
        if self.checker is not None:
            fill_scene(self.checker, primitives)

    def plan(self, q_start: np.ndarray, q_goal: np.ndarray) -> dict:
        motion = MotionService(self.kin, self.scene, DT, budget_s=self.budget_s,
                               checker=self.checker)
        t0 = time.perf_counter()
        traj, st = motion.plan_free(q_start, q_goal)
        total = (time.perf_counter() - t0) * 1e3
        return {"ok": True, "reason": "", "seed_ms": float(st.get("seed_ms", 0.0)),
                "total_ms": total, "q": traj.q, "optimised": st.get("optimised"),
                "margin_m": st.get("margin_m"), "waypoints": st.get("waypoints"),
                "collision_checks": st.get("collision_checks")}


class OmplPlanner:
    """Plain OMPL RRTConnect + simplify (``plan_joint_path``, no margin) + toppra, checked
    with ``checker`` (a CoalScene) if given, else with ``scene``."""

    name = "ompl"

    def __init__(self, scene: PlanningScene, kin: PandaKinematics, budget_s: float,
                 checker: CoalScene | None = None) -> None:
        self.scene, self.kin, self.budget_s, self.checker = scene, kin, budget_s, checker

    def set_scene(self, primitives: list[Primitive]) -> None:
        fill_scene(self.scene, primitives)
        if self.checker is not None:
            fill_scene(self.checker, primitives)

    def plan(self, q_start: np.ndarray, q_goal: np.ndarray) -> dict:
        t0 = time.perf_counter()
        checker = self.scene if self.checker is None else self.checker
        res = plan_joint_path(checker, q_start, q_goal, self.kin.lower, self.kin.upper,
                              budget_s=self.budget_s)
        seed_ms = res.plan_ms + res.simplify_ms
        if res.path is None:
            return {"ok": False, "reason": f"ompl: {res.reason}", "seed_ms": seed_ms,
                    "total_ms": (time.perf_counter() - t0) * 1e3}
        traj = parameterise(res.path, self.kin.vel_limits * FREE_SPEED,
                            self.kin.acc_limits * ACC_SCALE, dt=DT)
        return {"ok": True, "reason": "", "seed_ms": seed_ms,
                "total_ms": (time.perf_counter() - t0) * 1e3, "q": traj.q,
                "waypoints": len(res.path), "collision_checks": res.checks}
