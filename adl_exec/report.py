"""Write a campaign's results: campaign.json, trials.csv, subtasks.csv, report.md and a plot.

The Markdown table follows the thesis' Tables 6.1/6.2 (per sub-task: attempts, successes,
rate), followed by the outcome classes and the stop latency.  The plot (success rate per
sub-task, median time per action) needs matplotlib; without it the report says so.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

from adl_exec.outcome import OUTCOMES


def _plot(report: dict[str, Any], path: Path) -> bool:
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    names = list(report["subtasks"])
    rates = [report["subtasks"][n]["success_rate"] * 100 for n in names]
    times = [report["subtasks"][n]["sim_s_median"] or 0.0 for n in names]
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    a.bar(names, rates, color="#4a8")
    a.set_ylabel("success per attempt (%)")
    a.set_ylim(0, 105)
    a.set_title("success per sub-task")
    b.bar(names, times, color="#48a")
    b.set_ylabel("median sim time (s)")
    b.set_title("time per action (successful attempts)")
    for ax in (a, b):
        ax.tick_params(axis="x", rotation=30)
    fig.suptitle(f"{report['task']}: {report['trials']} trials")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def markdown(report: dict[str, Any], plot: str | None) -> str:
    lines = [f"# Campaign: {report['task']}", "",
             f"{report['trials']} trials, seeds {report['seed_base']}–"
             f"{report['seed_base'] + report['trials'] - 1}, faults "
             f"`{report.get('faults_file') or 'none'}`, {report.get('workers')} workers "
             f"({report.get('backend')}), {report['wall_s']} s wall.", "",
             "## Sub-tasks (as in the thesis' Tables 6.1/6.2)", "",
             "| sub-task | attempts | successes | rate | median sim s | median wall s |",
             "|---|---:|---:|---:|---:|---:|"]
    for name, s in report["subtasks"].items():
        lines.append(f"| {name} | {s['attempts']} | {s['successes']} | "
                     f"{100 * s['success_rate']:.0f}% | {s['sim_s_median']} | "
                     f"{s['wall_s_median']} |")
    lines += ["", "## Outcomes", "", "| outcome | runs |", "|---|---:|"]
    for k in OUTCOMES:
        lines.append(f"| {k} | {report['outcomes'].get(k, 0)} |")
    lat = report["stop_latency_s"]
    lines += ["", f"Defects (unsafe + crash + hang): **{report['defects']}**.", "",
              f"Stop latency (stop command → arm at standstill, sim time) over {lat['n']} "
              f"stops: median {lat['median']} s, max {lat['max']} s.", "",
              "## Faults injected", "", "| fault | times |", "|---|---:|"]
    for k, v in report["faults_injected"].items():
        lines.append(f"| {k} | {v} |")
    lines += ["", f"![sub-task plot]({plot})" if plot else "_(no plot: matplotlib missing)_",
              ""]
    bad = [r for r in report["runs"] if r["outcome"] not in ("success", "recovered")]
    if bad:
        lines += ["## Runs that did not succeed", "", "| trial | seed | outcome | reason |",
                  "|---:|---:|---|---|"]
        for r in bad:
            lines.append(f"| {r['trial']} | {r['seed']} | {r['outcome']} | "
                         f"{str(r['reason'])[:160].replace('|', '/')} |")
        lines.append("")
    return "\n".join(lines)


def write_reports(report: dict[str, Any], out: Path) -> None:
    (out / "campaign.json").write_text(json.dumps(report, indent=1, default=str) + "\n")
    with (out / "trials.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["trial", "seed", "outcome", "success", "faults", "sim_s", "wall_s",
                    "door_angle_deg", "stop_latency_s", "reason", "out_dir"])
        for r in report["runs"]:
            w.writerow([r["trial"], r["seed"], r["outcome"], r["success"],
                        ";".join(f"{k}x{v}" for k, v in r["faults"].items()), r["sim_s"],
                        r["wall_s"], r["door_angle_deg"], r["stop_latency_s"], r["reason"],
                        r["out_dir"]])
    with (out / "subtasks.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["subtask", "attempts", "successes", "success_rate", "sim_s_median",
                    "wall_s_median"])
        for name, s in report["subtasks"].items():
            w.writerow([name, s["attempts"], s["successes"], s["success_rate"],
                        s["sim_s_median"], s["wall_s_median"]])
    plot = "subtasks.png" if _plot(report, out / "subtasks.png") else None
    (out / "report.md").write_text(markdown(report, plot))
