"""MotionBenchMaker Panda problems: our planner vs plain OMPL vs mplib, side by side.

    python benchmarks/mbm.py [--problems DIR] [--limit N] [--planners ours,ompl,mplib]
                             [--out benchmarks/results/mbm.json] [--budget 5] [--seed 0]
                             [--finger-joint 0.04] [--setup-mplib] [--checker pybullet|coal]

Per problem: valid for our Panda model (start and goal inside the joint limits and collision
free, fingers at ``--finger-joint`` m each), then for each planner: solved, seed-planner time,
full-pipeline time, joint-space path length and the executed clearance (smallest robot-obstacle
distance over the timed path, in our planning scene).  Every failure is recorded with its
reason; nothing a planner raises ends the run.  mplib runs in a venv of its own (numpy < 2):
``--setup-mplib`` creates it (see benchmarks/mbm_mplib.py).  ``--checker coal``: ours (its
seed planner) and ompl check collisions with coal through pinocchio (skills/motion/coal_scene.py)
instead of the pybullet planning scene; validity, the optimiser, ours' re-checks and the
executed clearance stay with the pybullet scene, so both checkers are scored alike.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from adl_exec.errors import SpecErrors  # noqa: E402
from benchmarks.mbm_mplib import (  # noqa: E402
    DEFAULT_VENV,
    MplibPlanner,
    MplibUnavailable,
    ensure_venv,
    venv_python,
)
from benchmarks.mbm_planners import (  # noqa: E402
    DT,
    ORIGIN,
    OmplPlanner,
    OursPlanner,
    Planner,
    clearance,
    fill_scene,
    invalid_reason,
    our_kinematics,
    path_length,
)
from benchmarks.mbm_problems import MbmProblem, load_problems  # noqa: E402
from benchmarks.mbm_stats import summarise, table  # noqa: E402
from skills.motion.coal_scene import CoalScene  # noqa: E402
from skills.motion.kinematics import PANDA_URDF, PandaKinematics  # noqa: E402
from skills.motion.planner import seed_ompl  # noqa: E402
from skills.motion.scene import PlanningScene  # noqa: E402
from skills.motion.service import ACC_SCALE, FREE_SPEED  # noqa: E402

DEFAULT_PROBLEMS = ROOT.parent / "shared" / "benchmarks" / "mbm_panda"
KNOWN = ("ours", "ompl", "mplib")
# finger joint settings (m, each finger) whose validity counts are reported: our planning
# scene's default (4 cm apart), MotionBenchMaker's 6.5 cm apart, the URDF's upper limit
FINGER_SETTINGS = (0.02, 0.0325, 0.04)


class Unavailable:
    """Stands in for a planner that cannot run here: every problem fails with the reason."""

    def __init__(self, name: str, reason: str) -> None:
        self.name, self.reason = name, reason

    def set_scene(self, primitives: list) -> None:
        pass

    def plan(self, q_start: np.ndarray, q_goal: np.ndarray) -> dict:
        return {"ok": False, "reason": self.reason, "seed_ms": None, "total_ms": None}


def progress(items: list[MbmProblem], quiet: bool) -> Iterator[MbmProblem]:
    """tqdm's bar if tqdm is installed, else a counter line on stderr."""
    try:
        from tqdm import tqdm
    except ImportError:
        t0 = time.perf_counter()
        for k, item in enumerate(items, start=1):
            if not quiet:
                eta = (time.perf_counter() - t0) / max(k - 1, 1) * (len(items) - k + 1)
                print(f"\r[{k:4d}/{len(items)}] {item.key:22s} eta {eta:5.0f} s",
                      end="", file=sys.stderr, flush=True)
            yield item
        if not quiet:
            print(file=sys.stderr)
        return
    yield from tqdm(items, disable=quiet, unit="problem")


def run_planner(planner: Planner, scene: PlanningScene, problem: MbmProblem) -> dict:
    """One planner on one problem; whatever it raises is this problem's recorded failure."""
    t0 = time.perf_counter()
    try:
        planner.set_scene(problem.primitives)
        out = dict(planner.plan(problem.q_start, problem.q_goal))
    except Exception as err:  # noqa: BLE001 - every problem is scored, none ends the run
        return {"ok": False, "reason": f"{planner.name} raised {type(err).__name__}: {err}",
                "seed_ms": None, "total_ms": (time.perf_counter() - t0) * 1e3}
    q = out.pop("q", None)
    if out.get("ok") and q is not None:
        out["path_length_rad"] = round(path_length(q), 4)
        out["samples"] = len(q)
        try:
            out["clearance_m"] = round(clearance(scene, q), 5)
            end_error = float(np.max(np.abs(q[-1] - problem.q_goal)))
            out["goal_error_rad"] = round(end_error, 5)
        except Exception as err:  # noqa: BLE001 - a failed measurement is recorded
            out["measure_error"] = f"{type(err).__name__}: {err}"
    for k in ("seed_ms", "total_ms"):
        if out.get(k) is not None:
            out[k] = round(float(out[k]), 3)
    return out


def validity_by_fingers(scene: PlanningScene, kin: PandaKinematics,
                        problems: list[MbmProblem], settings: Iterable[float]) -> dict:
    """How many problems are valid for our Panda model with the fingers at each setting."""
    out = {}
    for f in settings:
        scene.set_fingers(2 * f)
        bad = 0
        for pr in problems:
            fill_scene(scene, pr.primitives)
            bad += bool(invalid_reason(scene, kin, pr))
        out[f"{f:g}"] = {"valid": len(problems) - bad, "invalid": bad}
    return out


def make_planners(names: list[str], scene: PlanningScene, kin: PandaKinematics,
                  problems: list[MbmProblem], args: argparse.Namespace) -> list[Planner]:
    planners: list[Planner] = []
    checker = None
    if args.checker == "coal":
        checker = CoalScene(ORIGIN)
        checker.set_fingers(2 * args.finger_joint)
    for n in names:
        if n == "ours":
            planners.append(OursPlanner(scene, kin, args.budget, checker))
        elif n == "ompl":
            planners.append(OmplPlanner(scene, kin, args.budget, checker))
        else:
            try:
                py = Path(args.mplib_python) if args.mplib_python else venv_python()
                if args.setup_mplib:
                    py = ensure_venv(DEFAULT_VENV)
                planners.append(MplibPlanner(
                    PANDA_URDF, problems[0].acm_allowed, 2 * args.finger_joint,
                    kin.vel_limits * FREE_SPEED, kin.acc_limits * ACC_SCALE, 0.01,
                    args.budget, python=py))
            except (MplibUnavailable, OSError, subprocess.CalledProcessError) as err:
                planners.append(Unavailable("mplib", f"mplib unavailable: {err}"))
    return planners


def run(problems: list[MbmProblem], planners: list[Planner], scene: PlanningScene,
        kin: PandaKinematics, quiet: bool = False,
        checkpoint: Callable[[list[dict]], None] | None = None) -> list[dict]:
    """Every problem through every planner: one record per problem (mbm_stats' shape);
    ``checkpoint(records)`` is called after every 10th problem (partial reports)."""
    records: list[dict] = []
    for pr in progress(problems, quiet):
        fill_scene(scene, pr.primitives)
        reason = invalid_reason(scene, kin, pr)
        rec: dict[str, Any] = {"scenario": pr.scenario, "index": pr.index,
                               "valid": not reason, "invalid_reason": reason, "planners": {}}
        if not reason:
            for pl in planners:
                rec["planners"][pl.name] = run_planner(pl, scene, pr)
            mp = next((pl for pl in planners if isinstance(pl, MplibPlanner)), None)
            if mp is not None and not rec["planners"]["mplib"].get("ok"):
                rec["mplib_view"] = _mplib_view(mp, pr)
        records.append(rec)
        if checkpoint is not None and len(records) % 10 == 0 and len(records) < len(problems):
            checkpoint(records)
    return records


def _mplib_view(mp: MplibPlanner, pr: MbmProblem) -> dict:
    """mplib's own collision verdict on the start and goal (explains its failures)."""
    try:
        return {"start": mp.collisions(pr.q_start)[:3], "goal": mp.collisions(pr.q_goal)[:3]}
    except Exception as err:  # noqa: BLE001 - a failed explanation is recorded, not raised
        return {"error": f"{type(err).__name__}: {err}"}


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--problems", default=str(DEFAULT_PROBLEMS),
                    help="a folder of scenario folders (or of scene/request pairs)")
    ap.add_argument("--limit", type=int, default=None, help="first N problems per scenario")
    ap.add_argument("--planners", default=",".join(KNOWN))
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "mbm.json"))
    ap.add_argument("--budget", type=float, default=5.0, help="s per problem and planner")
    ap.add_argument("--seed", type=int, default=0, help="OMPL's seed (ours and ompl)")
    ap.add_argument("--finger-joint", type=float, default=0.04,
                    help="each finger joint (m); 0.04 is the URDF's upper limit")
    ap.add_argument("--mplib-python", default=None, help="python of a venv with mplib")
    ap.add_argument("--setup-mplib", action="store_true",
                    help=f"create {DEFAULT_VENV} with mplib (pip) if needed")
    ap.add_argument("--checker", choices=("pybullet", "coal"), default="pybullet",
                    help="collision checker of ours' seed planner and of ompl")
    ap.add_argument("--quiet", action="store_true")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None, extra_planners: list[Planner] | None = None) -> int:
    """Run the benchmark; ``extra_planners`` (tests) are compared alongside."""
    args = parse_args(argv)
    names = [n.strip() for n in args.planners.split(",") if n.strip()]
    unknown = [n for n in names if n not in KNOWN]
    if unknown or not names:
        print(f"--planners: unknown {unknown or 'empty list'}; choose from {', '.join(KNOWN)}",
              file=sys.stderr)
        return 2
    if args.limit is not None and args.limit < 1:
        print("--limit: must be at least 1", file=sys.stderr)
        return 2
    try:
        problems = load_problems(Path(args.problems), args.limit)
    except SpecErrors as err:
        print(err, file=sys.stderr)
        return 2
    # round robin over the scenarios: a partial report (checkpoint) covers each of them alike
    problems.sort(key=lambda pr: (pr.index, pr.scenario))
    seed_ompl(args.seed)
    kin = our_kinematics()
    scene = PlanningScene(ORIGIN)
    t0 = time.time()
    planners: list[Planner] = []
    try:
        by_fingers = validity_by_fingers(scene, kin, problems, FINGER_SETTINGS)
        scene.set_fingers(2 * args.finger_joint)
        planners = make_planners(names, scene, kin, problems, args) + list(extra_planners or [])
        all_names = [pl.name for pl in planners]

        def partial(records: list[dict]) -> None:
            write_report(args, argv, records, all_names, by_fingers, t0, partial=True)

        records = run(problems, planners, scene, kin, args.quiet, partial)
    finally:
        for pl in planners:
            if isinstance(pl, MplibPlanner):
                pl.close()
        scene.close()
    report = write_report(args, argv, records, all_names, by_fingers, t0)
    print(table(report, all_names))
    print("valid by finger joint (m): " + ", ".join(
        f"{k}: {v['valid']}/{len(problems)}" for k, v in by_fingers.items()))
    return 0


def write_report(args: argparse.Namespace, argv: list[str] | None, records: list[dict],
                 names: list[str], by_fingers: dict, t0: float, partial: bool = False) -> dict:
    """Summarise ``records`` and write the JSON report to ``--out`` (atomically)."""
    report = summarise(records, names)
    for name in names:
        us = [o["seed_ms"] * 1e3 / o["collision_checks"] for r in records
              for o in [r["planners"].get(name, {})]
              if o.get("ok") and o.get("collision_checks") and o.get("seed_ms")]
        if us and name in report["planners"]:
            report["planners"][name]["seed_us_per_check_median"] = round(float(np.median(us)), 1)
    if partial:
        report["partial"] = True
    report["settings"] = {
        "problems_dir": str(args.problems), "limit_per_scenario": args.limit,
        "finger_joint_m": args.finger_joint, "budget_s": args.budget, "seed": args.seed,
        "checker": args.checker,
        "dt_s": DT, "speed": {"vel_fraction": FREE_SPEED, "acc_fraction": ACC_SCALE},
        "wall_s": round(time.time() - t0, 1), "load_average_1_5_15":
            [round(x, 2) for x in os.getloadavg()], "commit": _commit(),
        "command": "python benchmarks/mbm.py " + " ".join(sys.argv[1:] if argv is None
                                                           else argv)}
    report["validity_by_finger_joint_m"] = by_fingers
    report["per_problem"] = records
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(report, indent=1))
    os.replace(tmp, out)
    return report


def _commit() -> str:
    res = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                         text=True, cwd=ROOT)
    return res.stdout.strip()


if __name__ == "__main__":
    raise SystemExit(main())
