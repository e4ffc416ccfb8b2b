"""Run the door task over many seeds (each in its own process) and print a success table.

    python benchmarks/door_seeds.py --seeds 100-149 --workers 2
    python benchmarks/door_seeds.py --seeds 100-149 --world worlds/door_jaco.yaml --results F

Writes benchmarks/results/door_seeds.json with per-seed outcomes, the success rate, the
median sim and wall time, the failure reasons and the thesis' per-sub-task table (handle
pose, grasp, turn, pull: how many runs got each done, and how many on the first attempt).
"""

from __future__ import annotations

import argparse
import json
import statistics
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from seed_run import parse_seeds, run_seed

ROOT = Path(__file__).resolve().parents[1]



SUB_TASKS = (("grasp", "grasp("), ("turn", "turn("), ("pull", "pull("))


def sub_tasks(summary: dict) -> dict[str, dict[str, bool]]:
    """Per sub-task of one run: ``done`` (some attempt succeeded) and ``first`` (the first
    attempt did).  The handle pose counts as found once a grasp was attempted (the tree runs
    the grasp only on a perceived handle)."""
    actions = summary.get("actions") or []
    out = {}
    grasps = [a for a in actions if a["name"].startswith("grasp(")]
    out["handle pose"] = {"done": bool(grasps), "first": bool(grasps)}
    for name, prefix in SUB_TASKS:
        tries = [a for a in actions if a["name"].startswith(prefix)]
        out[name] = {"done": any(a["status"] == "success" for a in tries),
                     "first": bool(tries) and tries[0]["status"] == "success"}
    return out


def run_one(seed: int, out_root: Path, world: str | None = None) -> dict:
    """One seed's summary, or a crash record (benchmarks/seed_run.py)."""
    return run_seed("open the door", seed, out_root / f"seed{seed}", world)


def succeeded(run: dict) -> bool:
    """The task succeeded, the safety monitor saw nothing unsafe (an ``unsafe`` outcome, e.g.
    an arm link striking the door on the way home, is a failure even with the door open), and
    the door stands open at least 20 degrees at the end."""
    return (bool(run.get("success")) and run.get("outcome") != "unsafe"
            and (run.get("measures") or {}).get("door_angle_deg", 0) >= 20)


def _median(values: list[float], digits: int) -> float | None:
    return round(statistics.median(values), digits) if values else None


def angle_spread(results: list[dict]) -> dict:
    """The door's greatest opening over the runs (deg): min, quartiles, max and a histogram in
    20-deg bins (the issue asks for its distribution)."""
    a = sorted(float(r["measures"]["door_max_angle_deg"]) for r in results
               if "door_max_angle_deg" in (r.get("measures") or {}))
    if not a:
        return {}
    q = [a[min(len(a) - 1, int(f * len(a)))] for f in (0.25, 0.5, 0.75)]
    bins = {f"{lo}-{lo + 20}": sum(lo <= x < lo + 20 for x in a) for lo in range(0, 100, 20)}
    bins["100+"] = sum(x >= 100 for x in a)
    return {"min": round(a[0], 1), "q25": round(q[0], 1), "median": round(q[1], 1),
            "q75": round(q[2], 1), "max": round(a[-1], 1), "histogram": bins}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="100-149")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="runs/door_seeds", help="run folders (one per seed)")
    ap.add_argument("--results", default=str(ROOT / "benchmarks" / "results" / "door_seeds.json"),
                    help="the summary JSON to write")
    ap.add_argument("--world", default=None,
                    help="world file (default: the door tree's own, worlds/door.yaml)")
    args = ap.parse_args()
    seeds = parse_seeds(args.seeds)
    out_root = ROOT / args.out
    results = []
    with ThreadPoolExecutor(args.workers) as pool:
        runs = pool.map(lambda s: run_one(s, out_root, args.world), seeds)
        for i, res in enumerate(runs, start=1):
            m = res.get("measures", {})
            print(f"[{i:3d}/{len(seeds)}] seed {res['seed']:4d} {res.get('outcome', '?'):8s} "
                  f"door {m.get('door_angle_deg', float('nan')):6.1f} deg  handle max "
                  f"{m.get('handle_max_angle_deg', float('nan')):5.1f} deg  "
                  f"sim {res.get('sim_s', 0):5.1f} s  wall {res.get('wall_s', 0):5.1f} s  "
                  f"{res.get('reason', '')[:110]}", flush=True)
            results.append(res)
    ok = [r for r in results if succeeded(r)]
    table = {}
    for name in ("handle pose", *(n for n, _ in SUB_TASKS)):
        rows = [sub_tasks(r)[name] for r in results]
        table[name] = {"done": sum(r["done"] for r in rows),
                       "first_attempt": sum(r["first"] for r in rows)}
    report = {
        "world": args.world or "worlds/door.yaml",
        "seeds": len(results), "successes": len(ok),
        "success_rate": round(len(ok) / max(1, len(results)), 3),
        "sim_s_median": _median([r["sim_s"] for r in results if "sim_s" in r], 2),
        "wall_s_median": _median([r["wall_s"] for r in results if "wall_s" in r], 2),
        "door_angle_deg_median": _median([
            r["measures"]["door_angle_deg"] for r in results
            if "door_angle_deg" in (r.get("measures") or {})], 1),
        "door_max_angle_deg": angle_spread(results),
        "infeasible_from_here": [{"seed": r["seed"], **r["infeasible_from_here"]}
                                 for r in results if r.get("infeasible_from_here")],
        "sub_tasks": table,
        "failures": [{"seed": r["seed"], "outcome": r.get("outcome"),
                      "reason": r.get("reason", "") or "; ".join(
                          (r.get("safety") or {}).get("violations") or [])}
                     for r in results if r not in ok],
        "runs": [{"seed": r["seed"], "outcome": r.get("outcome"), "sim_s": r.get("sim_s"),
                  "wall_s": r.get("wall_s"), "measures": r.get("measures", {}),
                  "sub_tasks": sub_tasks(r)} for r in results],
    }
    print("\nsub-task      done  first attempt")
    for name, row in table.items():
        n = len(results)
        print(f"{name:12s} {row['done']:4d}/{n} {row['first_attempt']:4d}/{n}")
    print(f"\nsuccess {len(ok)}/{len(results)} ({100 * report['success_rate']:.0f}%), median sim "
          f"{report['sim_s_median']} s, median wall {report['wall_s_median']} s")
    spread = report["door_max_angle_deg"]
    print(f"door's greatest opening (deg): {spread}")
    infeasible = report["infeasible_from_here"]
    print(f"infeasible from here: {len(infeasible)}"
          + "".join(f"\n  seed {r['seed']}: the hand {r['shortfall_m']:.2f} m short ({r['skill']})"
                    for r in infeasible))
    results_file = Path(args.results)
    results_file.parent.mkdir(parents=True, exist_ok=True)
    results_file.write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
