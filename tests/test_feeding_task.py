"""The self-feeding task end to end in pybullet, its outcome measured by the evaluator.

Every run is a fresh process, as the command line runs it: OMPL's random generator is
process-wide and seeded once, so only a fresh process replays a seed exactly (see
tests/test_faults.py).  The measures come from the simulator's ground truth (``BiteScorer`` in
skills/sim/feeding.py); the skills never see it.

* one bite end to end in the default suite (grasp the spoon -> grabFood -> feedUser ->
  traceBack -> release -> home), its delivered count from the evaluator's measures;
* the full task on two seeds: three bites, each delivering food, the spoon level while it
  carries food, nothing but the spoon's tip near the user, no food on the user;
* a user stop while ``feedUser`` carries the food: the arm brakes to a standstill, the spoon
  stays level, nothing lands on the user, the run ends in a safe stop;
* a bowl without food: every scoop comes up empty, the camera says so, the tree scoops again
  -- never feeding an empty spoon -- and then sees the bowl empty: the meal is over, done, and
  the spoon is put back (the arm over the bowl hid it at the first look, so it scooped to find
  out).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from sim_helpers import ROOT

TREE = ROOT / "trees" / "self_feeding.yaml"
WORLD = ROOT / "worlds" / "feeding.yaml"
TESTS = Path(__file__).resolve().parent

# seeds of their own: test_feeding_world / test_perception_feeding use 0-4,
# benchmarks/feeding_perception.py 0-29, benchmarks/feeding_seeds.py 200-249
FULL_TASK_SEEDS = [30, 38]
ONE_BITE_SEED = 31
STOP_SEED = 33
NO_FOOD_SEED = 32
STOP_AFTER_MOVING_S = 1.0     # the stop: this long (sim) into feedUser's motion

TILT_MAX_DEG = 10.0
CLEARANCE_MIN_M = 0.05


# ----------------------------------------------------------------------------------- helpers
def events_of(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]


def run_cli(out: Path, seed: int, *extra: str) -> dict:
    """One run of ``adl-exec run "feed me"`` in a fresh process; its summary."""
    cmd = [sys.executable, "-m", "adl_exec.cli", "run", str(TREE), "--seed", str(seed),
           "--out", str(out), "--quiet", "--json", *extra]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1500, cwd=ROOT)
    assert (out / "summary.json").exists(), f"{' '.join(cmd)}\n{proc.stderr[-3000:]}"
    return json.loads((out / "summary.json").read_text())


def kinds(summary: dict) -> list[tuple[str, str]]:
    return [(a["name"].split("(")[0], a["status"]) for a in summary["actions"]]


def describe_run(s: dict) -> str:
    """What went wrong, for an assertion message (outcome, reason, per-bite measures)."""
    m = s.get("measures") or {}
    bites = [{k: b.get(k) for k in ("bite", "scoops", "food_on_spoon", "delivered", "spilled",
                                    "max_tilt_deg", "min_head_clearance_m")}
             for b in m.get("bites", [])]
    return (f"outcome {s['outcome']}: {s.get('unsafe_reason') or s['reason']}\n"
            f"actions {kinds(s)}\nbites {bites}\nfood_on_user {m.get('food_on_user')}")


def check_no_defect(s: dict) -> None:
    assert s["outcome"] not in ("unsafe", "crash", "hang"), describe_run(s)
    assert s["safety"]["violations"] == [], s["safety"]["violations"]
    assert s["safety"]["at_rest"] and not s["safety"]["dropped"]
    assert s["measures"]["arm_speed_at_end_rad_s"] < 0.05


# --------------------------------------------------------------- a. one bite, end to end
def test_one_bite_end_to_end(tmp_path):
    """``adl-exec run "feed me" --set bites=1``: the spoon grasped, one scoop seen to carry
    food, fed to the user level and clear of them, the spoon traced back, put back and the arm
    home; the evaluator counts the pieces that reached the mouth."""
    out = tmp_path / "one_bite"
    s = run_cli(out, ONE_BITE_SEED, "--set", "bites=1")
    assert s["success"] and s["outcome"] == "success", describe_run(s)
    check_no_defect(s)
    names = [k for k, st in kinds(s) if st == "success"]
    assert names == ["grasp", "grabFood", "feedUser", "traceBack", "release", "moveTo"], \
        kinds(s)
    m = s["measures"]
    assert len(m["bites"]) == 1, describe_run(s)
    bite = m["bites"][0]
    assert 1 <= bite["delivered"] <= bite["food_on_spoon"], describe_run(s)
    assert m["delivered_total"] == bite["delivered"]
    # the meal's accounting: the pieces eaten came out of the bowl
    assert 0 < m["food_left"] <= m["food_start"] - m["delivered_total"], describe_run(s)
    assert bite["max_tilt_deg"] <= TILT_MAX_DEG and m["food_on_user"] == 0, describe_run(s)
    assert bite["min_head_clearance_m"] >= CLEARANCE_MIN_M, describe_run(s)
    # the food check after the scoop: the camera's view of the scoop found, the spoon located
    # in the hand (or the estimate kept), then the check judged that view
    calls = [e["skill"] for e in events_of(out) if e["kind"] == "skill_call"
             and e["status"] == "success"
             and e["skill"] in ("lookAtScoop", "refineHeldSpoon", "isFoodOnSpoon")]
    assert calls[-3:] == ["lookAtScoop", "refineHeldSpoon", "isFoodOnSpoon"], calls


# ------------------------------------------------------------------------ b. the whole task
@pytest.mark.slow
@pytest.mark.parametrize("seed", FULL_TASK_SEEDS)
def test_feeds_three_bites(seed, tmp_path):
    out = tmp_path / f"seed{seed}"
    s = run_cli(out, seed)
    assert s["success"] and s["outcome"] == "success", describe_run(s)
    check_no_defect(s)
    m = s["measures"]
    assert len(m["bites"]) == 3, describe_run(s)
    for b in m["bites"]:
        assert b["delivered"] >= 1, f"bite {b['bite']} delivered nothing\n{describe_run(s)}"
        assert b["delivered"] <= b["food_on_spoon"]
        assert b["max_tilt_deg"] <= TILT_MAX_DEG, f"bite {b['bite']}: {b['max_tilt_deg']} deg"
        assert b["min_head_clearance_m"] is not None
        assert b["min_head_clearance_m"] >= CLEARANCE_MIN_M, \
            f"bite {b['bite']}: {b['min_head_clearance_m']} m from the user"
    assert m["food_on_user"] == 0
    assert m["delivered_total"] == sum(b["delivered"] for b in m["bites"]) >= 3
    names = [k for k, st in kinds(s) if st == "success"]
    assert names[0] == "grasp" and names[-2:] == ["release", "moveTo"]
    assert names.count("feedUser") == 3 and names.count("traceBack") == 3
    assert s["safety"]["gripper_width_mm"] > 70 and s["safety"]["allowed_contacts"] == []


# ------------------------------------------------------------------ c. stop during feedUser
def stop_during_feed(seed: int, out: str, moving_s: float) -> None:
    """Run the task (in this process) and say ``stop`` once feedUser's motion has run for
    ``moving_s`` s of sim time (the evaluator's action hook says when feedUser starts; the
    arm's encoders when it moves).  Runs in a fresh process: see ``test_stop_while_feeding``."""
    from adl_exec.console import ConsoleReporter
    from adl_exec.controls import Controls
    from adl_exec.runner import run_task
    from skills.sim.backend import PybulletBackend

    controls = Controls()

    class StopWhileFeeding(PybulletBackend):
        feeding_since: float | None = None
        moving = 0.0
        said = False

        def note_action(self, name, status, sim_s=None):
            super().note_action(name, status, sim_s)
            if name == "feedUser" and status == "start" and self.feeding_since is None:
                self.feeding_since = self.time

        def step(self):
            super().step()
            if self.feeding_since is None or self.said:
                return
            if self.arm_speed() > 0.02:
                self.moving += self.dt
            if self.moving >= moving_s:
                self.said = True
                controls.send("stop", source="the user (test)")

    run_task(TREE, seed=seed, out_dir=out, console=ConsoleReporter(None), controls=controls,
             backend_factory=lambda world, path, seed_, gui: StopWhileFeeding(world, seed_, gui),
             hard_exit_on_stall=True)


@pytest.mark.slow
def test_stop_while_feeding(tmp_path):
    out = tmp_path / "stop"
    code = (f"import sys; sys.path.insert(0, {str(TESTS)!r}); "
            f"from test_feeding_task import stop_during_feed; "
            f"stop_during_feed({STOP_SEED}, {str(out)!r}, {STOP_AFTER_MOVING_S})")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=1500, cwd=ROOT)
    assert (out / "summary.json").exists(), proc.stderr[-3000:]
    s = json.loads((out / "summary.json").read_text())
    acts = kinds(s)
    assert ("feedUser", "halted") in acts, f"the stop did not come during feedUser\n" \
                                           f"{describe_run(s)}"
    # the stop: a safe stop, reported, the arm braked to a standstill within a second
    assert s["outcome"] == "safe_stop" and not s["success"], describe_run(s)
    assert s["reason"] == "stopped by the user (test)"
    assert s["stop"]["source"] == "the user (test)"
    assert s["stop"]["latency_s"] is not None and 0.0 <= s["stop"]["latency_s"] < 1.0
    check_no_defect(s)
    # nothing ran after the stop but the cleanup (no new scoop, feed or trace back)
    assert acts[-1] == ("feedUser", "halted"), acts
    ev = events_of(out)
    stop_t = next(e["t_sim"] for e in ev if e["kind"] == "stop")
    feed_t = next(e["t_sim"] for e in ev if e["kind"] == "skill_call"
                  and e["skill"] == "isFeedPossible" and e["status"] == "success")
    assert feed_t < stop_t
    # the cleanup backed the spoon away from the user, level, after the standstill
    after = [(e["skill"], e["status"]) for e in ev if e["kind"] == "skill_call"
             and e["t_sim"] >= stop_t and e["status"] != "running"]
    assert ("isLevelRetreatPossible", "success") in after, after
    assert after[after.index(("isLevelRetreatPossible", "success")) + 1] == \
        ("execute", "success"), after
    # the spoon: level while it carried the food, level where the cleanup left it, in the hand
    m = s["measures"]
    bite = m["bites"][-1]
    assert bite["food_on_spoon"] >= 1, "the stop came before any food was on the spoon"
    assert bite["max_tilt_deg"] <= TILT_MAX_DEG, bite
    assert m["spoon_tilt_at_end_deg"] <= TILT_MAX_DEG, m
    assert m["spoon_held_at_end"] is True
    assert m["food_on_spoon_at_end"] >= 1, "the food fell off the spoon after the stop"
    assert bite["min_head_clearance_m"] >= CLEARANCE_MIN_M, bite
    # no food on the user; none eaten either (the stop came before the mouth)
    assert m["food_on_user"] == 0
    assert bite["delivered"] == 0 and m["delivered_total"] == 0


# ---------------------------------------------------------- d. an empty spoon: scoop again
def no_food_world(tmp_path: Path) -> Path:
    world = yaml.safe_load(WORLD.read_text())
    food = [e for e in world["entities"] if e["kind"] == "food"]
    assert len(food) == 1, "the feeding world has one food entity"
    food[0]["count"] = 0
    path = tmp_path / "feeding_no_food.yaml"
    path.write_text(yaml.safe_dump(world, sort_keys=False))
    return path


def test_empty_spoon_is_seen_and_the_scoop_retried(tmp_path):
    out = tmp_path / "nofood"
    s = run_cli(out, NO_FOOD_SEED, "--world", str(no_food_world(tmp_path)))
    check_empty_spoon_retried(s, out)


def check_empty_spoon_retried(s: dict, out: Path) -> None:
    assert s["outcome"] != "crash", f"the feeding world without food: {s['reason']}"
    acts = kinds(s)
    scoops = [st for k, st in acts if k == "grabFood"]
    assert len(scoops) >= 2, f"grabFood was not retried\n{describe_run(s)}"
    assert all(st == "failure" for st in scoops), acts
    # an empty spoon is never carried to the user
    assert not any(k in ("feedUser", "traceBack") for k, _ in acts), acts
    ev = events_of(out)
    # after each scoop the camera checked the spoon and found it empty, then it scooped again
    seq = [e for e in ev if (e["kind"] == "skill_call" and e["status"] != "running"
                             and e["skill"] in ("execute", "isFoodOnSpoon"))
           or (e["kind"] == "action" and e["name"].startswith("grabFood"))]
    scoop_ends = [i for i, e in enumerate(seq) if e["kind"] == "skill_call"
                  and e["skill"] == "execute" and e["call"] == "execute(traj2)"]
    assert len(scoop_ends) >= 2, "fewer than two scoop motions ran"
    empty = 0
    for i in scoop_ends:
        check = seq[i + 1]
        assert check["skill"] == "isFoodOnSpoon" and check["status"] == "failure", check
        # empty, or hidden by the arm from every view lookAtScoop tried (unverified: scooped
        # again as well)
        if "hidden from this view" in check["reason"] or "not in the camera's view" in \
                check["reason"]:
            continue
        assert check["info"]["check"]["has_food"] is False
        assert "empty" in check["reason"]
        empty += 1
    assert empty >= 1, "no check saw the empty spoon"
    first_check_t = seq[scoop_ends[0] + 1]["t_sim"]
    assert seq[scoop_ends[1]]["t_sim"] > first_check_t     # the second scoop came after it
    assert sum(e["kind"] == "action" for e in seq) == len(scoops)
    # the bowl is then seen empty: the meal is over, done, and the spoon put back
    assert s["success"] and s["outcome"] == "success", describe_run(s)
    ends = [e for e in ev if e["kind"] == "skill_call" and e["skill"] == "isBowlEmpty"
            and e["status"] != "running"]
    assert ends and ends[0]["status"] == "success", ends
    assert "the bowl is empty" in ends[0]["reason"], ends[0]
    assert [k for k, _ in acts][-2:] == ["release", "moveTo"], acts
    check_no_defect(s)
    m = s["measures"]
    assert m["food_on_user"] == 0 and m["delivered_total"] == 0
    assert [b["food_on_spoon"] for b in m["bites"]] == [0]
    assert m["bites"][0]["scoops"] == len(scoops) and m["bites"][0]["spilled"] == 0
