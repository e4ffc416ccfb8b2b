"""Articulated tasks end to end, as `adl-exec run` runs them (a fresh process per run, as the
door task's tests do): the trees and worlds alone make the task; the evaluator's measures
(ground truth, which no skill sees) say the drawer went out >= 75 % of its travel, or back
within 2 cm, and came to rest."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from sim_helpers import ROOT


def run(command: str, seed: int, tmp_path) -> dict:
    out = tmp_path / f"seed{seed}"
    cmd = [sys.executable, "-m", "adl_exec.cli", "run", command, "--seed", str(seed),
           "--out", str(out), "--quiet", "--json"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert (out / "summary.json").exists(), f"{' '.join(cmd)}\n{proc.stderr[-2000:]}"
    return json.loads((out / "summary.json").read_text())


@pytest.mark.slow
def test_the_drawer_opens_by_three_quarters_of_its_travel(tmp_path):
    s = run("open the drawer", 3, tmp_path)
    assert s["success"], s["reason"]
    m = s["measures"]
    assert m["travel_fraction"]["top_drawer"] >= 0.75, m
    assert m["travel_fraction"]["bottom_drawer"] < 0.02, m      # the other one stays shut
    assert m["at_rest"] is True
    names = [a["name"].split("(")[0] for a in s["actions"]]
    assert names[:2] == ["grasp", "openArticulated"] and names[-1] == "moveTo", names
    assert s["safety"]["violations"] == []


@pytest.mark.slow
def test_the_open_drawer_is_closed(tmp_path):
    s = run("close the drawer", 2, tmp_path)
    assert s["success"], s["reason"]
    m = s["measures"]
    assert m["top_drawer_max_travel_m"] > 0.1                    # it started open
    assert abs(m["top_drawer_travel_m"]) <= 0.02 and m["at_rest"] is True, m
