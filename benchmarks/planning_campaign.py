"""Compare two door campaigns on the same seeds: the hand-written tree vs the plan: node.

Reads each campaign's campaign.json and, per trial, its events.jsonl (replans, plans).
Writes benchmarks/results/planning_campaign.json and prints one line per seed.

    adl-exec campaign trees/open_door.yaml --trials 20 --faults faults/standard.yaml \\
        --seed 9500 --out runs/camp-hand
    adl-exec campaign trees/open_door_planned.yaml --trials 20 --faults faults/standard.yaml \\
        --seed 9500 --out runs/camp-plan
    python benchmarks/planning_campaign.py runs/camp-hand runs/camp-plan
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def trial_info(run: dict) -> dict:
    events = Path(run["out_dir"]) / "events.jsonl"
    kinds = Counter()
    plan_s = []
    if events.is_file():
        for line in events.read_text().splitlines():
            try:
                e = json.loads(line)
            except json.JSONDecodeError:
                continue
            kinds[e["kind"]] += 1
            if e["kind"] == "plan" and "plan_s" in e:
                plan_s.append(e["plan_s"])
    fired = sorted(run.get("faults") or {})      # fault name -> times it fired
    return {"seed": run["seed"], "outcome": run["outcome"], "faults": fired,
            "door_angle_deg": run.get("door_angle_deg"), "replans": kinds["replan"],
            "plans": kinds["plan"], "plan_s": plan_s, "reason": run.get("reason", "")[:160]}


def scored_trial(run: dict) -> dict:
    """``trial_info``, or the trial recorded as unscored with the reason (never raised)."""
    try:
        return trial_info(run)
    except Exception as err:  # noqa: BLE001 - every trial is scored
        return {"seed": run.get("seed"), "outcome": "unscored", "faults": [],
                "door_angle_deg": None, "replans": 0, "plans": 0, "plan_s": [],
                "reason": f"benchmark error: {type(err).__name__}: {err}"[:160]}


def summarise(folder: Path) -> dict:
    camp = json.loads((folder / "campaign.json").read_text())
    trials = [scored_trial(r) for r in sorted(camp["runs"], key=lambda r: r.get("seed", -1))]
    n = max(1, len(trials))
    outcomes = Counter(t["outcome"] for t in trials)
    plan_s = [s for t in trials for s in t["plan_s"]]
    return {"task": camp["task"], "trials": n, "outcomes": dict(outcomes),
            "success_or_recovered": outcomes["success"] + outcomes["recovered"],
            "replans_per_trial_mean": round(sum(t["replans"] for t in trials) / n, 3),
            "replans_per_trial_max": max((t["replans"] for t in trials), default=0),
            "plan_s_median": round(statistics.median(plan_s), 4) if plan_s else None,
            "plan_s_max": round(max(plan_s), 4) if plan_s else None,
            "per_trial": trials}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("hand", help="campaign folder of the hand-written tree")
    ap.add_argument("plan", help="campaign folder of the plan: tree")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" /
                                         "planning_campaign.json"))
    args = ap.parse_args()
    try:
        hand, plan = summarise(Path(args.hand)), summarise(Path(args.plan))
    except (OSError, ValueError, KeyError) as err:
        print(f"cannot read a campaign folder: {type(err).__name__}: {err}", file=sys.stderr)
        return 2
    by_seed = {p["seed"]: p for p in plan["per_trial"]}
    for h in hand["per_trial"]:
        p = by_seed.get(h["seed"], {"outcome": "not run", "replans": 0})
        print(f"seed {h['seed']}: {h['faults']}: hand {h['outcome']}, plan {p['outcome']} "
              f"({p['replans']} replans)")
    for s in (hand, plan):
        print(f"{s['task']}: {s['outcomes']}, success+recovered {s['success_or_recovered']}/"
              f"{s['trials']}, replans/trial {s['replans_per_trial_mean']}")
    Path(args.out).write_text(json.dumps({"hand": hand, "plan": plan}, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
