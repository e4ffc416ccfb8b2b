"""The monitor's cost and its update latency (issue 18).

For each seed of the door task: the run's wall time (summary.json ``wall_s``) without the
monitor, with ``--monitor`` and no page open, and with ``--monitor`` and the page open in
Chromium (Playwright, the system's binary); the order rotates per seed so drift in the
machine's load is shared.  Latency: for every status change (``tick_status``) the time from
its line in events.jsonl (``t_wall``) to the page drawing it (``window.__seen``, set at the
animation frame that paints it), median and 90th percentile over all changes.

    python benchmarks/monitor.py [--seeds 1-3] [--feeding-screenshot docs/monitor_feeding.png]

Also the CPU time (user + system) of the run's process and its monitor child.
Writes benchmarks/results/monitor.json.  Never crashes: a failed trial is recorded with its
error and the summary is computed from the others.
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
import traceback
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
MODES = ("plain", "monitor", "monitor+page")


def _seeds(text: str) -> list[int]:
    a, _, b = text.partition("-")
    return list(range(int(a), int(b or a) + 1))


def _cmd(task: str, seed: int, out: Path, monitor: bool, extra: list[str]) -> list[str]:
    return [sys.executable, "-m", "adl_exec.cli", "run", task, "--seed", str(seed), "--out",
            str(out), "--quiet", *(["--monitor"] if monitor else []), *extra]


class _Child:
    """A run's process, reaped once with its resource usage (CPU of it and its children)."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.proc, self.usage, self.code = proc, None, None

    def done(self, block: bool = False) -> bool:
        if self.usage is None:
            pid, status, usage = os.wait4(self.proc.pid, 0 if block else os.WNOHANG)
            if pid:
                self.usage, self.code = usage, os.waitstatus_to_exitcode(status)
                self.proc.returncode = self.code
        return self.usage is not None


def _watch(url: str, run: _Child, shot: Path | None,
           shot_when: str) -> tuple[list[tuple[int, float, float]], float]:
    """Open the page until the run ends: the wall times (s) each seq was drawn and received,
    and when the live stream opened."""
    from playwright.sync_api import sync_playwright
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1500, "height": 1150})
        page.goto(url)
        taken = shot is None
        while not run.done():
            if not taken and page.evaluate(shot_when):
                page.click("#tree .node.tip")          # its last skill call in the panel
                time.sleep(0.5)
                page.screenshot(path=str(shot))
                taken = True
            time.sleep(0.05)
        try:
            page.wait_for_function("document.getElementById('runstate').textContent"
                                   ".startsWith('ended')", timeout=5000)
        except Exception:
            pass
        seen = page.evaluate("window.__seen")
        recv = page.evaluate("window.__recv")
        opened = (page.evaluate("window.__connected") or 0) / 1000.0
        browser.close()
    return [(int(k), v / 1000.0, recv.get(k, v) / 1000.0) for k, v in seen.items()], opened


def trial(task: str, seed: int, mode: str, extra: list[str], shot: Path | None = None,
          shot_when: str = "false") -> dict[str, Any]:
    """One run in a fresh process; its wall time and, with a page, the update latencies."""
    rec: dict[str, Any] = {"task": task, "seed": seed, "mode": mode}
    try:
        with tempfile.TemporaryDirectory(prefix="adl-monitor-bench-") as tmp:
            out = Path(tmp) / "run"
            t0 = time.perf_counter()
            proc = subprocess.Popen(_cmd(task, seed, out, mode != "plain", extra), cwd=ROOT,
                                    stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                    text=True)
            seen: list[tuple[int, float, float]] = []
            opened = 0.0
            run = _Child(proc)
            if mode != "plain":
                assert proc.stdout is not None
                url = proc.stdout.readline().strip()
                if mode == "monitor+page":
                    seen, opened = _watch(url, run, shot, shot_when)
            run.done(block=True)            # CPU of the run and its monitor child
            assert run.usage is not None
            rec["process_s"] = round(time.perf_counter() - t0, 3)
            rec["cpu_s"] = round(run.usage.ru_utime + run.usage.ru_stime, 3)
            summary = json.loads((out / "summary.json").read_text())
            rec.update(outcome=summary["outcome"], wall_s=summary["wall_s"],
                       sim_s=summary["sim_s"])
            if seen:
                events = [json.loads(line) for line in
                          (out / "events.jsonl").read_text().splitlines()]
                written = {i: e["t_wall"] for i, e in enumerate(events)
                           if e.get("kind") == "tick_status"}
                # only changes written after the page's stream opened: earlier ones arrive
                # as history when it connects
                live = [(s, t, r) for s, t, r in seen if s in written and written[s] > opened]
                lat = [t - written[s] for s, t, _ in live]
                rec["latency_s"] = [round(x, 4) for x in lat]
                rec["stream_s"] = [round(r - written[s], 4) for s, _, r in live]
                rec["changes"] = len(written)
                rec["changes_live"] = len(lat)
    except Exception as exc:
        rec["error"] = f"{type(exc).__name__}: {exc}"
        rec["traceback"] = traceback.format_exc()
    return rec


def summarise(trials: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    ok = [t for t in trials if "error" not in t]
    for mode in MODES:
        walls = [t["wall_s"] for t in ok if t["mode"] == mode]
        cpus = [t["cpu_s"] for t in ok if t["mode"] == mode and "cpu_s" in t]
        out[mode] = {"n": len(walls), "wall_s_median": round(statistics.median(walls), 3)
                     if walls else None,
                     "cpu_s_median": round(statistics.median(cpus), 3) if cpus else None}
    base: dict[int, list[float]] = {}
    for t in ok:
        if t["mode"] == "plain":
            base.setdefault(t["seed"], []).append(t["wall_s"])
    plain = {seed: statistics.median(w) for seed, w in base.items()}
    for mode in MODES[1:]:        # each run against the median plain run of its seed
        ratios = [t["wall_s"] / plain[t["seed"]] for t in ok
                  if t["mode"] == mode and t["seed"] in plain and plain[t["seed"]] > 0]
        out[mode]["ratio_to_plain_median"] = round(statistics.median(ratios), 3) \
            if ratios else None
        out[mode]["ratios"] = [round(r, 3) for r in ratios]
    for key in ("latency_s", "stream_s"):   # to the page's paint / to the stream's arrival
        lat = sorted(x for t in ok for x in t.get(key, []))
        if lat:
            out[key] = {"n": len(lat), "median": round(statistics.median(lat), 4),
                        "p90": round(lat[int(0.9 * (len(lat) - 1))], 4),
                        "max": round(lat[-1], 4)}
    out["errors"] = [f"{t['mode']} seed {t['seed']}: {t['error']}" for t in trials
                     if "error" in t]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--task", default="open the door")
    ap.add_argument("--seeds", default="1-3")
    ap.add_argument("--repeats", type=int, default=1, help="runs of each mode per seed")
    ap.add_argument("--out", default=str(ROOT / "benchmarks/results/monitor.json"))
    ap.add_argument("--feeding-screenshot", metavar="PNG",
                    help="also run 'feed me' with the page open and save it during a bite")
    args = ap.parse_args(argv)
    trials: list[dict[str, Any]] = []
    try:
        rounds = [(r, s) for r in range(args.repeats) for s in _seeds(args.seeds)]
        for i, (_, seed) in enumerate(rounds):
            order = MODES[i % 3:] + MODES[:i % 3]
            for mode in order:
                rec = trial(args.task, seed, mode, [])
                print(json.dumps({k: v for k, v in rec.items()
                                  if k not in ("latency_s", "stream_s", "traceback")}),
                      flush=True)
                trials.append(rec)
        shot: dict[str, Any] | None = None
        if args.feeding_screenshot:
            when = ("document.getElementById('action').textContent.startsWith('feedUser') "
                    "&& document.querySelectorAll('#plots .plot').length >= 3 "
                    "&& !!document.getElementById('cam-perc').getAttribute('src')")
            shot = trial("feed me", 1, "monitor+page", ["--set", "bites=1"],
                         Path(args.feeding_screenshot), when)
            shot.pop("latency_s", None)
            shot.pop("stream_s", None)
            print(json.dumps({k: v for k, v in shot.items() if k != "traceback"}), flush=True)
        report = {"task": args.task, "seeds": _seeds(args.seeds), "repeats": args.repeats,
                  "load_avg_1min_at_end": round(os.getloadavg()[0], 2),
                  "summary": summarise(trials), "trials": trials, "feeding_screenshot": shot,
                  "when": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())}
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(report, indent=1) + "\n")
        print(json.dumps(report["summary"], indent=1))
    except Exception:
        traceback.print_exc()
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
