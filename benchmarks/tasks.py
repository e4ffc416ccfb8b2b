"""Run an articulated-object task over many seeds (each in its own process) and score it by
the evaluator's measures -- the same scoring for every task of the family, no table per task.

    python benchmarks/tasks.py --task open_drawer --seeds 0-19 [--world W] [--results F]

``--task`` is a tree's task name, a tree file or a trigger phrase.  A trial succeeds when the
run succeeded and the measures say so: for a tree that opens (``openArticulated``) the most
opened part is out >= 75 % of its travel (prismatic) or >= 60 deg (revolute); for one that
closes (``closeArticulated``, ``pushClosed``) every part is within 2 cm / 3 deg of closed; in
both, every part is at rest at the end; for a tree that places an object (the measures'
``target_error_m``) the object is within 3 cm of its target, upright within 10 deg,
released and nothing is knocked over (and, when it also acts on a part, that part as above).
Prints a line per seed, the per-sub-task table (perceive, grasp, open/close, push, place,
release, home: attempts and successes), the success rate, the median sim and wall time and
the failure reasons; writes them to ``--results`` (default
benchmarks/results/tasks_<task>.json).  A trial that crashes, times out or prints no summary
is a recorded failure, never an exception.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from seed_run import parse_seeds, run_seed

ROOT = Path(__file__).resolve().parents[1]
OPEN_FRACTION = 0.75      # of a drawer's travel
OPEN_DEG = 60.0           # a hinged door
CLOSED_M, CLOSED_DEG = 0.02, 3.0
PLACED_M, UPRIGHT_DEG = 0.03, 10.0   # a placed object: off its target, tilted
PERCEPTION = ("detect_part", "detect_free_object", "detect_surface")
SUBTASKS = (("perceive", PERCEPTION), ("grasp", ("grasp", "pick")),
            ("open/close", ("openArticulated", "closeArticulated")),
            ("push", ("pushArticulated", "pushClosed")),
            ("place", ("place",)),
            ("release", ("letGoPart",)), ("home", ("moveTo",)))



def collect_one(seed: int, out_root: Path) -> dict:
    """A seed's summary from a run folder written before (``--collect``), or a record that it
    was not run (a sweep stopped early)."""
    out = out_root / f"seed{seed}"
    try:
        summary = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return {"seed": seed, "success": False, "outcome": "not run",
                "reason": "no summary.json (not run, or still running)"}
    summary.setdefault("seed", seed)
    summary["subtasks"] = subtask_counts(summary, out / "events.jsonl")
    return summary


def run_one(task: str, world: str | None, seed: int, out_root: Path) -> dict:
    """One seed's summary plus its sub-task counts; failures are records, not exceptions."""
    out = out_root / f"seed{seed}"
    summary = run_seed(task, seed, out, world)
    if "task" in summary:            # a run's summary, not a crash record
        summary["subtasks"] = subtask_counts(summary, out / "events.jsonl")
    return summary


def subtask_counts(summary: dict, events: Path) -> dict[str, list[int]]:
    """[attempts, successes] per sub-task: actions from the summary, perception from the log."""
    counts = {name: [0, 0] for name, _ in SUBTASKS}
    calls = []
    for a in summary.get("actions") or []:
        calls.append((a.get("name", "").split("(")[0], a.get("status") == "success"))
    try:
        for line in events.read_text().splitlines():
            e = json.loads(line)
            if e.get("kind") == "skill_call" and e.get("skill") in PERCEPTION:
                calls.append(("detect_part", e.get("status") == "success"))
    except (OSError, ValueError):
        pass
    for call, ok in calls:
        for name, heads in SUBTASKS:
            if call in heads:
                counts[name][0] += 1
                counts[name][1] += int(ok)
    return counts


def parts_of(measures: dict) -> dict[str, tuple[str, float]]:
    """Every articulated part in the measures: (prismatic|revolute, opening in m or deg)."""
    out = {}
    for name in measures.get("travel_fraction") or {}:
        if f"{name}_angle_deg" in measures:
            out[name] = ("revolute", float(measures[f"{name}_angle_deg"]))
        elif f"{name}_travel_m" in measures:
            out[name] = ("prismatic", float(measures[f"{name}_travel_m"]))
    return out


def judge(summary: dict) -> str:
    """'' when the trial succeeded by the measures, else why not."""
    if not summary.get("success"):
        return summary.get("reason") or summary.get("outcome", "failed")
    if summary.get("outcome") == "unsafe":   # the part may be open: still a failure
        hits = (summary.get("safety") or {}).get("violations") or []
        return "unsafe: " + (hits[0] if hits else "a safety violation")
    m = summary.get("measures") or {}
    if "target_error_m" in m:
        why = placed_failure(m)
        if why or not parts_of(m):    # a fetch from a cabinet: placed, and the door shut
            return why
    if not m.get("at_rest", False):
        return "a part is still moving at the end"
    names = [a.get("name", "").split("(")[0] for a in summary.get("actions") or []]
    parts, fractions = parts_of(m), m.get("travel_fraction") or {}
    if not parts:
        return "no articulated part in the measures"
    if "closeArticulated" in names or "pushClosed" in names:
        bad = [f"{n} open {v:.3f}" for n, (kind, v) in parts.items()
               if v > (CLOSED_M if kind == "prismatic" else CLOSED_DEG)]
        return "; ".join(bad)
    name = max(fractions, key=lambda n: fractions[n])
    kind, value = parts[name]
    if kind == "prismatic" and fractions[name] < OPEN_FRACTION:
        return f"{name} out {fractions[name]:.2f} of its travel (< {OPEN_FRACTION})"
    if kind == "revolute" and value < OPEN_DEG:
        return f"{name} open {value:.1f} deg (< {OPEN_DEG:.0f})"
    return ""


def placed_failure(m: dict) -> str:
    """'' when the placed object's measures say it was put down well, else why not."""
    bad = []
    if float(m["target_error_m"]) > PLACED_M:
        bad.append(f"{float(m['target_error_m']) * 100:.1f} cm off its target "
                   f"(> {PLACED_M * 100:.0f})")
    if float(m.get("tilt_deg", 90.0)) > UPRIGHT_DEG:
        bad.append(f"tilted {float(m.get('tilt_deg', 90.0)):.1f} deg (> {UPRIGHT_DEG:.0f})")
    if not m.get("released", False):
        bad.append("not released")
    if m.get("knocked_over"):
        bad.append(f"knocked over: {', '.join(m['knocked_over'])}")
    return "; ".join(bad)


def commit() -> str:
    """The checkout's commit, with '+dirty' when tracked files differ from it."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, cwd=ROOT, timeout=30).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, cwd=ROOT, timeout=30).stdout
    except (subprocess.SubprocessError, OSError):
        return "unknown"
    return head + ("+dirty" if dirty.strip() else "")


def _median(values: list[float], digits: int) -> float | None:
    return round(statistics.median(values), digits) if values else None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", required=True)
    ap.add_argument("--seeds", default="0-19")
    ap.add_argument("--world", default=None)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--out", default=None, help="run folders (default runs/tasks_<task>)")
    ap.add_argument("--results", default=None, help="the summary JSON to write")
    ap.add_argument("--collect", action="store_true",
                    help="score the run folders already in --out instead of running")
    args = ap.parse_args()
    seeds = parse_seeds(args.seeds)
    slug = "".join(c if c.isalnum() else "_" for c in Path(args.task).stem)
    out_root = ROOT / (args.out or f"runs/tasks_{slug}")
    results = []
    with ThreadPoolExecutor(args.workers) as pool:
        jobs = pool.map(lambda s: collect_one(s, out_root) if args.collect
                        else run_one(args.task, args.world, s, out_root), seeds)
        for i, res in enumerate(jobs, start=1):
            res["failure"] = judge(res)
            m = res.get("measures") or {}
            print(f"[{i:3d}/{len(seeds)}] seed {res['seed']:4d} "
                  f"{'ok  ' if not res['failure'] else 'FAIL'} {res.get('outcome', '?'):9s} "
                  + (f"off target {m['target_error_m'] * 1000:5.1f} mm  tilt "
                     f"{m.get('tilt_deg', 0):4.1f} deg  " if "target_error_m" in m else
                     f"travel {json.dumps(m.get('travel_fraction', {}))}  ")
                  + f"sim "
                  f"{res.get('sim_s', 0):5.1f} s  wall {res.get('wall_s', 0):5.1f} s  "
                  f"{res['failure'][:110]}", flush=True)
            results.append(res)
    ok = [r for r in results if not r["failure"]]
    table = {name: [sum(r.get("subtasks", {}).get(name, [0, 0])[k] for r in results)
                    for k in (0, 1)] for name, _ in SUBTASKS}
    report = {
        "task": args.task, "world": args.world, "seeds": args.seeds, "commit": commit(),
        "collected": args.collect, "not_run": sum(r.get("outcome") == "not run" for r in results),
        "trials": len(results),
        "successes": len(ok), "success_rate": round(len(ok) / max(1, len(results)), 3),
        "subtasks": {k: {"attempts": a, "successes": s} for k, (a, s) in table.items()},
        "sim_s_median": _median([r["sim_s"] for r in results if "sim_s" in r], 2),
        "wall_s_median": _median([r["wall_s"] for r in results if "wall_s" in r], 2),
        "failures": [{"seed": r["seed"], "reason": r["failure"]} for r in results
                     if r["failure"]],
        "runs": [{"seed": r["seed"], "outcome": r.get("outcome"), "sim_s": r.get("sim_s"),
                  "wall_s": r.get("wall_s"), "failure": r["failure"],
                  "measures": r.get("measures", {})} for r in results],
    }
    print(f"\n{'sub-task':12s} attempts successes")
    for name, (a, s) in table.items():
        print(f"{name:12s} {a:8d} {s:9d}")
    ran = len(results) - report["not_run"]
    print(f"\nsuccess {len(ok)}/{len(results)} ({100 * report['success_rate']:.0f}%)"
          + (f", {len(ok)}/{ran} of those run" if report["not_run"] else "")
          + f", median sim {report['sim_s_median']} s, median wall {report['wall_s_median']} s")
    for f in (f for f in report["failures"] if "not run" not in f["reason"]):
        print(f"  seed {f['seed']}: {f['reason'][:160]}")
    results_file = Path(args.results or ROOT / "benchmarks" / "results" / f"tasks_{slug}.json")
    results_file.parent.mkdir(parents=True, exist_ok=True)
    results_file.write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
