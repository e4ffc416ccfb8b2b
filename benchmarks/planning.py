"""Planning time per call (wall, in-process) for the door, feeding and recovery goals.

Each goal is planned ``--repeats`` times on the real domain (domains/adl.yaml) from the
tasks' initial state, as the ``plan:`` node does it: build the unified-planning problem,
compile away negative preconditions, solve with pyperplan (breadth-first), map the plan back.
Writes benchmarks/results/planning.json (median and max per goal, plan length, the plan).

    python benchmarks/planning.py [--repeats 20]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
from pathlib import Path

from adl_exec.grammar import parse_call
from adl_exec.planning.model import model_domain
from adl_exec.planning.planner import HEURISTIC, SEARCH, solve
from adl_exec.planning.problem import PlanTask
from adl_exec.registry import SkillRegistry
from adl_exec.schema import load_domain

ROOT = Path(__file__).resolve().parents[1]
START = {("Empty", ("gripper",)), ("At", ("gripper", "home"))}
KNOWN_DOOR = {("Known", ("handle",)), ("Known", ("door",))}
GOALS = {
    "door: DoorOpen(door)": (START, ["DoorOpen(door)"], {}),
    "door, hand-written end: + not Turned(handle), Empty(gripper), At(gripper, home)": (
        START, ["DoorOpen(door)", "not Turned(handle)", "Empty(gripper)",
                "At(gripper, home)"], {}),
    "door replan after a slip in turn (arm somewhere, handle known)": (
        {("At", ("gripper", "somewhere"))} | KNOWN_DOOR, ["DoorOpen(door)"],
        {"handle": "HandleEstimate", "door": "DoorEstimate", "grasp_p2": "Grasp"}),
    "feeding: FoodOnSpoon(held)": (START, ["FoodOnSpoon(held)"], {}),
    "feeding to the mouth: At(gripper, feedUser_p4)": (START, ["At(gripper, feedUser_p4)"], {}),
    "unreachable: DoorOpen(door), Turned(door)": (START, ["DoorOpen(door)", "Turned(door)"], {}),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "planning.json"))
    args = ap.parse_args()
    registry = SkillRegistry()
    dm = model_domain(load_domain(ROOT / "domains" / "adl.yaml", registry), registry)
    rows = []
    for label, (atoms, goal, bound) in GOALS.items():
        times, solves, result = [], [], None
        try:
            task = PlanTask(set(atoms), [parse_call(g) for g in goal],
                            {"home": "JointConfig", **bound}, ["gripper"])
            for _ in range(max(1, args.repeats)):
                result = solve(dm, task)
                times.append(result.plan_s)
                solves.append(result.solve_s)
        except Exception as err:  # noqa: BLE001 - every goal is scored, none ends the run
            rows.append({"goal": label, "ok": False, "found": False,
                         "reason": f"{type(err).__name__}: {err}", "calls": len(times)})
            print(f"{label}: FAILED ({rows[-1]['reason'][:120]})")
            continue
        assert result is not None
        row = {"goal": label, "found": result.found, "status": result.status,
               "length": len(result.steps or []), "plan": [str(s) for s in result.steps or []],
               "plan_s_median": round(statistics.median(times), 4),
               "plan_s_max": round(max(times), 4),
               "engine_s_median": round(statistics.median(solves), 4), "calls": len(times)}
        rows.append(row)
        print(f"{label}: {row['length']} steps, median {row['plan_s_median']:.3f} s, "
              f"max {row['plan_s_max']:.3f} s (engine {row['engine_s_median']:.3f} s)")
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, cwd=ROOT).stdout.strip()
    out = {"engine": f"pyperplan ({SEARCH}, {HEURISTIC}) via unified-planning",
           "repeats": args.repeats,
           "commit": commit, "python": platform.python_version(),
           "load_average_1_5_15": [round(x, 2) for x in os.getloadavg()], "goals": rows}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
