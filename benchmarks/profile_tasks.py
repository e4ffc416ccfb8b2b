"""Where a task's wall time goes: a sampling profile (py-spy) of one ``adl-exec run``.

    python benchmarks/profile_tasks.py                      # door seed 5 and feeding seed 201
    python benchmarks/profile_tasks.py --task "open the door" --seed 5 [--rate 200] [--plain]

Each task runs once in its own process under ``py-spy record`` (all threads, idle time left
out).  Every sample is put in a phase (imports, world build, perception, planning,
simulation, executive: by the project frames on its stack) and a kind (physics step, render,
contact query, other pybullet call: by the project source line its innermost frame is on;
project Python; libraries: numpy, open3d, OMPL...), and the table gives seconds per phase
and kind.  The ratio is the run's own
``sim_s / wall_s`` (summary.json; wall from the start of run_task, so imports and task
loading are not in it); the profiler slows the run a little, so ``--plain`` also times one
run without it, with the CPU time (all threads) of its imports and of the run itself: sim s
per CPU s of the run is how much faster than real time it is on one core of its own (wall
time on a machine others load is not).  Results go to
``benchmarks/results/profile_tasks.json`` (or ``--out``).  Never ends on a traceback: a run
or a profile that fails is a recorded failure with its reason.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_TASKS = [("open the door", 5), ("feed me", 201)]

PROJECT = (f"({ROOT}/skills/", f"({ROOT}/adl_exec/")
PHASES = [   # (phase, any frame containing one of these); the first that matches wins
    ("imports", ("_find_and_load (<frozen importlib._bootstrap>",)),
    ("world build", ("PybulletBackend.__init__ (",)),
    ("perception", (f"({ROOT}/skills/perception/",)),
    ("planning", (f"({ROOT}/skills/motion/", f"({ROOT}/skills/grasp",
                  f"({ROOT}/skills/feeding/")),
    ("simulation", (f"({ROOT}/skills/sim/",)),
    ("executive", (f"({ROOT}/adl_exec/", "/py_trees/")),
]
WAITING = ("Condition.wait", "Event.wait", "Thread.join", "SimpleQueue.get")
KINDS = [  # a word in the source line the innermost project frame is on -> kind
    ("stepSimulation", "physics step"),
    ("getCameraImage", "render"),
    ("getContactPoints", "contact query"),
    ("getClosestPoints", "contact query"),
    ("p.", "other pybullet call"),
]
_LINES: dict[str, list[str]] = {}


def _source_line(frame: str) -> str:
    """The source text of a sampled project frame ``fn (skills/x.py:12)``, '' if unknown."""
    loc = frame.rpartition(" (")[2].rstrip(")")
    path, _, line = loc.rpartition(":")
    if path not in _LINES:
        try:
            _LINES[path] = Path(path).read_text(errors="replace").splitlines()
        except OSError:
            _LINES[path] = []
    lines = _LINES[path]
    return lines[int(line) - 1] if line.isdigit() and 0 < int(line) <= len(lines) else ""


def classify(frames: list[str]) -> tuple[str, str]:
    """(phase, kind) of one sampled stack (outermost frame first): the phase by the project
    frames on it, the kind by its innermost frame (a library's, or the project line that
    calls pybullet)."""
    phase = "other"
    for name, marks in PHASES:
        if any(m in f for f in frames for m in marks):
            phase = name
            break
    leaf = frames[-1] if frames else ""
    if leaf.split(" (", 1)[0] in WAITING:
        return phase, "waiting"
    if not any(m in leaf for m in PROJECT):
        return phase, "libraries"
    text = _source_line(leaf)
    if "jobs.get()" in text:        # the skill worker thread, waiting for a call
        return phase, "waiting"
    kind = next((k for word, k in KINDS if word in text), "project python")
    return phase, kind


def breakdown(raw: Path, rate: float) -> dict[str, Any]:
    """Seconds per phase and kind, and the project functions most often on the stack."""
    table: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
    inclusive: dict[str, float] = defaultdict(float)
    total = waiting = 0.0
    for line in raw.read_text(errors="replace").splitlines():
        stack, _, count = line.rstrip().rpartition(" ")
        if not stack or not count.isdigit():
            continue
        seconds = int(count) / rate
        frames = stack.split(";")
        phase, kind = classify(frames)
        if kind == "waiting":
            waiting += seconds
            continue
        table[phase][kind] += seconds
        total += seconds
        for f in {f.rpartition(":")[0].replace(f"{ROOT}/", "") for f in frames
                  if any(m in f for m in PROJECT)}:
            inclusive[f] += seconds
    top = sorted(inclusive.items(), key=lambda kv: -kv[1])[:25]
    return {"sampled_s": round(total, 2), "waiting_s": round(waiting, 2),
            "phases": {p: {k: round(v, 2) for k, v in sorted(kinds.items(), key=lambda kv: -kv[1])}
                       for p, kinds in sorted(table.items(), key=lambda kv: -sum(kv[1].values()))},
            "top_project_frames_s": {f: round(s, 2) for f, s in top}}


# The plain run: imports first (the project and its plug-ins), then the run, with the CPU
# time of each (all threads of the process); the run's share is what one core needs.
TIMED_RUN = """
import json, sys, time
c0, w0 = time.process_time(), time.perf_counter()
from adl_exec import cli
try:
    import adl_exec.campaign_preload  # noqa: F401  (every plug-in, where it exists)
except ImportError:
    pass
c1, w1 = time.process_time(), time.perf_counter()
code = cli.main(["run", sys.argv[1], "--seed", sys.argv[2], "--quiet", "--out", sys.argv[3]])
c2, w2 = time.process_time(), time.perf_counter()
print("TIMES " + json.dumps({"import_cpu_s": c1 - c0, "import_wall_s": w1 - w0,
                            "run_cpu_s": c2 - c1, "run_process_wall_s": w2 - w1}))
"""


def run_task(task: str, seed: int, out: Path, profile: Path | None,
             rate: int) -> dict[str, Any]:
    """One run (under py-spy when ``profile``); its summary's times, or the failure."""
    if profile is None:
        cmd = [sys.executable, "-c", TIMED_RUN, task, str(seed), str(out)]
    else:
        spy = shutil.which("py-spy") or str(Path(sys.executable).with_name("py-spy"))
        cmd = [spy, "record", "--format", "raw", "--full-filenames", "-o", str(profile),
               "--rate", str(rate), "--", sys.executable, "-m", "adl_exec.cli", "run", task,
               "--seed", str(seed), "--quiet", "--out", str(out)]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=1800)
    except (OSError, subprocess.SubprocessError) as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}
    process_wall = time.perf_counter() - t0
    try:
        summary = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return {"error": f"no summary (exit {proc.returncode}): {proc.stderr[-400:]}"}
    sim, wall = float(summary.get("sim_s") or 0.0), float(summary.get("wall_s") or 0.0)
    rec: dict[str, Any] = {
        "outcome": summary.get("outcome"), "sim_s": sim, "run_wall_s": wall,
        "process_wall_s": round(process_wall, 2),
        "sim_per_wall": round(sim / wall, 2) if wall else None}
    times = [ln[6:] for ln in proc.stdout.splitlines() if ln.startswith("TIMES ")]
    if times:
        t = json.loads(times[-1])
        rec.update({k: round(v, 2) for k, v in t.items()})
        rec["sim_per_run_cpu"] = round(sim / t["run_cpu_s"], 2) if t["run_cpu_s"] else None
    return rec


def profile_one(task: str, seed: int, rate: int, plain: bool, keep: Path,
                profile_off: bool = False) -> dict[str, Any]:
    name = f"{task.replace(' ', '_')}-{seed}"
    rec: dict[str, Any] = {"task": task, "seed": seed}
    if plain:
        rec["plain"] = run_task(task, seed, keep / f"{name}-plain", None, rate)
        if profile_off:
            return rec
    raw = keep / f"{name}.raw"
    rec["profiled"] = run_task(task, seed, keep / f"{name}-prof", raw, rate)
    rec["raw"] = str(raw)
    try:
        rec["profile"] = breakdown(raw, rate)
    except OSError as exc:
        rec["profile"] = {"error": f"no profile ({exc}); is py-spy installed (pip install "
                          "py-spy) and may it trace child processes here?"}
    return rec


def show(rec: dict[str, Any]) -> None:
    print(f"\n== {rec['task']!r} seed {rec['seed']}")
    for label in ("plain", "profiled"):
        r = rec.get(label)
        if r is None:
            continue
        if "error" in r:
            print(f"  {label}: FAILED {r['error']}")
            continue
        print(f"  {label}: {r['outcome']}, sim {r['sim_s']:.1f} s, run wall {r['run_wall_s']:.2f}"
              f" s -> {r['sim_per_wall']}x real time; whole process {r['process_wall_s']:.1f} s")
        if "run_cpu_s" in r:
            print(f"    CPU: imports {r['import_cpu_s']:.2f} s, the run (task loading, world, "
                  f"task) {r['run_cpu_s']:.2f} s -> {r['sim_per_run_cpu']}x real time on one "
                  "core")
    prof = rec.get("profile")
    if not prof:
        return
    if "error" in prof:
        print(f"  profile: {prof['error']}")
        return
    print(f"  sampled {prof['sampled_s']} s (all threads; {prof['waiting_s']} s of threads "
          "waiting on a lock or queue left out):")
    for phase, kinds in prof["phases"].items():
        parts = ", ".join(f"{k} {v:.2f}" for k, v in kinds.items() if v >= 0.01)
        print(f"    {phase:<12} {sum(kinds.values()):6.2f} s  ({parts})")
    print("  project frames on the stack (inclusive s):")
    for f, s in list(prof["top_project_frames_s"].items())[:15]:
        print(f"    {s:6.2f}  {f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--task", help="a task phrase (default: the door and feeding runs)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rate", type=int, default=200, help="samples per second")
    ap.add_argument("--keep", help="folder for the runs and py-spy's raw stacks (default: "
                    "a temporary one, removed)")
    ap.add_argument("--plain", action="store_true", help="also time one run without py-spy "
                    "(CPU time of its imports and of the run)")
    ap.add_argument("--no-profile", action="store_true", help="only the --plain run")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "profile_tasks.json"))
    args = ap.parse_args(argv)
    tasks = [(args.task, args.seed)] if args.task else DEFAULT_TASKS
    records = []
    with tempfile.TemporaryDirectory(prefix="profile_tasks-") as tmp:
        keep = Path(args.keep or tmp)
        for task, seed in tasks:
            try:
                keep.mkdir(parents=True, exist_ok=True)
                rec = profile_one(task, seed, args.rate, args.plain or args.no_profile, keep,
                                  args.no_profile)
            except Exception as exc:  # noqa: BLE001 - a benchmark records, never crashes
                rec = {"task": task, "seed": seed, "error": f"{type(exc).__name__}: {exc}"}
                print(f"\n== {task!r} seed {seed}: FAILED {rec['error']}")
            else:
                show(rec)
            records.append(rec)
    try:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps({"runs": records}, indent=2) + "\n")
        print(f"\nwrote {args.out}")
    except OSError as exc:
        print(f"could not write {args.out}: {exc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
