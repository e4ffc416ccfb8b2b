"""The door task end to end in pybullet: perception, planning, execution, verified effects.

The measured outcome (door and handle angles, latch state) comes from the simulator's ground
truth through the backend's evaluator side; the skills never see it.
"""

import json
import subprocess
import sys

import pytest
from sim_helpers import ROOT, make_backend, run_skill

from adl_exec.skill import Status
from skills.execution import Execute
from skills.grasp import IsGraspPossible
from skills.gripper import CloseGripper, GraspHeld, OpenGripper
from skills.motion.skills import IsMotionPossible
from skills.perception.handle import DetectHandle
from skills.scene_update import UpdatePlanningScene

TREE = ROOT / "trees" / "open_door.yaml"


def run_door(seed, tmp_path):
    """One run as `adl-exec run` does it, in a fresh process: OMPL's generator is process-wide
    and seeded once, so an in-process run after other planning tests is not a replay of the
    command (seed 3 then sometimes brushed the released handle on the way home, 44 N, and
    recovered through the retreat); the subprocess is, and replays with the same command."""
    out = tmp_path / f"seed{seed}"
    cmd = [sys.executable, "-m", "adl_exec.cli", "run", str(TREE), "--seed", str(seed),
           "--out", str(out), "--quiet", "--json"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert (out / "summary.json").exists(), f"{' '.join(cmd)}\n{proc.stderr[-2000:]}"
    return json.loads((out / "summary.json").read_text())


def check_opened(summary):
    assert summary["success"], summary["reason"]
    m = summary["measures"]
    assert m["door_angle_deg"] >= 20.0
    assert m["handle_max_angle_deg"] >= 25.0      # past the latch threshold
    assert m["door_unlatched"] is True
    assert m["arm_speed_at_end_rad_s"] < 0.05     # the arm is at rest at the end


@pytest.mark.parametrize("seed", [3, 8])
def test_door_opens(seed, tmp_path):
    s = run_door(seed, tmp_path)
    check_opened(s)
    out = tmp_path / f"seed{seed}"
    names = [a["name"].split("(")[0] for a in s["actions"]]
    assert names == ["grasp", "turn", "pull", "returnHandle", "release", "moveTo"]
    assert all(a["status"] == "success" and a["sim_s"] > 0 for a in s["actions"]), s["actions"]
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    assert {"skill_call", "tick_status", "verdict"} <= {e["kind"] for e in events}
    assert (out / "snapshot_start.png").stat().st_size > 10_000
    assert (out / "snapshot_end.png").stat().st_size > 10_000
    assert json.loads((out / "summary.json").read_text())["measures"] == s["measures"]


@pytest.mark.slow
@pytest.mark.parametrize("seed", [21, 22, 23, 24, 25])
def test_door_opens_more_seeds(seed, tmp_path):
    check_opened(run_door(seed, tmp_path))


def test_a_replayed_motion_fails_on_another_door():
    """The seed moves the door enough that seed 0's grasp motion closes on air at seed 1."""
    backend, ctx = make_backend(seed=0)
    try:
        seen = run_skill(DetectHandle, ctx)
        assert seen.status == Status.SUCCESS, seen.reason
        assert run_skill(UpdatePlanningScene, ctx, **seen.outputs).status == Status.SUCCESS
        grasp = run_skill(IsGraspPossible, ctx, obj=seen.outputs["handle"])
        assert grasp.status == Status.SUCCESS, grasp.reason
        plan = run_skill(IsMotionPossible, ctx, start=None, goal=grasp.outputs["grasp"])
        assert plan.status == Status.SUCCESS, plan.reason
        traj = plan.outputs["traj"]
    finally:
        backend.close()
    backend, ctx = make_backend(seed=1)
    try:
        assert run_skill(OpenGripper, ctx, gripper="gripper").status == Status.SUCCESS
        run_skill(Execute, ctx, traj=traj)      # may also stop on an unexpected contact
        run_skill(CloseGripper, ctx, gripper="gripper")
        held = run_skill(GraspHeld, ctx, obj=None, gripper="gripper")
        assert held.status == Status.FAILURE
        assert backend.measures()["handle_max_angle_deg"] < 5.0
    finally:
        backend.close()


def test_closing_on_nothing_is_not_a_grasp():
    backend, ctx = make_backend(seed=0)
    try:
        assert run_skill(CloseGripper, ctx, gripper="gripper").status == Status.SUCCESS
        held = run_skill(GraspHeld, ctx, obj=None, gripper="gripper")
        assert held.status == Status.FAILURE and "nothing" in held.reason
        assert ctx.gripper.width() < 0.004      # the fingers met (skills.gripper.MIN_HELD_WIDTH)
    finally:
        backend.close()
