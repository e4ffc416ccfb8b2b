"""One seed of a task as ``adl-exec run ... --json`` in a fresh process, for the seed sweeps.

A fresh process per seed replays the command line exactly (OMPL's random generator is
process-wide).  A run that times out, crashes or prints no summary is a recorded failure
(outcome ``crash``, with the reason), never an exception.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def parse_seeds(text: str) -> list[int]:
    """Seeds from ``200-249`` or ``1,5,7-9``."""
    seeds: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.strip().partition("-")
        seeds.extend(range(int(lo), int(hi or lo) + 1))
    return seeds


def run_seed(task: str, seed: int, out: Path, world: str | None = None,
             timeout: float = 900.0, extra: tuple[str, ...] = ()) -> dict:
    """The run's summary (plus ``exit``), or a crash record; ``extra``: more ``run`` options."""
    cmd = [sys.executable, "-m", "adl_exec.cli", "run", task, "--seed", str(seed), "--out",
           str(out), "--json", *extra] + (["--world", world] if world else [])
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=timeout)
        lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
        if not lines:
            return {"seed": seed, "success": False, "outcome": "crash",
                    "reason": (proc.stderr or proc.stdout)[-300:], "exit": proc.returncode}
        summary = json.loads(lines[-1])
    except (subprocess.SubprocessError, OSError, ValueError) as err:
        return {"seed": seed, "success": False, "outcome": "crash",
                "reason": f"benchmark error: {type(err).__name__}: {err}"[-300:], "exit": None}
    summary["exit"] = proc.returncode
    summary.setdefault("seed", seed)
    return summary
