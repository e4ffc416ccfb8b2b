"""The robot-side motion service: kinematics + planning scene + planner + time parameterisation.

One instance per run (``SkillContext.motion``), so every motion skill plans against the same
perceived scene.  Cartesian moves (approach, turn about an axis, pull along an arc,
retreat) are turned into joint paths by IK along densely sampled TCP poses and are collision
checked with the contacts they are allowed to make.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from adl_exec.geometry import Pose, angle_between_rotations, rotate_pose_about_line
from adl_exec.skill import SkillContext
from skills.motion.cartesian import follow_poses
from skills.motion.coal_scene import CoalScene
from skills.motion.coal_sync import mirror
from skills.motion.constraints import Constraints
from skills.motion.contact_marks import forget_stale_marks
from skills.motion.errors import JointLimitReached, MotionError, OutOfReach
from skills.motion.kinematics import RobotKinematics
from skills.motion.margin import EscapeMargin, Margin, margin_at, shrink
from skills.motion.optimizer import Problem, TrajectoryOptimiser
from skills.motion.planner import plan_joint_path, seed_ompl
from skills.motion.scene import PlanningScene
from skills.motion.timing import parameterise
from skills.motion.types import Trajectory

FREE_SPEED = 0.45        # fraction of the joint velocity limits for free motion near people
CARTESIAN_SPEED = 0.12   # fraction for motions in contact (approach, turn, pull, retreat)
ACC_SCALE = 0.25
AFTER_CONTACT_SPEED = 0.4  # share of FREE_SPEED while a contact mark is in the scene
FREE_MARGIN = 0.01       # m: free motions keep this far from everything they may not touch
SPLINE_SLACK = 0.003     # m: how far the timed spline may cut into the margin its polyline kept
# the free-motion seed planner's collision checker in the tasks (motion_service): "coal"
# (skills/motion/coal_scene.py, a mirror of the planning scene, 3-5x cheaper per check) or
# "pybullet" (the planning scene itself).  Door seed 100 succeeds with either (19.15 s).  The
# tasks stay on "pybullet" until their sweeps are re-run with coal (both check held parts
# against obstacles now; every sweep here was measured with "pybullet")
FREE_SEED_CHECKER = "pybullet"


@dataclass
class MotionService:
    kin: RobotKinematics
    scene: PlanningScene
    dt: float
    budget_s: float = 2.0
    # contact marks in the scene: obstacle name -> sim time (s) it is forgotten at
    contact_marks: dict[str, float] = field(default_factory=dict)
    contact_mark_count: int = 0
    # the free-motion seed planner's checker, mirrored from the planning scene before each
    # plan; None: the planning scene.  The optimiser and every re-check use the planning scene.
    checker: CoalScene | None = None
    _optimiser: TrajectoryOptimiser | None = None

    def close(self) -> None:
        self.scene.close()

    # --- free motion ------------------------------------------------------------------------
    def plan_free(self, start: np.ndarray, goal: np.ndarray,
                  allowed: frozenset[str] = frozenset(),
                  optimise: bool = True) -> tuple[Trajectory, dict]:
        """OMPL seed -> trajectory optimisation (smoothing, clearance) -> toppra.

        An unconstrained seed is already feasible, so if the optimiser fails or its result does
        not pass the dense collision re-check, the seed path is kept (and the stats say so).
        """
        ends = tuple(np.asarray(q, float) for q in (start, goal)
                     if not self.scene.is_free(q, allowed, FREE_MARGIN, True))
        # an end inside the margin (the hand just let go of something): keep the margin
        # everywhere but near that end; only if no path keeps it (an end inside it, or a
        # narrow passage: JACO2 door seed 115's way home), plan without it
        margin: Margin = EscapeMargin(FREE_MARGIN, ends) if ends else FREE_MARGIN
        seeder = self.scene if self.checker is None else mirror(self.checker, self.scene)
        res = plan_joint_path(seeder, start, goal, self.kin.lower, self.kin.upper,
                              allowed=allowed, budget_s=self.budget_s, margin=margin,
                              exact_margin=True)
        if res.path is None:
            margin = 0.0
            res = plan_joint_path(seeder, start, goal, self.kin.lower, self.kin.upper,
                                  allowed=allowed, budget_s=self.budget_s, margin=margin,
                                  exact_margin=True)
        if res.path is None:
            raise MotionError(f"no collision-free path: {res.reason}")
        stats: dict = {"seed_waypoints": len(res.path), "margin_m": FREE_MARGIN if margin else 0.0,
                       "margin_escapes_ends": len(ends) if margin else 0,
                       "seed_ms": round(res.plan_ms + res.simplify_ms, 1),
                       "collision_checks": res.checks}
        path = res.path
        if optimise and len(res.path) > 2:
            t0 = time.perf_counter()
            prob = Problem(np.asarray(start, float), waypoint_count(res.path), q_goal=goal,
                           allowed=allowed, safety=self.clearance_target(start, goal, allowed))
            opt = self.optimiser().optimise(prob, res.path)
            stats.update(opt.stats())
            if opt.success and self.scene.first_collision_on_path(
                    opt.q, allowed, margin=margin, exact_margin=True) is None:
                path = opt.q
                stats["optimised"] = True
            else:
                stats["optimised"] = False
                stats["optimiser_note"] = opt.reason if not opt.success else \
                    "optimised path comes closer than the margin; kept the seed"
            stats["optimise_ms"] = round((time.perf_counter() - t0) * 1e3, 1)
        t1 = time.perf_counter()
        traj = self.timed_checked(path, allowed, kind="free",
                                clearance=shrink(margin, SPLINE_SLACK))
        t2 = time.perf_counter()
        stats.update({"waypoints": len(path), "parameterise_ms": round((t2 - t1) * 1e3, 1),
                      "validate_ms": round((time.perf_counter() - t2) * 1e3, 1),
                      "duration_s": round(traj.duration, 2)})
        traj.stats.update(stats)
        traj.end_pose = self.kin.fk(traj.q[-1])
        return traj, stats

    def plan_constrained(self, start: np.ndarray, goal: np.ndarray, constraints: Constraints,
                         allowed: frozenset[str] = frozenset()) -> tuple[Trajectory, dict]:
        """A motion to the TCP pose ``goal`` (4x4) that keeps the path constraints all along
        (skills/motion/constrained.py)."""
        from skills.motion.constrained import plan_constrained
        return plan_constrained(self, start, goal, constraints, allowed)

    def clearance_target(self, start: np.ndarray, goal: np.ndarray,
                         allowed: frozenset[str]) -> float:
        """The optimiser's clearance target: 2 cm, or less where the ends themselves are closer
        (a hinge the goal itself violates would fight the goal constraint)."""
        ends = [sd for q in (start, goal) for _, sd, _, _ in self.scene.closest(q, allowed, 0.03)]
        return float(np.clip(min(ends, default=0.02) - 0.002, 0.003, 0.02))

    def optimiser(self) -> TrajectoryOptimiser:
        if self._optimiser is None:
            self._optimiser = TrajectoryOptimiser(self.kin, self.scene)
        return self._optimiser

    def timed_checked(self, path: np.ndarray, allowed: frozenset[str], kind: str,
                    clearance: Margin = 0.0) -> Trajectory:
        """toppra at the free-motion speed; the spline must keep ``clearance`` (m) too.  If it
        cuts a corner of the checked polyline, the path is densified so the spline hugs it.

        A free path is planned ``FREE_MARGIN`` clear of the perceived scene because perception
        is a few mm off; a spline that cuts that margin away again (down to 3 mm, measured)
        puts the arm on the real object, so the spline keeps all but ``SPLINE_SLACK``."""
        # right after an unexpected contact (a live mark), move slower: a second touch of
        # whatever is there builds a force in proportion to the speed it is met at
        speed = FREE_SPEED * (AFTER_CONTACT_SPEED if self.contact_marks else 1.0)
        steps = (0.05, 0.01, 0.004)
        for max_step in steps:
            traj = parameterise(path, self.kin.vel_limits * speed,
                                self.kin.acc_limits * ACC_SCALE, dt=self.dt, kind=kind,
                                allowed=allowed, max_step=max_step)
            try:
                self._check_samples(traj, allowed, clearance)
                return traj
            except MotionError:
                if max_step == steps[-1]:
                    raise
        raise AssertionError("unreachable")

    def _check_samples(self, traj: Trajectory, allowed: frozenset[str],
                       clearance: Margin = 0.0) -> None:
        """The splined trajectory must stay collision free too (``clearance`` m from what it
        may not touch): every sample (10 ms apart, a few mm of TCP motion) is checked."""
        for k in range(len(traj.q)):
            m = margin_at(clearance, traj.q[k])
            hits = self.scene.collisions(traj.q[k], allowed, m, m > 0.0)
            if hits:
                raise MotionError(f"time-parameterised path collides at t={traj.t[k]:.2f} s: "
                                  f"{hits[0]}")

    # --- IK ---------------------------------------------------------------------------------
    def ik_seeds(self, target: np.ndarray, q_now: np.ndarray, rng: np.random.Generator,
                 n_random: int = 4) -> list[np.ndarray]:
        """Seeds for IK: the current configuration first, then postures facing the target."""
        rel = self.kin.base_inv @ target
        yaw = float(np.arctan2(rel[1, 3], rel[0, 3]))
        seeds = [np.asarray(q_now, float), *self.kin.facing_seeds(yaw)]
        seeds += [rng.uniform(self.kin.lower, self.kin.upper) for _ in range(n_random)]
        return seeds

    def ik_solutions(self, target: np.ndarray, seeds: list[np.ndarray], *,
                     allowed: frozenset[str] = frozenset(), margin: float = 0.0,
                     max_solutions: int = 3, free_axis: np.ndarray | None = None,
                     centre_turns: bool = False, fallback: bool = True) -> list[np.ndarray]:
        """Distinct collision-free IK solutions, best first: near the first seed (the current
        posture) and well inside the joint ranges.  ``centre_turns``: multi-turn joints always
        at the turn nearest their range's centre (a turn of freedom either way for a long
        constrained motion that follows, e.g. the level spoon transport); otherwise the
        cheaper of the IK's turn and the centred one.  ``fallback``: the bounded least-squares
        IK from the current posture when the plain one fails there (~8x its cost; a search
        over many candidate poses can do without it)."""
        found: list[tuple[float, np.ndarray]] = []
        for k, seed in enumerate(seeds):
            # the least-squares fallback only from the current posture: other seeds are many
            res = self.kin.ik(target, seed, free_axis=free_axis, fallback=fallback and k == 0)
            if not res.success:
                continue
            # a multi-turn joint's solution, and the same pose with it turned to its range's
            # centre: the cheaper of the two (near the current posture, clear of the limits)
            centred = self.kin.centred_turns(res.q)
            options = [(self._ik_cost(q, seeds[0]), q) for q in
                       ([centred] if centre_turns else _distinct(res.q, centred))
                       if self.kin.within_limits(q, 0.02)]
            if not options:
                continue
            cost, q_sol = min(options, key=lambda cq: cq[0])
            if any(np.max(np.abs(q_sol - q)) < 0.1 for _, q in found):
                continue
            if not self.scene.is_free(q_sol, allowed, margin):
                continue
            found.append((cost, q_sol))
            if len(found) >= max_solutions:
                break
        return [q for _, q in sorted(found, key=lambda cq: cq[0])]

    def _ik_cost(self, q: np.ndarray, q_ref: np.ndarray) -> float:
        """Distance (rad) from the reference posture plus a penalty within 0.5 rad of a limit."""
        return float(np.linalg.norm(q - q_ref)) + 4.0 * float(
            np.sum(np.clip(0.5 - self.kin.limit_margin(q), 0, None)))

    def solve_ik(self, target: np.ndarray, seeds: list[np.ndarray], *,
                 allowed: frozenset[str] = frozenset(), margin: float = 0.0,
                 free_axis: np.ndarray | None = None,
                 centre_turns: bool = False) -> np.ndarray | None:
        """The best collision-free IK solution, or None."""
        sols = self.ik_solutions(target, seeds, allowed=allowed, margin=margin, max_solutions=1,
                                 free_axis=free_axis, centre_turns=centre_turns)
        return sols[0] if sols else None

    # --- Cartesian motion -------------------------------------------------------------------
    def cartesian_path(self, q0: np.ndarray, poses: list[np.ndarray], *, kind: str,
                       allowed: frozenset[str],
                       before_check: Callable[[int], None] | None = None,
                       avoid_limits: bool = False) -> np.ndarray:
        """Joint path following TCP poses by IK seeded along the way; collision checked.

        With ``avoid_limits``, a path that meets a joint limit or loses reach is followed
        again using the arm's self-motion to keep its joints from their limits
        (skills/motion/cartesian.py); the error of the attempt that got further is raised."""
        def hit(q: np.ndarray) -> object:
            hits = self.scene.collisions(q, allowed)
            return hits[0] if hits else None

        try:
            return follow_poses(self.kin, hit, q0, poses, kind=kind, before_check=before_check)
        except (OutOfReach, JointLimitReached) as plain:
            if not avoid_limits:
                raise
            try:
                return follow_poses(self.kin, hit, q0, poses, kind=kind,
                                    before_check=before_check, self_motion=True)
            except MotionError as err:
                further = getattr(err, "pose", 0) > plain.pose
                raise (err if further else plain) from None

    def timed(self, path: np.ndarray, *, kind: str, allowed: frozenset[str],
              end_pose: np.ndarray | None = None, speed: float = CARTESIAN_SPEED) -> Trajectory:
        """toppra on a Cartesian joint path, at the slow speed used in contact."""
        traj = parameterise(path, self.kin.vel_limits * speed,
                            self.kin.acc_limits * ACC_SCALE * 0.5, dt=self.dt, kind=kind,
                            allowed=allowed, max_step=0.02)
        traj.end_pose = self.kin.fk(path[-1]) if end_pose is None else end_pose
        traj.stats["waypoints"] = len(path)
        return traj

    def cartesian(self, q0: np.ndarray, poses: list[np.ndarray], *, kind: str,
                  allowed: frozenset[str], before_check: Callable[[int], None] | None = None,
                  speed: float = CARTESIAN_SPEED, avoid_limits: bool = False) -> Trajectory:
        path = self.cartesian_path(q0, poses, kind=kind, allowed=allowed,
                                   before_check=before_check, avoid_limits=avoid_limits)
        return self.timed(path, kind=kind, allowed=allowed, end_pose=poses[-1], speed=speed)

    def straight_line(self, q0: np.ndarray, T_goal: np.ndarray, *, kind: str,
                      allowed: frozenset[str]) -> Trajectory:
        return self.cartesian(q0, line_poses(self.kin.fk(q0), T_goal), kind=kind,
                              allowed=allowed)

    def arc(self, q0: np.ndarray, point: np.ndarray, axis: np.ndarray, angle: float, *,
            kind: str, allowed: frozenset[str],
            before_check: Callable[[int], None] | None = None,
            avoid_limits: bool = False) -> Trajectory:
        """Rotate the TCP about the line through ``point`` along ``axis`` by ``angle`` rad."""
        poses = arc_poses(self.kin.fk(q0), point, axis, angle)
        return self.cartesian(q0, poses, kind=kind, allowed=allowed, before_check=before_check,
                              avoid_limits=avoid_limits)


def _distinct(q: np.ndarray, other: np.ndarray) -> list[np.ndarray]:
    return [q] if np.allclose(q, other) else [q, other]


def grasp_postures(motion: MotionService, candidates: list[tuple[np.ndarray, np.ndarray]],
                   q_now: np.ndarray, rng: np.random.Generator, pre_distance: float, *,
                   allowed: frozenset[str] = frozenset(), max_solutions: int = 3,
                   width: float | None = None, centre_turns: bool = False,
                   fallback: bool = True, n_random: int = 4,
                   ) -> list[tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                   np.ndarray]]:
    """Every reachable posture for the (grasp pose, approach) ``candidates`` with a reachable
    pre-grasp ``pre_distance`` back along the approach, cheapest first: close to the current
    posture and clear of the joint limits.  Rows: (cost, T, T_pre, q, q_pre, approach), T the
    tool pose.  An object ``width`` m thick that the gripper holds beyond its tool frame (the
    JACO2's fingertip pinch, GripperDescription.hold_depth) puts the tool that much back along
    the approach from the candidate pose.  ``fallback``: as ``MotionService.ik_solutions``;
    ``n_random``: random IK seeds per candidate beside the current and facing postures."""
    desc = getattr(motion.kin, "description", None)
    depth = desc.gripper.hold_depth(width) if desc is not None else 0.0
    options = []
    for T_obj, approach in candidates:
        T = T_obj.copy()
        T[:3, 3] -= np.asarray(approach, float) * depth
        T_pre = T.copy()
        T_pre[:3, 3] -= approach * pre_distance
        for q in motion.ik_solutions(T, motion.ik_seeds(T, q_now, rng, n_random),
                                     allowed=allowed,
                                     max_solutions=max_solutions, centre_turns=centre_turns,
                                     fallback=fallback):
            q_pre = motion.solve_ik(T_pre, [q], margin=0.01)
            if q_pre is None or np.max(np.abs(q_pre - q)) > 1.0:
                continue
            cost = float(np.linalg.norm(q - q_now)) + 4.0 * float(
                np.sum(np.clip(0.5 - motion.kin.limit_margin(q), 0, None)))
            options.append((cost, T, T_pre, q, q_pre, approach))
    options.sort(key=lambda o: o[0])
    return options


def waypoint_count(path: np.ndarray, step: float = 0.2) -> int:
    """Waypoints for the optimiser: enough that no joint moves more than ``step`` rad between
    two of them (the optimiser's per-segment limit is 0.3 rad), 12 to 40."""
    longest = float(np.max(np.sum(np.abs(np.diff(path, axis=0)), axis=0)))
    return int(np.clip(np.ceil(longest / step) + 1, 12, 40))


def line_poses(T0: np.ndarray, T1: np.ndarray, step: float = 0.005) -> list[np.ndarray]:
    """TCP poses every ``step`` metres along a straight line, orientation slerped."""
    n = max(2, int(np.ceil(np.linalg.norm(T1[:3, 3] - T0[:3, 3]) / step)))
    slerp = Slerp([0, 1], Rotation.from_matrix([T0[:3, :3], T1[:3, :3]]))
    poses = []
    for k in range(1, n + 1):
        a = k / n
        T = np.eye(4)
        T[:3, :3] = slerp(a).as_matrix()
        T[:3, 3] = (1 - a) * T0[:3, 3] + a * T1[:3, 3]
        poses.append(T)
    return poses


def arc_poses(T0: np.ndarray, point: np.ndarray, axis: np.ndarray, angle: float,
              step_deg: float = 1.0) -> list[np.ndarray]:
    """TCP poses every ``step_deg`` along a rotation about the line (``point``, ``axis``)."""
    start = Pose.from_matrix(T0)
    n = max(2, int(np.ceil(abs(np.degrees(angle)) / step_deg)))
    return [rotate_pose_about_line(start, point, axis, angle * k / n).matrix()
            for k in range(1, n + 1)]


def rotation_error_deg(Ta: np.ndarray, Tb: np.ndarray) -> float:
    return float(np.degrees(angle_between_rotations(Ta[:3, :3], Tb[:3, :3])))


def motion_service(ctx: SkillContext) -> MotionService:
    """The robot's motion service (in the skill context), created on first use from the robot
    model: the planning scene starts with the robot's own mounting and the floor, which are
    known, not perceived.  OMPL is seeded from the run's seed.  Each use first forgets the
    contact marks whose time is over (skills/motion/contact_marks.py)."""
    if ctx.motion is None:
        if ctx.model is None or ctx.clock is None:
            raise MotionError("the skill context has no robot model or clock to plan with")
        seed_ompl(ctx.seed)
        model = ctx.model
        scene = PlanningScene(Pose.from_matrix(model.T_world_base),
                              description=getattr(model, "description", None))
        for box in model.mount:
            scene.add_box(box.name, Pose.from_matrix(box.T_world_box),
                          np.asarray(box.half_extents, float) - np.array([0, 0, 0.004]))
        scene.add_box("floor", Pose(np.array([0, 0, -0.05]), np.array([0, 0, 0, 1.0])),
                      np.array([3.0, 3.0, 0.05]))
        checker = CoalScene(scene.base, scene.description) \
            if FREE_SEED_CHECKER == "coal" else None
        ctx.motion = MotionService(model, scene, ctx.clock.dt, checker=checker)
    forget_stale_marks(ctx.motion, ctx.time)
    return ctx.motion
