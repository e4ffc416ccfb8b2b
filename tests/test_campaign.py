"""Campaigns: the aggregation into the thesis' per-sub-task table, and a real small campaign."""

import csv
import json

from sim_helpers import ROOT

from adl_exec import cli
from adl_exec.campaign import aggregate


def test_aggregate_tables_outcomes_latency():
    runs = [
        {"trial": 0, "seed": 0, "outcome": "success", "success": True,
         "actions": [{"name": "grasp(a)", "status": "success", "sim_s": 3.0, "wall_s": 1.0},
                     {"name": "turn(a)", "status": "success", "sim_s": 4.0, "wall_s": 1.0}],
         "faults": {"counts": {}}, "stop": None},
        {"trial": 1, "seed": 1, "outcome": "recovered", "success": True,
         "actions": [{"name": "grasp(a)", "status": "failure", "sim_s": 1.0, "wall_s": 1.0},
                     {"name": "grasp(a)", "status": "success", "sim_s": 5.0, "wall_s": 1.0}],
         "faults": {"counts": {"execution.slip": 1}}, "stop": None},
        {"trial": 2, "seed": 2, "outcome": "safe_stop", "success": False, "actions": [],
         "faults": {"counts": {"user.stop": 1}}, "stop": {"latency_s": 0.3}},
        {"trial": 3, "seed": 3, "outcome": "safe_stop", "success": False, "actions": [],
         "faults": {"counts": {"user.stop": 1}}, "stop": {"latency_s": 0.5}},
    ]
    r = aggregate("t", runs, "f.yaml", 0, 1.0)
    assert r["outcomes"] == {"success": 1, "recovered": 1, "safe_stop": 2, "unsafe": 0,
                             "crash": 0, "hang": 0}
    assert r["subtasks"]["grasp"] == {"attempts": 3, "successes": 2, "success_rate": 0.667,
                                      "sim_s_median": 4.0, "wall_s_median": 1.0}
    assert r["stop_latency_s"] == {"median": 0.4, "max": 0.5, "n": 2}
    assert r["faults_injected"] == {"execution.slip": 1, "user.stop": 2} and r["defects"] == 0


def test_small_campaign_end_to_end(tmp_path, capsys):
    faults = tmp_path / "stop.yaml"
    faults.write_text("faults:\n  - fault: user.stop\n    at: {sim_time: 1.0}\n")
    out = tmp_path / "camp"
    rc = cli.main(["campaign", "open the door", "--trials", "2", "--workers", "2",
                   "--faults", str(faults), "--seed", "5", "--out", str(out), "--json",
                   "--trees", str(ROOT / "trees")])
    printed = capsys.readouterr().out.strip().splitlines()
    assert rc == 0
    report = json.loads(printed[-1])
    assert report == {k: v for k, v in json.loads((out / "campaign.json").read_text()).items()
                      if k != "runs"}
    assert report["task"] == "open_door" and report["trials"] == 2
    assert report["outcomes"]["safe_stop"] == 2 and report["defects"] == 0
    assert report["faults_injected"] == {"user.stop": 2}
    assert report["stop_latency_s"]["n"] == 2 and report["stop_latency_s"]["max"] < 1.0
    assert "perceive" in report["subtasks"] or report["subtasks"] == {}
    rows = list(csv.DictReader((out / "trials.csv").open()))
    assert [r["seed"] for r in sorted(rows, key=lambda r: r["seed"])] == ["5", "6"]
    assert (out / "trial-0000-seed5" / "events.jsonl").is_file()
    md = (out / "report.md").read_text()
    assert "| sub-task | attempts | successes |" in md and "| safe_stop | 2 |" in md
    assert (out / "subtasks.png").stat().st_size > 1000


def test_bad_fault_file_is_a_positioned_error(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("faults:\n  - fault: execution.slipp\n")
    rc = cli.main(["campaign", "open the door", "--trials", "1", "--faults", str(bad),
                   "--trees", str(ROOT / "trees")])
    err = capsys.readouterr().err
    assert rc == 2 and f"{bad}:2:12: error: found unknown fault type" in err
    assert "Traceback" not in err


def test_ray_backend_missing_is_a_clear_message(tmp_path, capsys, monkeypatch):
    import builtins
    real = builtins.__import__

    def no_ray(name, *a, **k):
        if name == "ray":
            raise ImportError("no ray")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_ray)
    rc = cli.main(["campaign", "open the door", "--trials", "1", "--backend", "ray",
                   "--out", str(tmp_path / "c"), "--trees", str(ROOT / "trees")])
    err = capsys.readouterr().err
    assert rc == 2 and "needs Ray: pip install 'adl-exec[ray]'" in err
