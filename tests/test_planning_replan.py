"""Planning on the real domain and the door simulation: plans as short as the hand-written
trees, and a slip during ``turn`` that the plan: node recovers by replanning a re-grasp."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from adl_exec.console import ConsoleReporter
from adl_exec.faultspec import parse_fault_arg
from adl_exec.grammar import parse_call
from adl_exec.planning.commands import goal_tree
from adl_exec.planning.model import model_domain
from adl_exec.planning.planner import solve
from adl_exec.planning.problem import PlanTask
from adl_exec.registry import SkillRegistry
from adl_exec.runner import run_task
from adl_exec.schema import load_domain

ROOT = Path(__file__).resolve().parents[1]
INIT = {("Empty", ("gripper",)), ("At", ("gripper", "home"))}


@pytest.fixture(scope="module")
def registry() -> SkillRegistry:
    return SkillRegistry()


@pytest.fixture(scope="module")
def dm(registry):
    return model_domain(load_domain(ROOT / "domains" / "adl.yaml", registry), registry)


def actions(dm, goal: list[str]) -> list[str]:
    result = solve(dm, PlanTask(set(INIT), [parse_call(g) for g in goal],
                                {"home": "JointConfig"}))
    assert result.found, result.status
    return [str(s) for s in result.steps]


def test_every_adl_action_can_be_planned(dm):
    assert dm.skipped == {}


def test_door_plan_matches_the_hand_written_attempt(dm):
    """trees/open_door.yaml: detect_handle + updatePlanningScene, grasp, turn, pull."""
    assert actions(dm, ["DoorOpen(door)"]) == [
        "perceiveDoor(handle, door)",
        "grasp(handle, gripper, home, grasp_p2, grasp_traj)",
        "turn(handle, gripper, grasp_p2, turn_p2, turn_traj, 45)",
        "pull(door, handle, gripper, turn_p2, pull_p2, pull_traj, 25)"]


def test_door_plan_to_home_is_no_longer_than_the_hand_written_tree(dm):
    """The hand-written tree then runs returnHandle, release, moveTo home (7 actions after
    perception); the plan lets go and goes home in one letGo (6 with perception)."""
    steps = actions(dm, ["DoorOpen(door)", "not Turned(handle)", "Empty(gripper)",
                         "At(gripper, home)"])
    names = [s.split("(")[0] for s in steps]
    assert names == ["perceiveDoor", "grasp", "turn", "pull", "returnHandle", "letGo"]
    assert steps[-1].startswith("letGo(gripper, returnHandle_p2, home,")


def test_feeding_plan_matches_the_hand_written_first_bite(dm):
    """trees/self_feeding.yaml: detect_mouth, detect_spoon_in_bowl (+ scene), grasp,
    holdObject, grabFood, feedUser."""
    steps = actions(dm, ["At(gripper, feedUser_p4)"])
    assert [s.split("(")[0] for s in steps] == [
        "perceiveMouth", "perceiveSpoon", "grasp", "holdSpoon", "grabFood", "feedUser"]
    assert steps[2] == "grasp(spoon, gripper, home, grasp_p2, grasp_traj)"
    assert steps[4].endswith("grabFood_traj, bowl)") and steps[5].endswith("mouth)")


def run_door(tmp_path, registry, goal, faults, seed=3):
    tree = goal_tree(ROOT / "trees" / "open_door.yaml", [goal], 3, registry)
    return run_task(tree, seed=seed, registry=registry, out_dir=tmp_path / "run",
                    faults=[parse_fault_arg(f) for f in faults], console=ConsoleReporter(None))


def test_slip_during_turn_is_replanned_as_a_regrasp(tmp_path, registry):
    summary = run_door(tmp_path, registry, "DoorOpen(door)", ["execution.slip@call=1"])
    assert summary["success"], summary["reason"]
    assert summary["faults"]["fired"], "the slip did not fire"
    acts = [(a["name"].split("(")[0], a["status"]) for a in summary["actions"]]
    assert acts[:3] == [("perceiveDoor", "success"), ("grasp", "success"),
                        ("turn", "failure")]
    done = [n for n, s in acts[3:] if s == "success"]
    assert done == ["letGo", "grasp", "turn", "pull"]
    assert summary["measures"]["door_angle_deg"] > 20.0
    lines = (tmp_path / "run" / "events.jsonl").read_text().splitlines()
    kinds = [json.loads(x) for x in lines]
    replans = [e for e in kinds if e["kind"] == "replan"]
    assert replans and "In(handle, gripper)" in replans[0]["why"]
    resensed = [e for e in kinds if e["kind"] == "resensed"][0]
    assert {"atom": "In(handle, gripper)", "now": False} .items() <= resensed["changes"][0].items()


def test_fast_downward_finds_as_short_a_door_plan_as_pyperplan(dm):
    """The optional engine for larger domains (a bundled binary in a subprocess) answers the
    same door goal with a plan of the same length; a plan: node takes it as `engine:`."""
    pytest.importorskip("up_fast_downward")
    goal = [parse_call(g) for g in ("DoorOpen(door)", "not Turned(handle)", "Empty(gripper)",
                                    "At(gripper, home)")]
    task = PlanTask(set(INIT), goal, {"home": "JointConfig"})
    fd, pp = solve(dm, task, engine="fast-downward"), solve(dm, task)
    assert fd.found and pp.found, (fd.status, pp.status)
    assert fd.engine == "fast-downward"
    assert len(fd.steps) == len(pp.steps)
    assert [s.action for s in fd.steps][0] == "perceiveDoor"
    assert [s.action for s in fd.steps][-1] == "letGo"
