"""Infeasible from here (issue 21): a failed run whose last failed action failed on a check
that found the task out of reach says so, with the shortfall -- unit rules, and a door placed
beyond the fixed Panda's reach, end to end."""

from __future__ import annotations

import json
import subprocess
import sys

import yaml
from sim_helpers import ROOT

from adl_exec.reach import infeasible_from_here, infeasible_reason, reach_record

REASON = "no grasp on the handle ...; the nearest grasp pose is 0.27 m beyond reach"


def test_a_check_without_a_shortfall_records_nothing():
    assert reach_record("isGraspPossible", "c", "r", {}, 1.0) is None
    assert reach_record("isGraspPossible", "c", "r", {"out_of_reach_m": True}, 1.0) is None
    rec = reach_record("isGraspPossible", "c", REASON, {"out_of_reach_m": 0.2652}, 1.0)
    assert rec is not None and rec["shortfall_m"] == 0.2652


def test_only_the_failure_that_ended_the_run_counts():
    rec = reach_record("isGraspPossible", "c", REASON, {"out_of_reach_m": 0.27}, 1.0)
    ended = [{"name": "grasp(...)", "status": "failure",
              "reason": f"check: isGraspPossible failed: {REASON}"}]
    assert infeasible_from_here(False, ended, [rec])["action"] == "grasp(...)"
    assert infeasible_from_here(True, ended, [rec]) is None            # it succeeded after all
    later = ended + [{"name": "turn(...)", "status": "failure", "reason": "the lever slipped"}]
    assert infeasible_from_here(False, later, [rec]) is None           # something else ended it
    assert "0.27 m short of reach" in infeasible_reason(rec, "aborted")


def test_a_door_beyond_reach_is_reported_infeasible_from_here(tmp_path):
    world = yaml.safe_load((ROOT / "worlds" / "door.yaml").read_text())
    door = next(e for e in world["entities"] if e["kind"] == "articulated")
    door["base"]["position"] = [1.25, 0.0, 0.0]           # 1.25 m ahead: the hand falls short
    camera = next(e for e in world["entities"] if e["kind"] == "camera")
    camera["look_at"] = [1.25, 0.0, 0.95]
    path = tmp_path / "far_door.yaml"
    path.write_text(yaml.safe_dump(world, sort_keys=False))
    out = tmp_path / "run"
    subprocess.run([sys.executable, "-m", "adl_exec.cli", "run", "open the door", "--seed", "1",
                    "--world", str(path), "--allow", str(tmp_path), "--out", str(out),
                    "--quiet"], capture_output=True, text=True, timeout=600, cwd=ROOT)
    s = json.loads((out / "summary.json").read_text())
    assert s["outcome"] == "safe_stop", s["reason"]
    rec = s["infeasible_from_here"]
    assert rec["skill"] == "isGraspPossible" and rec["shortfall_m"] > 0.1, rec
    assert s["reason"].startswith("infeasible from here (the hand"), s["reason"]
    assert s["measures"]["door_max_angle_deg"] < 1.0          # nothing moved it
