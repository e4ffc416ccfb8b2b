"""Campaigns on Ray give the same trials as the local backend for the same seeds.

A 2-CPU local Ray cluster started by the campaign itself, and (slow) a running cluster joined
by ``--address``; each compared trial by trial with a local-backend campaign on the same seeds
and fault file (trials started as new interpreters or forked from the preloaded server):
outcome, success, faults drawn, sim time, stop latency, the actions' statuses and sim times,
and the per-sub-task table (attempts, successes, median sim time).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import ray
from sim_helpers import ROOT

from adl_exec import cli

# short trials (a stop during the approach, or later), drawn per seed; the slow test below
# runs the standard fault mix, whole door runs included
FAULTS = """pick: one
faults:
  - fault: user.stop
    at: {sim_time: 1.0}
  - fault: user.stop
    at: {sim_time: 2.5}
"""


def _campaign(tmp: Path, name: str, faults: Path, seed: int, trials: int, *extra: str) -> dict:
    out = tmp / name
    rc = cli.main(["campaign", "open the door", "--trials", str(trials), "--workers", "2",
                   "--faults", str(faults), "--seed", str(seed), "--out", str(out),
                   "--trees", str(ROOT / "trees"), *extra])
    assert rc in (0, 1), f"campaign {name} exited {rc}"
    return json.loads((out / "campaign.json").read_text())


def _trial(run: dict) -> tuple:
    """What must not depend on the backend: everything but wall times and paths."""
    summary = json.loads((Path(run["out_dir"]) / "summary.json").read_text())
    actions = [(a["name"], a["status"], a.get("sim_s")) for a in summary["actions"]]
    return (run["trial"], run["seed"], run["outcome"], run["success"], run["faults"],
            run["sim_s"], run["stop_latency_s"], run["door_angle_deg"], tuple(actions))


def _subtasks(report: dict) -> dict:
    return {k: {f: v for f, v in row.items() if f != "wall_s_median"}
            for k, row in report["subtasks"].items()}


def _same(a: dict, b: dict) -> None:
    assert a["trials"] == b["trials"] and a["outcomes"] == b["outcomes"]
    ta = [_trial(r) for r in a["runs"]]
    tb = [_trial(r) for r in b["runs"]]
    assert ta == tb
    assert _subtasks(a) == _subtasks(b)
    assert a["faults_injected"] == b["faults_injected"]
    assert a["stop_latency_s"] == b["stop_latency_s"]


def test_ray_local_cluster_matches_local_backend(tmp_path):
    faults = tmp_path / "mix.yaml"
    faults.write_text(FAULTS)
    # the local trials as new interpreters, the Ray ones forked from a preloaded server
    local = _campaign(tmp_path, "local", faults, 5, 2, "--launch", "exec")
    on_ray = _campaign(tmp_path, "ray", faults, 5, 2, "--backend", "ray")
    assert (local["launch"], on_ray["launch"]) == ("exec", "fork")
    assert not ray.is_initialized()     # the cluster the command started is gone again
    assert on_ray["backend"] == "ray" and local["backend"] == "local"
    _same(local, on_ray)
    assert local["outcomes"]["safe_stop"] == 2
    lines = (tmp_path / "ray" / "results.jsonl").read_text().splitlines()
    assert sorted(json.loads(x)["seed"] for x in lines) == [5, 6]


def test_resume_runs_only_the_missing_trials(tmp_path):
    faults = tmp_path / "stop.yaml"
    faults.write_text("faults:\n  - fault: user.stop\n    at: {sim_time: 1.0}\n")
    first = _campaign(tmp_path, "c", faults, 5, 1)
    log = tmp_path / "c" / "results.jsonl"
    log.write_text(log.read_text() + '{"trial": 1, "se')      # a write torn by a crash
    again = _campaign(tmp_path, "c", faults, 5, 2, "--resume")
    assert again["resumed_trials"] == 1 and again["trials"] == 2
    assert again["runs"][0]["sim_s"] == first["runs"][0]["sim_s"]
    assert [r["seed"] for r in again["runs"]] == [5, 6]


@pytest.mark.slow
def test_ray_address_joins_a_running_cluster(tmp_path):
    """A cluster this test starts; the campaign (another process) joins it by --address."""
    faults = ROOT / "faults" / "standard.yaml"
    local = _campaign(tmp_path, "local", faults, 30000, 4)
    ctx = ray.init(num_cpus=2, include_dashboard=False)
    try:
        address = ctx.address_info["gcs_address"]
        env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
        proc = subprocess.run(
            [sys.executable, "-m", "adl_exec.cli", "campaign", "open the door", "--trials", "4",
             "--faults", str(faults), "--seed", "30000", "--out", str(tmp_path / "joined"),
             "--backend", "ray", "--address", address, "--trees", str(ROOT / "trees")],
            capture_output=True, text=True, env=env, timeout=900)
        assert proc.returncode in (0, 1), proc.stderr[-2000:]
    finally:
        ray.shutdown()
    joined = json.loads((tmp_path / "joined" / "campaign.json").read_text())
    _same(local, joined)
