"""Campaign throughput: core-seconds per trial, and the time a 1000-trial campaign would take.

    python benchmarks/campaign_throughput.py --trials 40 --workers 2 [--launch exec fork]
        [--faults faults/standard.yaml] [--seed 40000] [--task "open the door"]

Runs one ``adl-exec campaign`` per launch mode on the same seeds (``exec``: a new interpreter
per trial, as before; ``fork``: trials forked from a server that imported the project once)
and reports, per mode: wall time, trials per hour, CPU seconds per trial (user + system of
the trial's process: median, mean, total; the fork server's one-time imports are not in it),
and the projection for ``--project`` trials on ``--cores`` cores: trials x mean CPU s /
cores (CPU-bound; a loaded machine is slower).  It also checks that both modes gave every
seed the same outcome and sim time.  Results to benchmarks/results/campaign_throughput.json
(or ``--out``).  A campaign that fails is a recorded failure, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def run_campaign(task: str, trials: int, workers: int, faults: str, seed: int, launch: str,
                 out: Path) -> dict[str, Any]:
    cmd = [sys.executable, "-m", "adl_exec.cli", "campaign", task, "--trials", str(trials),
           "--workers", str(workers), "--faults", faults, "--seed", str(seed), "--out",
           str(out), "--launch", launch]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT,
                              timeout=600 * trials)
        report = json.loads((out / "campaign.json").read_text())
    except (OSError, ValueError, subprocess.SubprocessError) as exc:
        return {"launch": launch, "error": f"{type(exc).__name__}: {exc}"}
    wall = time.perf_counter() - t0
    cpus = [r["cpu_s"] for r in report["runs"] if r.get("cpu_s") is not None]
    sims = [r["sim_s"] for r in report["runs"] if r.get("sim_s")]
    mean_cpu = statistics.fmean(cpus) if cpus else None
    return {"launch": launch, "exit": proc.returncode, "trials": report["trials"],
            "outcomes": report["outcomes"], "wall_s": round(wall, 1),
            "trials_per_hour": round(3600 * report["trials"] / wall, 1),
            "cpu_s_per_trial": {"median": round(statistics.median(cpus), 2) if cpus else None,
                                "mean": round(mean_cpu, 2) if mean_cpu else None,
                                "total": round(sum(cpus), 1), "n": len(cpus)},
            "sim_s_total": round(sum(sims), 1),
            "sim_per_cpu": round(sum(sims) / sum(cpus), 2) if cpus else None,
            "per_seed": {r["seed"]: [r["outcome"], r.get("sim_s")] for r in report["runs"]}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--task", default="open the door")
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--faults", default=str(ROOT / "faults" / "standard.yaml"))
    ap.add_argument("--seed", type=int, default=40000)
    ap.add_argument("--launch", nargs="+", default=["exec", "fork"], choices=["exec", "fork"])
    ap.add_argument("--project", type=int, default=1000, help="trials to project the time of")
    ap.add_argument("--cores", type=int, default=2, help="cores to project them on")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" /
                                         "campaign_throughput.json"))
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory(prefix="campaign_throughput-") as tmp:
        for launch in args.launch:
            row = run_campaign(args.task, args.trials, args.workers, args.faults, args.seed,
                               launch, Path(tmp) / launch)
            if "error" not in row and row["cpu_s_per_trial"]["mean"]:
                hours = args.project * row["cpu_s_per_trial"]["mean"] / args.cores / 3600
                row["projected_h"] = {"trials": args.project, "cores": args.cores,
                                      "hours": round(hours, 2)}
            rows.append(row)
            if "error" in row:
                print(f"{launch}: FAILED {row['error']}")
                continue
            c = row["cpu_s_per_trial"]
            print(f"{launch}: {row['trials']} trials in {row['wall_s']} s wall "
                  f"({row['trials_per_hour']}/h), CPU per trial median {c['median']} s, mean "
                  f"{c['mean']} s; sim/CPU {row['sim_per_cpu']}x; {args.project} trials on "
                  f"{args.cores} cores: ~{row.get('projected_h', {}).get('hours')} h; "
                  f"outcomes {row['outcomes']}")
    good = [r for r in rows if "error" not in r]
    same = None
    if len(good) == 2:
        same = good[0]["per_seed"] == good[1]["per_seed"]
        print(f"same outcome and sim time for every seed in both modes: {same}")
    result = {"task": args.task, "faults": args.faults, "seed_base": args.seed,
              "workers": args.workers, "modes": rows, "same_per_seed": same,
              "load_average_at_end": list(os.getloadavg())}
    try:
        Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
        print(f"wrote {args.out}")
    except OSError as exc:
        print(f"could not write {args.out}: {exc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
