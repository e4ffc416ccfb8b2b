"""Constrained motion: a TCP goal reached with path constraints held all along (a spoon kept
level from the bowl to the mouth), by trajectory optimisation from a seed path.

The first seed is OMPL's (to an IK solution of the goal), which ignores the constraints; the
optimiser imposes them on every waypoint and the goal pose (with its free axis).  On a 6-DoF arm
the constraint manifold is thin (a level spoon leaves the JACO2 four of its six joints), and an
unconstrained seed can tilt so far that the optimiser stalls on it (feeding_jaco seed 200:
"inequality 0.86" after 12 iterations).  The second seed then satisfies the constraint already:
the straight TCP line from start to goal (orientation slerped, which keeps a level tool level:
both ends differ by a turn about the vertical), followed by IK.  The dense, time-parameterised
result is checked against the tolerance, which is hard.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from skills.motion.cartesian import follow_poses
from skills.motion.constraints import Constraints
from skills.motion.optimizer import OptResult, PoseTarget, Problem
from skills.motion.planner import plan_joint_path
from skills.motion.scene import Collision
from skills.motion.types import Trajectory

if TYPE_CHECKING:
    from skills.motion.service import MotionService


SEED_MAX_JUMP = 0.8   # rad: the straight-line seed's largest step of a joint between poses


def _no_check(q: np.ndarray) -> None:
    return None


def plan_constrained(motion: MotionService, start: np.ndarray, goal: np.ndarray,
                     constraints: Constraints, allowed: frozenset[str] = frozenset(),
                     ) -> tuple[Trajectory, dict]:
    """A trajectory from joint configuration ``start`` to TCP pose ``goal`` (4x4) inside
    ``constraints``; raises MotionError with the last seed's reason."""
    from skills.motion.service import FREE_MARGIN, MotionError, line_poses, waypoint_count

    t0 = time.perf_counter()
    q_goal = motion.solve_ik(goal, motion.ik_seeds(goal, start, np.random.default_rng(0)),
                             free_axis=constraints.goal_free_axis, allowed=allowed,
                             centre_turns=True)
    if q_goal is None:
        raise MotionError("constrained goal pose: no collision-free IK solution")
    res = plan_joint_path(motion.scene, start, q_goal, motion.kin.lower, motion.kin.upper,
                          allowed=allowed, budget_s=motion.budget_s, margin=FREE_MARGIN)
    seed = res.path if res.path is not None else np.array([start, q_goal])
    stats: dict = {"seed_ms": round((time.perf_counter() - t0) * 1e3, 1),
                   "seed_found": res.path is not None}
    t1 = time.perf_counter()
    failure = ""
    for name in ("ompl", "line"):
        if name == "line":   # the straight, constraint-keeping TCP line as the seed
            try:
                # a seed, not a motion: a wrist flip near a singularity or a graze is the
                # optimiser's to smooth and clear (its result is checked densely and timed)
                seed = follow_poses(motion.kin, _no_check, start,
                                    line_poses(motion.kin.fk(start), goal),
                                    kind="constrained seed", max_jump=SEED_MAX_JUMP)
            except MotionError as err:
                failure += f"; the straight line as a seed: {err}"
                break
        prob = Problem(np.asarray(start, float), max(20, waypoint_count(seed)),
                       poses=[PoseTarget(goal, free_axis=constraints.goal_free_axis)],
                       path=constraints.path_constraints(motion.kin, start, tighten=0.6),
                       allowed=allowed, safety=motion.clearance_target(start, seed[-1], allowed))
        opt, bad = _optimise(motion, prob, seed, allowed)
        stats.update(opt.stats())
        stats["seed"] = name
        if bad is None and opt.success:
            break
        failure += ("; from the straight line: " if failure else "") + (
            f"optimised path collides at segment {bad[0]}: {bad[1]}" if bad is not None
            else f"constrained optimisation failed: {opt.reason}")
    if bad is not None or not opt.success:
        raise MotionError(failure)
    stats["optimise_ms"] = round((time.perf_counter() - t1) * 1e3, 1)
    t2 = time.perf_counter()
    traj = motion.timed_checked(opt.q, allowed, kind="constrained")
    worst = constraints.worst_violation(motion.kin, traj.q, start)
    stats.update({"waypoints": len(opt.q), "duration_s": round(traj.duration, 2),
                  "parameterise_ms": round((time.perf_counter() - t2) * 1e3, 1),
                  "max_deviation_deg": round(float(np.degrees(worst)), 3)})
    if worst > constraints.tolerance:
        raise MotionError(f"the trajectory leaves the constraint by {np.degrees(worst):.2f}"
                          f" deg > {np.degrees(constraints.tolerance):.1f}")
    traj.stats.update(stats)
    traj.end_pose = motion.kin.fk(traj.q[-1])
    return traj, stats


def _optimise(motion: MotionService, prob: Problem, seed: np.ndarray,
              allowed: frozenset[str]) -> tuple[OptResult, tuple[int, Collision] | None]:
    """Optimise; a result that cuts a corner between waypoints is optimised again with twice
    as many (up to 60).  Returns the result and its first collision (None: free)."""
    bad: tuple[int, Collision] | None = None
    for _ in range(2):
        opt = motion.optimiser().optimise(prob, seed)
        bad = motion.scene.first_collision_on_path(opt.q, allowed) if opt.success else None
        if not opt.success or bad is None:
            break
        prob.n_waypoints = min(2 * prob.n_waypoints, 60)
        seed = opt.q
    return opt, bad
