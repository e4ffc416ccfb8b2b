"""Joint-space sampling-based planning with OMPL (RRTConnect) against the planning scene.

OMPL's own motion validation checks edges at a fixed resolution and can cut corners, so every
simplified path is re-checked densely here before it is accepted (see facts-measured.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from skills.motion.checker import CollisionChecker
from skills.motion.margin import Margin, margin_at

ou.setLogLevel(ou.LOG_ERROR)
CHECK_STEP_RAD = 0.0405   # rad: the most joint-space travel between two validity checks


@dataclass
class PlanResult:
    path: np.ndarray | None      # (K, dof) waypoints, start and goal included
    reason: str
    plan_ms: float
    simplify_ms: float
    checks: int


_seeded = False


def seed_ompl(seed: int) -> None:
    """OMPL's RNG seed only takes effect before the first planner exists: set it once, early."""
    global _seeded  # noqa: PLW0603 - OMPL's RNG is process-global; we only remember we set it
    if not _seeded:
        ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)
        _seeded = True


def plan_joint_path(scene: CollisionChecker, start: np.ndarray, goal: np.ndarray,
                    lower: np.ndarray, upper: np.ndarray, *, allowed: frozenset[str] = frozenset(),
                    budget_s: float = 2.0, attempts: int = 3,
                    margin: Margin = 0.0, exact_margin: bool = False) -> PlanResult:
    """Plan a joint path from ``start`` to ``goal`` within ``budget_s`` seconds that keeps
    ``margin`` metres (or a field of it, see ``skills.motion.margin``) from every obstacle
    (the allowed ones excepted; all of it with ``exact_margin``, see
    ``PlanningScene.collisions``)."""
    em = exact_margin
    checks0 = scene.checks
    for name, q in (("start", start), ("goal", goal)):
        hits = scene.collisions(q, allowed, margin_at(margin, q), em)
        if hits:
            return PlanResult(None, f"{name} configuration is in collision: {hits[0]}", 0, 0, 0)
    if scene.first_collision_on_path(np.array([start, goal]), allowed, margin=margin,
                                    exact_margin=em) is None:
        return PlanResult(np.array([start, goal]), "direct", 0.0, 0.0, scene.checks - checks0)
    n = len(start)
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    def valid(s: ob.State) -> bool:
        q = np.array([s[i] for i in range(n)])
        return scene.is_free(q, allowed, margin_at(margin, q), em)

    setup.setStateValidityChecker(valid)
    # a fraction of the space extent (13.4 rad for the Panda): 0.003 checks every ~0.04 rad;
    # coarser lets simplified paths cut corners (facts-measured.md), finer costs seconds.  A
    # larger space (the JACO2's +-2 pi joints) keeps the same ~0.04 rad between checks.
    extent = float(np.linalg.norm(np.asarray(upper, float) - np.asarray(lower, float)))
    setup.getSpaceInformation().setStateValidityCheckingResolution(
        min(0.003, CHECK_STEP_RAD / max(extent, 1e-9)))
    s0, s1 = space.allocState(), space.allocState()
    for i in range(n):
        s0[i], s1[i] = float(start[i]), float(goal[i])
    setup.setStartAndGoalStates(s0, s1)
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    deadline = time.perf_counter() + budget_s
    plan_ms = simplify_ms = 0.0
    reason = "no path found"
    for _ in range(attempts):
        remaining = deadline - time.perf_counter()
        if remaining <= 0.01:
            reason = f"planning budget of {budget_s:.1f} s exhausted"
            break
        setup.clear()
        t0 = time.perf_counter()
        solved = setup.solve(remaining)
        plan_ms += (time.perf_counter() - t0) * 1e3
        if not setup.haveExactSolutionPath():
            reason = f"OMPL RRTConnect found no exact solution in {remaining:.2f} s ({solved})"
            continue
        t0 = time.perf_counter()
        setup.simplifySolution()   # untimed: the result must not depend on the CPU's speed
        simplify_ms += (time.perf_counter() - t0) * 1e3
        sol = setup.getSolutionPath()
        path = np.array([[sol.getState(k)[i] for i in range(n)]
                         for k in range(sol.getStateCount())])
        bad = scene.first_collision_on_path(path, allowed, margin=margin, exact_margin=em)
        if bad is None:
            return PlanResult(path, "ok", plan_ms, simplify_ms, scene.checks - checks0)
        reason = f"simplified path cuts an obstacle at segment {bad[0]}: {bad[1]}"
    return PlanResult(None, reason, plan_ms, simplify_ms, scene.checks - checks0)
