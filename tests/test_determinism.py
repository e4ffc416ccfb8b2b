"""A seed replays: two runs of one seed, each in a fresh process, log the same events.

Everything random is drawn from the run's seed (the world's draws, OMPL, the skills' rng,
perception's RANSAC), so the event logs agree but for what the wall clock measures (event
times, durations of perception and planning calls) and py_trees' random node ids.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

from sim_helpers import ROOT

UUID = re.compile(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}")
WALL_KEYS = {"t_wall", "wall_s"}
WALL_SUFFIXES = ("_ms", "detect_s", "sense_s")


def normalised(path: Path) -> list[dict]:
    """The events without wall-clock figures, node ids numbered in order of appearance."""
    ids: dict[str, str] = {}

    def clean(value):
        if isinstance(value, dict):
            return {k: clean(v) for k, v in value.items()
                    if k not in WALL_KEYS and not k.endswith(WALL_SUFFIXES)}
        if isinstance(value, list):
            return [clean(v) for v in value]
        if isinstance(value, str):
            return UUID.sub(lambda m: ids.setdefault(m.group(0), f"node{len(ids)}"), value)
        return value

    return [clean(json.loads(line)) for line in path.read_text().splitlines()]


def test_two_runs_of_one_seed_in_fresh_processes_log_the_same_events(tmp_path):
    runs = [subprocess.Popen([sys.executable, "-m", "adl_exec.cli", "run", "open the door",
                              "--seed", "5", "--out", str(tmp_path / name), "--quiet"],
                             cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
            for name in ("a", "b")]
    for proc in runs:
        _, err = proc.communicate(timeout=600)
        assert proc.returncode in (0, 1), err.decode()[-2000:]
    a, b = (normalised(tmp_path / name / "events.jsonl") for name in ("a", "b"))
    assert len(a) > 50
    for i, (ea, eb) in enumerate(zip(a, b, strict=False)):
        assert ea == eb, f"event {i} differs:\n{ea}\n{eb}"
    assert len(a) == len(b)
