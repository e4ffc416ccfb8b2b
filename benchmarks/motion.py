"""Motion-stack benchmark: OMPL seed -> trajectory optimisation -> toppra, against a baseline of
plain OMPL RRTConnect + simplify + toppra, on a fixed seeded set of queries in three scenes
(door, feeding table, cluttered shelf), level-constrained transports included.

    python benchmarks/motion.py [--quick] [--seed 0] [--out benchmarks/results/motion.json]
    python benchmarks/motion.py --robot kinova_jaco2 --out benchmarks/results/motion_jaco2.json

Level-constrained trajectories are executed in pybullet and the TCP's tilt is read from the
simulation at every physics step.  Prints a table and writes JSON (keys in the issue).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from adl_exec.geometry import Pose  # noqa: E402
from skills.motion.constraints import Constraints  # noqa: E402
from skills.motion.planner import plan_joint_path, seed_ompl  # noqa: E402
from skills.motion.scene import PlanningScene  # noqa: E402
from skills.motion.service import FREE_MARGIN, MotionError, MotionService  # noqa: E402
from skills.motion.timing import parameterise  # noqa: E402
from skills.robots import load  # noqa: E402
from skills.sim.backend import PybulletBackend  # noqa: E402
from skills.sim.robot import TrackController  # noqa: E402

BASE = Pose(np.array([0.0, 0.0, 0.6]), np.array([0.0, 0.0, 0.0, 1.0]))
HOME = np.array([0.0, -1.0, 0.0, -2.7, 0.0, 1.75, 0.785])   # the Panda's; --robot sets it
HOMES = {"franka_panda": HOME.copy()}     # others: their description's named 'home'
ROBOT = "franka_panda"
IDENT = np.array([0.0, 0.0, 0.0, 1.0])
DOWN = np.array([1.0, 0.0, 0.0, 0.0])     # TCP z pointing down (x-y-z-w)
FORWARD = np.array([0.0, 0.7071068, 0.0, 0.7071068])   # TCP z along +x: into the shelf
LEVEL_TOL_DEG = 3.0


@dataclass
class Query:
    scene: str
    start: np.ndarray
    goal_T: np.ndarray
    level: bool
    feasible: bool = True
    note: str = ""
    q_goal: np.ndarray | None = None   # the goal configuration (free queries plan to it)


@dataclass
class Outcome:
    success: bool
    reason: str = ""
    seed_ms: float = 0.0
    optimise_ms: float = 0.0
    parameterise_ms: float = 0.0
    total_ms: float = 0.0
    path_length: float = 0.0
    duration_ratio: float = float("nan")
    max_tilt_deg: float = float("nan")
    min_clearance_m: float = float("nan")
    extra: dict = field(default_factory=dict)


# --- scenes ---------------------------------------------------------------------------------
def box(scene: PlanningScene, name: str, centre, half, quat=IDENT) -> None:
    scene.add_box(name, Pose(np.array(centre, float), np.array(quat, float)), np.array(half))


def use_robot(name: str) -> None:
    """Benchmark the robot description ``name`` (its home: HOMES or the description's)."""
    global ROBOT, HOME  # noqa: PLW0603 - one robot per benchmark run
    ROBOT = name
    HOME = np.array(HOMES.get(name, load(name).named_configs.get("home")), float)


def build_scene(kind: str) -> PlanningScene:
    s = PlanningScene(BASE, description=load(ROBOT))
    box(s, "pedestal", [0, 0, 0.298], [0.146, 0.146, 0.298])
    box(s, "floor", [0, 0, -0.05], [3, 3, 0.05])
    if kind == "door":
        box(s, "door", [0.77, 0.0, 1.05], [0.02, 0.4, 1.05])
        s.add_cylinder("handle:bar", Pose(np.array([0.69, -0.26, 1.0]),
                                          np.array([0.7071068, 0, 0, 0.7071068])), 0.014, 0.12)
    elif kind == "feeding":
        box(s, "table", [0.55, 0.0, 0.35], [0.3, 0.45, 0.35])          # top at 0.70
        s.add_cylinder("bowl", Pose(np.array([0.5, -0.2, 0.74]), IDENT), 0.08, 0.08)
        box(s, "head", [0.35, 0.55, 1.05], [0.09, 0.1, 0.12])
        box(s, "torso", [0.35, 0.62, 0.6], [0.18, 0.12, 0.35])
    elif kind == "shelf":
        for z in (0.55, 0.85, 1.15, 1.45):
            box(s, f"board{z}", [0.75, 0.0, z], [0.18, 0.45, 0.01])
        box(s, "back", [0.94, 0.0, 1.0], [0.01, 0.45, 0.46])
        for y in (-0.45, 0.0, 0.45):
            box(s, f"side{y}", [0.75, y, 1.0], [0.18, 0.01, 0.46])
        rng = np.random.default_rng(7)
        for k in range(6):
            z = (0.55, 0.85, 1.15)[k % 3] + 0.06
            box(s, f"item{k}", [0.82, rng.uniform(-0.38, 0.38), z], [0.04, 0.03, 0.05])
    return s


def sample_queries(kind: str, n: int, rng: np.random.Generator, motion: MotionService,
                   n_level: int) -> list[Query]:
    """Goal poses in the scene's working region with a collision-free IK solution."""
    regions = {"door": ([0.35, 0.6], [-0.35, 0.35], [0.75, 1.25]),
               "feeding": ([0.3, 0.6], [-0.3, 0.45], [0.85, 1.15]),
               "shelf": ([0.6, 0.72], [-0.35, 0.35], [0.62, 1.3])}
    lo, hi = np.array([r[0] for r in regions[kind]]), np.array([r[1] for r in regions[kind]])
    queries: list[Query] = []
    start = HOME
    tries = 0
    while len(queries) < n and tries < 400:
        tries += 1
        p = rng.uniform(lo, hi)
        if kind == "shelf":   # the middle of a compartment, not a board
            p[2] = rng.choice([0.70, 1.0, 1.30])
        yaw = rng.uniform(-np.pi, np.pi)
        T = Pose(p, DOWN if kind != "shelf" else FORWARD).matrix()
        c, s = np.cos(yaw), np.sin(yaw)
        T[:3, :3] = T[:3, :3] @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        if kind == "shelf" and len(queries) < n_level:   # carry a cup: pointing down, level
            T[:3, :3] = Pose(p, DOWN).rotation @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
            p[0] = 0.45            # in front of the shelf, then the next one elsewhere
            T[:3, 3] = p
        q = motion.solve_ik(T, motion.ik_seeds(T, start, rng, n_random=2), margin=FREE_MARGIN)
        if q is None:
            continue
        level = len(queries) < n_level
        queries.append(Query(kind, start.copy(), T, level, q_goal=q))
        start = q            # chain: the next query starts where this one ends
    return queries


def infeasible_queries(motion: MotionService) -> list[Query]:
    out = []
    for p, note in (([1.3, 0.0, 1.0], "out of reach"), ([0.0, 0.0, 0.3], "inside the pedestal"),
                    ([1.1, 0.6, 0.9], "out of reach"), ([0.5, 0.0, 0.2], "below the table")):
        out.append(Query("feeding", HOME.copy(), Pose(np.array(p), DOWN).matrix(), False,
                         feasible=False, note=note))
    return out


# --- measuring ------------------------------------------------------------------------------
def time_optimal_ratio(motion: MotionService, traj, out: Outcome | None = None) -> float:
    """Our duration over the time-optimal (full-limit toppra) duration of the same path; NaN
    (and the reason in ``out.extra["measure_errors"]``) when toppra finds no parameterisation
    of the subsampled path."""
    try:
        fast = parameterise(traj.q[:: max(1, len(traj.q) // 60)], motion.kin.vel_limits,
                            motion.kin.acc_limits, dt=motion.dt)
    except Exception as err:  # noqa: BLE001 - a failed measurement is recorded, not raised
        if out is not None:
            out.extra.setdefault("measure_errors", []).append(
                f"time-optimal ratio: {type(err).__name__}: {err}")
        return float("nan")
    return traj.duration / max(fast.duration, 1e-6)


def guarded(run, motion: MotionService, q: Query, sim: PybulletBackend) -> Outcome:
    """``run(motion, q, sim)``, with any exception recorded as this query's failure."""
    t0 = time.perf_counter()
    try:
        return run(motion, q, sim)
    except Exception as err:  # noqa: BLE001 - every query is scored, none crashes the run
        return Outcome(False, f"benchmark error: {type(err).__name__}: {err}",
                       total_ms=(time.perf_counter() - t0) * 1e3)


def min_clearance(scene: PlanningScene, q: np.ndarray) -> float:
    best = 0.2
    for k in range(0, len(q), 8):
        for _, sd, _, _ in scene.closest(q[k], frozenset(), 0.2):
            best = min(best, sd)
    return best


def executed_tilt(sim: PybulletBackend, traj) -> float:
    """Largest angle (deg) between the TCP z axis and the vertical, executed in pybullet."""
    import pybullet as p

    robot = sim.robot
    for j, v in zip(robot.idx.arm_joints, traj.q[0], strict=True):
        p.resetJointState(robot.body, j, float(v), physicsClientId=sim.client)
    robot.set_controller(TrackController(traj, sim.time))
    worst = 0.0
    end = sim.time + traj.duration + 0.3
    while sim.time < end:
        sim.step()
        R = np.array(p.getMatrixFromQuaternion(
            p.getLinkState(robot.body, robot.idx.tcp_link,
                           physicsClientId=sim.client)[5])).reshape(3, 3)
        worst = max(worst, float(np.degrees(np.arccos(np.clip(abs(R[2, 2]), -1, 1)))))
    return worst


def run_ours(motion: MotionService, q: Query, sim: PybulletBackend) -> Outcome:
    t0 = time.perf_counter()
    try:
        if q.level:
            cons = Constraints("level", np.radians(LEVEL_TOL_DEG))
            traj, st = motion.plan_constrained(q.start, q.goal_T, cons)
        else:
            goal = q.q_goal if q.q_goal is not None else motion.solve_ik(
                q.goal_T, motion.ik_seeds(q.goal_T, q.start, np.random.default_rng(0)))
            if goal is None:
                raise MotionError("goal pose: no collision-free IK solution")
            traj, st = motion.plan_free(q.start, goal)
    except MotionError as err:
        return Outcome(False, str(err), total_ms=(time.perf_counter() - t0) * 1e3)
    total = (time.perf_counter() - t0) * 1e3
    out = Outcome(True, "", st.get("seed_ms", 0.0), st.get("optimise_ms", 0.0),
                  st.get("parameterise_ms", 0.0), total,
                  float(np.sum(np.linalg.norm(np.diff(traj.q, axis=0), axis=1))),
                  min_clearance_m=min_clearance(motion.scene, traj.q))
    out.duration_ratio = time_optimal_ratio(motion, traj, out)
    if q.level:
        out.max_tilt_deg = executed_tilt(sim, traj)
        out.extra["planned_max_deviation_deg"] = st.get("max_deviation_deg")
    return out


def run_baseline(motion: MotionService, q: Query, sim: PybulletBackend) -> Outcome:
    """Plain OMPL RRTConnect + simplify + toppra to the same goal (no optimiser, no constraint)."""
    t0 = time.perf_counter()
    goal = q.q_goal if q.q_goal is not None else motion.solve_ik(
        q.goal_T, motion.ik_seeds(q.goal_T, q.start, np.random.default_rng(0)))
    if goal is None:
        return Outcome(False, "goal pose: no IK", total_ms=(time.perf_counter() - t0) * 1e3)
    res = plan_joint_path(motion.scene, q.start, goal, motion.kin.lower, motion.kin.upper,
                          budget_s=motion.budget_s, margin=FREE_MARGIN)
    if res.path is None:
        return Outcome(False, res.reason, total_ms=(time.perf_counter() - t0) * 1e3)
    t1 = time.perf_counter()
    traj = parameterise(res.path, motion.kin.vel_limits * 0.45, motion.kin.acc_limits * 0.25,
                        dt=motion.dt)
    par = (time.perf_counter() - t1) * 1e3
    out = Outcome(True, "", res.plan_ms + res.simplify_ms, 0.0, par,
                  (time.perf_counter() - t0) * 1e3,
                  float(np.sum(np.linalg.norm(np.diff(traj.q, axis=0), axis=1))),
                  min_clearance_m=min_clearance(motion.scene, traj.q))
    out.duration_ratio = time_optimal_ratio(motion, traj, out)
    if q.level:
        out.max_tilt_deg = executed_tilt(sim, traj)
    return out


def brake_figures(sim: PybulletBackend) -> dict:
    """Stop latency (stop command -> every joint below 0.01 rad/s) in sim time, executed in
    pybullet from full speed and from the free-motion speed, and the brake profile's peak jerk."""
    import pybullet as p


    kin, robot = sim.robot.kin, sim.robot
    out = {}
    for label, scale in (("full_speed", 1.0), ("free_motion_speed", 0.45)):
        dof = len(HOME)
        direction = np.resize(np.array([1, -1, 1, 1, -1, 1, -1], float), dof)
        q0 = HOME + np.resize(np.array([0, 0.5, 0, 0.4, 0, 0, 0]), dof)
        qd0 = direction * kin.vel_limits * scale
        for k, j in enumerate(robot.idx.arm_joints):
            p.resetJointState(robot.body, j, float(q0[k]), float(qd0[k]),
                              physicsClientId=sim.client)
        t_stop = sim.time
        ctrl = robot.brake(t_stop)
        while True:
            sim.step()
            _, qd = robot.joint_state()
            if np.max(np.abs(qd)) < 0.01 and ctrl.done:
                break
            if sim.time - t_stop > 5.0:
                break
        jerk = np.diff(np.diff(ctrl.qd, axis=0), axis=0) / ctrl.dt**2
        out[label] = {"stop_latency_s": round(sim.time - t_stop, 3),
                      "brake_profile_s": round(ctrl.duration, 3),
                      "peak_jerk_over_limit": round(float(np.max(np.abs(jerk)
                                                                  / kin.jerk_limits)), 3)}
    return out


def summarise(results: list[tuple[Query, Outcome]]) -> dict:
    feas = [(q, o) for q, o in results if q.feasible]
    ok = [o for _, o in feas if o.success]

    def med(xs: list[float]) -> float:
        xs = [x for x in xs if np.isfinite(x)]
        return round(statistics.median(xs), 2) if xs else float("nan")

    def p95(xs: list[float]) -> float:
        xs = [x for x in xs if np.isfinite(x)]
        return round(float(np.percentile(xs, 95)), 2) if xs else float("nan")

    tilts = [o.max_tilt_deg for q, o in feas if q.level and o.success]
    infeasible = [(q, o) for q, o in results if not q.feasible]
    return {
        "queries": len(results), "feasible_queries": len(feas),
        "success_rate": round(len(ok) / max(1, len(feas)), 4),
        "total_ms_median": med([o.total_ms for o in ok]),
        "total_ms_p95": p95([o.total_ms for o in ok]),
        "seed_ms_median": med([o.seed_ms for o in ok]),
        "optimise_ms_median": med([o.optimise_ms for o in ok]),
        "parameterise_ms_median": med([o.parameterise_ms for o in ok]),
        "path_length_rad_median": med([o.path_length for o in ok]),
        "duration_vs_time_optimal_median": med([o.duration_ratio for o in ok]),
        "level_queries": sum(1 for q, _ in feas if q.level),
        "level_success_rate": round(sum(1 for q, o in feas if q.level and o.success)
                                    / max(1, sum(1 for q, _ in feas if q.level)), 4),
        "max_executed_tilt_deg": round(max(tilts), 3) if tilts else float("nan"),
        "level_within_3deg_rate": round(sum(1 for t in tilts if t <= 3.0) / max(1, len(tilts)), 4),
        "min_clearance_m": round(min((o.min_clearance_m for o in ok), default=float("nan")), 4),
        "infeasible_reported": sum(1 for _, o in infeasible if not o.success),
        "infeasible_queries": len(infeasible),
        "infeasible_ms_max": round(max((o.total_ms for _, o in infeasible), default=0.0), 1),
        "failures": [{"scene": q.scene, "level": q.level, "ok": False,
                      "reason": o.reason[:160]} for q, o in feas if not o.success],
        "measure_failures": [{"scene": q.scene, "level": q.level, "ok": False,
                              "reason": "; ".join(o.extra["measure_errors"])[:200]}
                             for q, o in results if o.extra.get("measure_errors")],
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="about 15 queries")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "motion.json"))
    ap.add_argument("--robot", default="franka_panda", help="a robot description (skills/robots)")
    args = ap.parse_args()
    use_robot(args.robot)
    seed_ompl(args.seed + 1)
    rng = np.random.default_rng(args.seed)
    per_scene = {"door": (20, 0), "feeding": (20, 14), "shelf": (20, 8)}
    if args.quick:
        per_scene = {"door": (4, 0), "feeding": (5, 4), "shelf": (4, 2)}
    world = {"physics": {"rate_hz": 240},
             "entities": [{"kind": "robot", "name": "arm", "description": ROBOT,
                           "base": {"position": [0, 0, 0.6]},
                           "named_configs": {"home": HOME.tolist()}}]}
    sim = PybulletBackend(world, args.seed)
    ours: list[tuple[Query, Outcome]] = []
    base: list[tuple[Query, Outcome]] = []
    for kind, (n, n_level) in per_scene.items():
        scene = build_scene(kind)
        motion = MotionService(sim.robot.kin, scene, sim.dt)
        queries = sample_queries(kind, n, rng, motion, n_level)
        if kind == "feeding":
            queries += infeasible_queries(motion)[: 2 if args.quick else 4]
        for i, q in enumerate(queries, start=1):
            o = guarded(run_ours, motion, q, sim)
            b = guarded(run_baseline, motion, q, sim) if q.feasible else Outcome(False,
                                                                                  "skipped")
            ours.append((q, o))
            base.append((q, b))
            tag = "level" if q.level else ("infeasible" if not q.feasible else "free")
            print(f"{kind:8s} {i:2d} {tag:10s} ours {'ok ' if o.success else 'FAIL'} "
                  f"{o.total_ms:7.1f} ms (seed {o.seed_ms:6.1f} opt {o.optimise_ms:6.1f} par "
                  f"{o.parameterise_ms:5.1f}) tilt {o.max_tilt_deg:5.2f} | baseline "
                  f"{'ok ' if b.success else '-- '} {b.total_ms:7.1f} ms tilt {b.max_tilt_deg:5.2f}"
                  f"  {o.reason[:70]}", flush=True)
        scene.close()
    try:
        brake = brake_figures(sim)
    except Exception as err:  # noqa: BLE001 - a failed measurement is recorded, not raised
        brake = {"error": {"ok": False, "reason": f"{type(err).__name__}: {err}"}}
    sim.close()
    report = summarise(ours)
    report["robot"] = ROBOT
    report["brake"] = brake
    report["baseline"] = summarise([(q, o) for q, o in base if q.feasible])
    report["ratios_ours_over_baseline"] = {
        k: round(report[k] / report["baseline"][k], 3)
        for k in ("total_ms_median", "path_length_rad_median", "duration_vs_time_optimal_median")
        if report["baseline"].get(k) not in (0, None) and np.isfinite(report["baseline"][k])}
    rows = [("queries (feasible)", "queries", "feasible_queries"),
            ("success rate", "success_rate", None),
            ("total ms median / p95", "total_ms_median", "total_ms_p95"),
            ("seed / optimise / parameterise ms", "seed_ms_median", "optimise_ms_median"),
            ("path length rad (median)", "path_length_rad_median", None),
            ("duration / time-optimal", "duration_vs_time_optimal_median", None),
            ("max executed tilt deg (level)", "max_executed_tilt_deg", None),
            ("level within 3 deg", "level_within_3deg_rate", None),
            ("min clearance m", "min_clearance_m", None)]
    print(f"\n{'':36s} {'ours':>22s} {'baseline':>22s}")
    def cell(r: dict, a: str, b: str | None) -> str:
        return f"{r.get(a)}" + (f" / {r.get(b)}" if b else "")

    for label, a, b in rows:
        print(f"{label:36s} {cell(report, a, b):>22s} {cell(report['baseline'], a, b):>22s}")
    print(f"parameterise ms median: ours {report['parameterise_ms_median']}, baseline "
          f"{report['baseline']['parameterise_ms_median']}")
    print(f"infeasible reported: {report['infeasible_reported']}/{report['infeasible_queries']} "
          f"(slowest {report['infeasible_ms_max']} ms)")
    print(f"ratios ours/baseline: {report['ratios_ours_over_baseline']}")
    for label, b in report["brake"].items():
        if "reason" in b:
            print(f"brake figures not measured: {b['reason']}")
            continue
        print(f"brake from {label}: stop latency {b['stop_latency_s']} s sim (profile "
              f"{b['brake_profile_s']} s), peak jerk {b['peak_jerk_over_limit']} of the limit")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
