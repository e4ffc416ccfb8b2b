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


def summarise(folder: Path) -> dict:
    camp = json.loads((folder / "campaign.json").read_text())
    trials = [trial_info(r) for r in sorted(camp["runs"], key=lambda r: r["seed"])]
    n = len(trials)
    outcomes = Counter(t["outcome"] for t in trials)
    plan_s = [s for t in trials for s in t["plan_s"]]
    return {"task": camp["task"], "trials": n, "outcomes": dict(outcomes),
            "success_or_recovered": outcomes["success"] + outcomes["recovered"],
            "replans_per_trial_mean": round(sum(t["replans"] for t in trials) / n, 3),
            "replans_per_trial_max": max(t["replans"] for t in trials),
            "plan_s_median": round(statistics.median(plan_s), 4) if plan_s else None,
            "plan_s_max": round(max(plan_s), 4) if plan_s else None,
            "per_trial": trials}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("hand", help="campaign folder of the hand-written tree")
    ap.add_argument("plan", help="campaign folder of the plan: tree")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" /
                                         "planning_campaign.json"))
    args = ap.parse_args()
    hand, plan = summarise(Path(args.hand)), summarise(Path(args.plan))
    for h, p in zip(hand["per_trial"], plan["per_trial"], strict=True):
        print(f"seed {h['seed']}: {h['faults']}: hand {h['outcome']}, plan {p['outcome']} "
              f"({p['replans']} replans)")
    for s in (hand, plan):
        print(f"{s['task']}: {s['outcomes']}, success+recovered {s['success_or_recovered']}/"
              f"{s['trials']}, replans/trial {s['replans_per_trial_mean']}")
    Path(args.out).write_text(json.dumps({"hand": hand, "plan": plan}, indent=2) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
