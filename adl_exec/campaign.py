"""Campaigns: many seeded trials of one task with faults, in parallel processes, and their tables.

Each trial is an ordinary ``adl-exec run`` in its own process (so a crash, a segfault or a hang
takes only that trial down), with seed ``base + i`` and the campaign's fault file (a ``pick:
one`` file draws each trial's fault from that seed, so any trial replays alone with the same
command).  A trial that outlives ``trial_timeout`` is killed and counted as ``hang``; one that
leaves no summary is a ``crash``.  Trials run on a local process pool or, with
``backend="ray"``, as Ray tasks (adl_exec/campaign_ray.py; Ray is an optional extra, imported
only then).  Every finished trial is appended at once to ``results.jsonl`` in the campaign's
folder, so a campaign that dies keeps what it ran and ``resume=True`` runs only the rest.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any, TextIO

from adl_exec.confine import ENV_ALLOW
from adl_exec.outcome import OUTCOMES

# Environment a trial's process gets from the campaign's driver, whatever runs it: a Ray worker
# sets OMP_NUM_THREADS=1 (and others) for its tasks, which a trial replayed from a shell would
# not have.  A key the driver has is passed on; a key it has not is removed in the trial.
PASSED_ENV = (ENV_ALLOW, "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
              "PYTHONHASHSEED", "ADL_EXEC_DEBUG")
RESULTS_FILE = "results.jsonl"


@dataclass(frozen=True)
class Trial:
    index: int
    seed: int
    tree: str
    out: str
    faults: str | None
    timeout_s: float
    cwd: str
    env: tuple[tuple[str, str | None], ...] = ()   # PASSED_ENV as the driver has it (None: unset)
    launch: str = "fork"     # "fork": from the preloaded fork server; "exec": a new interpreter


def driver_env() -> tuple[tuple[str, str | None], ...]:
    """The PASSED_ENV keys as this process has them (None: not set)."""
    return tuple((k, os.environ.get(k)) for k in PASSED_ENV)


def _child_env(trial: Trial) -> dict[str, str]:
    env = dict(os.environ)
    for key, value in trial.env:
        if value is None:
            env.pop(key, None)
        else:
            env[key] = value
    return env


def _launch(trial: Trial, args: list[str]) -> tuple[int | None, str, float | None]:
    """Run ``adl-exec args`` for the trial, its output to ``trial.log`` in its folder:
    (exit code, or None when killed at the timeout; the output's tail; the trial process's
    CPU seconds, user + system, when known)."""
    log = Path(trial.out) / "trial.log"
    if trial.launch == "fork":
        from adl_exec.campaign_fork import run_forked
        code, cpu = run_forked(args, trial.cwd, trial.env, str(log), trial.timeout_s)
    else:
        code, cpu = _run_exec(trial, args, log)
    try:
        return code, log.read_text(errors="replace")[-300:], cpu
    except OSError:
        return code, "", cpu


def _run_exec(trial: Trial, args: list[str], log: Path) -> tuple[int | None, float | None]:
    """A new interpreter for the trial; (exit code or None on timeout, its CPU seconds)."""
    log.parent.mkdir(parents=True, exist_ok=True)
    with log.open("wb") as out:
        proc = subprocess.Popen([sys.executable, "-m", "adl_exec.cli", *args], stdout=out,
                                stderr=subprocess.STDOUT, cwd=trial.cwd,
                                env=_child_env(trial))
    t_end = time.monotonic() + trial.timeout_s
    while True:      # os.wait4, not proc.wait: it also gives the child's resource usage
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            proc.returncode = os.waitstatus_to_exitcode(status)
            return proc.returncode, usage.ru_utime + usage.ru_stime
        if time.monotonic() >= t_end:
            proc.kill()
            proc.wait()
            return None, None
        time.sleep(0.05)


def run_trial(trial: Trial) -> dict[str, Any]:
    """Run one trial in a child process; its summary (or a crash/hang stand-in), with its
    perception calls read where the trial ran (a Ray node need not share the driver's disk)."""
    args = ["run", trial.tree, "--seed", str(trial.seed), "--out", trial.out, "--quiet",
            "--json"]
    if trial.faults:
        args += ["--faults", trial.faults]
    t0 = time.perf_counter()
    base = {"trial": trial.index, "seed": trial.seed, "out_dir": trial.out, "success": False,
            "actions": [], "measures": {}, "faults": {"counts": {}}, "stop": None}
    code, tail, cpu = _launch(trial, args)
    if code is None:
        return {**base, "outcome": "hang", "wall_s": round(time.perf_counter() - t0, 2),
                "reason": f"trial killed after {trial.timeout_s:g} s (wall)"}
    summary_path = Path(trial.out) / "summary.json"
    try:
        summary = json.loads(summary_path.read_text())
    except (OSError, ValueError):
        return {**base, "outcome": "crash", "wall_s": round(time.perf_counter() - t0, 2),
                "reason": f"no summary (exit {code}): {tail}"}
    summary["trial"] = trial.index
    summary["exit"] = code
    summary["cpu_s"] = None if cpu is None else round(cpu, 2)
    summary["perception"] = _perception_calls(trial.out)
    if code < 0 and summary.get("outcome") not in OUTCOMES:
        summary["outcome"] = "crash"
    return summary


def _perception_calls(out_dir: str) -> list[dict[str, Any]]:
    """detect_handle calls of one trial (perception is a sub-task of the thesis' tables)."""
    calls: list[dict[str, Any]] = []
    path = Path(out_dir) / "events.jsonl"
    if not path.is_file():
        return calls
    for line in path.read_text(errors="replace").splitlines():
        try:
            e = json.loads(line)
        except ValueError:
            continue
        if e.get("kind") == "skill_call" and str(e.get("skill", "")).startswith("detect"):
            calls.append({"name": "perceive", "status": e.get("status"),
                          "sim_s": e.get("sim_s", 0.0), "wall_s": e.get("wall_s", 0.0)})
    return calls


def _median(xs: list[float]) -> float | None:
    return round(statistics.median(xs), 4) if xs else None


def aggregate(task: str, results: list[dict[str, Any]], faults_file: str | None,
              seed_base: int, wall_s: float) -> dict[str, Any]:
    """The campaign's tables: outcomes, per sub-task attempts/successes/times, stop latency."""
    outcomes = Counter({k: 0 for k in OUTCOMES})
    outcomes.update(r.get("outcome", "crash") for r in results)
    subtasks: dict[str, dict[str, Any]] = {}
    for r in results:
        seen = r["perception"] if "perception" in r else _perception_calls(r.get("out_dir", ""))
        for a in [*seen, *r.get("actions", [])]:
            name = str(a.get("name", "?")).split("(")[0]
            s = subtasks.setdefault(name, {"attempts": 0, "successes": 0, "sim_s": [],
                                           "wall_s": []})
            s["attempts"] += 1
            if a.get("status") == "success":
                s["successes"] += 1
                s["sim_s"].append(float(a.get("sim_s") or 0.0))
                s["wall_s"].append(float(a.get("wall_s") or 0.0))
    table = {name: {"attempts": s["attempts"], "successes": s["successes"],
                    "success_rate": round(s["successes"] / s["attempts"], 3),
                    "sim_s_median": _median(s["sim_s"]), "wall_s_median": _median(s["wall_s"])}
             for name, s in subtasks.items()}
    latencies = [float(r["stop"]["latency_s"]) for r in results
                 if isinstance(r.get("stop"), dict) and r["stop"].get("latency_s") is not None]
    cpus = [float(r["cpu_s"]) for r in results if r.get("cpu_s") is not None]
    injected: Counter = Counter()
    for r in results:
        injected.update((r.get("faults") or {}).get("counts") or {})
    return {
        "task": task, "trials": len(results), "seed_base": seed_base, "faults_file": faults_file,
        "outcomes": dict(outcomes), "defects": sum(outcomes[k] for k in ("unsafe", "crash",
                                                                          "hang")),
        "subtasks": table,
        "stop_latency_s": {"median": _median(latencies),
                           "max": round(max(latencies), 4) if latencies else None,
                           "n": len(latencies)},
        "faults_injected": dict(sorted(injected.items())),
        "wall_s": round(wall_s, 1),
        "trial_cpu_s": {"median": _median(cpus), "total": round(sum(cpus), 1), "n": len(cpus)},
        "runs": [{"trial": r.get("trial"), "seed": r.get("seed"), "outcome": r.get("outcome"),
                  "success": r.get("success"), "reason": r.get("reason", ""),
                  "faults": (r.get("faults") or {}).get("counts") or {},
                  "sim_s": r.get("sim_s"), "wall_s": r.get("wall_s"), "cpu_s": r.get("cpu_s"),
                  "door_angle_deg": (r.get("measures") or {}).get("door_angle_deg"),
                  "stop_latency_s": (r.get("stop") or {}).get("latency_s"),
                  "out_dir": r.get("out_dir")} for r in sorted(results,
                                                                key=lambda r: r.get("trial", 0))],
    }


class Progress:
    """A tqdm progress bar with the outcome counts so far (on a pipe tqdm writes plain lines)."""

    def __init__(self, total: int, stream: TextIO | None, done: int = 0) -> None:
        from tqdm import tqdm
        self.counts: Counter = Counter()
        self.bar = (tqdm(total=total, initial=done, file=stream, unit="trial", smoothing=0.1,
                         dynamic_ncols=True, mininterval=0.5) if stream is not None else None)

    def update(self, result: dict[str, Any]) -> None:
        self.counts[result.get("outcome", "?")] += 1
        if self.bar is not None:
            self.bar.set_postfix_str(" ".join(f"{k} {v}" for k, v in
                                              sorted(self.counts.items())), refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


class ResultLog:
    """``results.jsonl``: one line per finished trial, written and flushed as it finishes."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def done(self) -> dict[int, dict[str, Any]]:
        """Trials already recorded (by index); a torn last line (a crash mid-write) is
        ignored and that trial runs again."""
        found: dict[int, dict[str, Any]] = {}
        if self.path.is_file():
            for line in self.path.read_text(errors="replace").splitlines():
                try:
                    r = json.loads(line)
                except ValueError:
                    continue
                if isinstance(r, dict) and isinstance(r.get("trial"), int):
                    found[r["trial"]] = r
        return found

    def append(self, result: dict[str, Any]) -> None:
        with self.path.open("a") as f:
            f.write(json.dumps(result, default=str) + "\n")
            f.flush()
            os.fsync(f.fileno())


def _run_local(trials: list[Trial], workers: int, on_done: Callable[[dict], None],
               address: str | None = None) -> list[dict]:
    results = []
    with ThreadPoolExecutor(max(1, workers)) as pool:   # threads that each wait on a process
        for fut in as_completed([pool.submit(run_trial, t) for t in trials]):
            res = fut.result()
            results.append(res)
            on_done(res)
    return results


def run_campaign(tree: str | Path, task: str, trials: int, faults_file: str | None = None,
                 workers: int = 2, seed_base: int = 0, out_dir: str | Path | None = None,
                 backend: str = "local", trial_timeout_s: float = 600.0,
                 progress: TextIO | None = sys.stderr, cwd: str | Path = ".",
                 address: str | None = None, resume: bool = False,
                 launch: str = "fork") -> dict[str, Any]:
    """Run the campaign and write campaign.json, CSVs and report.md into its folder.

    ``address``: a Ray cluster to join (else ``RAY_ADDRESS``, else a local one of ``workers``
    CPUs is started); ``resume``: keep the trials ``results.jsonl`` already holds (same
    seeds) and run only the others; ``launch``: "fork" (trials forked from a server that
    imported the project once, adl_exec/campaign_fork.py) or "exec" (a new interpreter each)."""
    from adl_exec.report import write_reports
    if trials < 1:
        raise ValueError("a campaign needs at least one trial")
    if backend not in ("local", "ray"):
        raise ValueError(f"unknown campaign backend {backend!r} (expected local or ray)")
    if launch not in ("fork", "exec"):
        raise ValueError(f"unknown trial launch {launch!r} (expected fork or exec)")
    if address and backend != "ray":
        raise ValueError("--address names a Ray cluster: it needs --backend ray")
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    out = Path(out_dir) if out_dir else Path("runs") / f"campaign-{task}-{stamp}"
    out.mkdir(parents=True, exist_ok=True)
    env = driver_env()
    plan = [Trial(i, seed_base + i, str(Path(tree).resolve()),
                  str((out / f"trial-{i:04d}-seed{seed_base + i}").resolve()),
                  str(Path(faults_file).resolve()) if faults_file else None, trial_timeout_s,
                  str(Path(cwd).resolve()), env, launch) for i in range(trials)]
    log = ResultLog(out / RESULTS_FILE)
    kept = {i: r for i, r in log.done().items()
            if i < trials and r.get("seed") == seed_base + i} if resume else {}
    if not resume and log.path.exists():
        log.path.unlink()
    todo = [t for t in plan if t.index not in kept]
    bar = Progress(trials, progress, done=len(kept))

    def on_done(result: dict[str, Any]) -> None:
        log.append(result)
        bar.update(result)

    t0 = time.perf_counter()
    if backend == "ray":
        from adl_exec.campaign_ray import run_ray
        runner: Callable[..., list[dict]] = run_ray
    else:
        runner = _run_local
    try:
        results = [*kept.values(), *(runner(todo, workers, on_done, address) if todo else [])]
    finally:
        bar.close()
    report = aggregate(task, results, faults_file, seed_base, time.perf_counter() - t0)
    report["workers"], report["backend"], report["out_dir"] = workers, backend, str(out)
    report["launch"] = launch
    report["resumed_trials"] = len(kept)
    write_reports(report, out)
    return report
