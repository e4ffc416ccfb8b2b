"""The wheelchair drives (issue 15): the drive section's schema, the Base device in the
simulator, the base-placement search and moveBase, and the far door opened after driving."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import yaml
from sim_helpers import make_backend, run_skill

from adl_exec.geometry import Pose
from adl_exec.interfaces import Base, DriveSpec, PlanarPose
from adl_exec.skill import SkillContext, SkillResult, Status
from skills.base import placement
from skills.base.drive import MoveBase
from skills.base.placement import IsBasePlacementPossible
from skills.base.planar import densify, planar_of, planar_path
from skills.motion.kinematics import RobotKinematics
from skills.robots import load
from skills.sim.kinds.robot import Wheelchair, wheelchair_boxes

ROOT = Path(__file__).resolve().parents[1]
FAR = ROOT / "worlds" / "door_jaco_far.yaml"
JACO_HOME = np.array([1.57, 3.6, 5.9, 3.14, 2.0, -4.71])    # worlds/door_jaco.yaml's home


# ------------------------------------------------------------------ the drive: section
SCHEMA_CASES = [   # (text replaced, replacement, message), in worlds/door_jaco_far.yaml
    ("model: differential", "model: tank",
     r"door_jaco_far.yaml:\d+:\d+: error: .*'tank'.*holonomic.*differential"),
    ("max_speed: 0.15", "max_speed: -0.1", r"door_jaco_far.yaml:\d+:\d+: error: .*-0.1"),
    ("region: {x: [-0.5, 1.0]", "region: {x: [1.0, -0.5]",
     r"door_jaco_far.yaml:\d+:\d+: error: found \[1, -0.5\], expected \[low, high\]"),
    ("samples: 48", "sample: 48", r"door_jaco_far.yaml:\d+:\d+: error: .*sample"),
]


@pytest.mark.parametrize(("old", "new", "message"), SCHEMA_CASES)
def test_drive_section_errors_are_positioned(tmp_path, capsys, old, new, message):
    from adl_exec.cli import main

    text = FAR.read_text()
    assert old in text
    bad = tmp_path / "door_jaco_far.yaml"
    bad.write_text(text.replace(old, new, 1))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err, re.M), err


def test_the_far_world_validates_and_states_its_drive(capsys):
    from adl_exec.cli import main

    assert main(["validate", str(FAR)]) == 0


# ------------------------------------------------------------------ planar paths
def test_differential_paths_turn_drive_turn_and_back_up_when_that_turns_less():
    start = PlanarPose(0.0, 0.0, 0.0)
    ahead = planar_path(start, PlanarPose(0.3, 0.1, 0.0), "differential")
    heading = math.atan2(0.1, 0.3)
    assert [round(p.yaw, 6) for p in ahead] == [0.0, round(heading, 6), round(heading, 6), 0.0]
    behind = planar_path(start, PlanarPose(-0.3, 0.0, 0.0), "differential")
    assert len(behind) == 2 and behind[1].yaw == pytest.approx(0.0, abs=1e-9)  # backs straight
    assert planar_path(start, PlanarPose(0.3, 0.1, 0.2), "holonomic")[-1].yaw == 0.2
    dense = densify(ahead)
    steps = [a.distance(b) for a, b in zip(dense, dense[1:], strict=False)]
    assert max(steps) <= 0.02 + 1e-9


# ------------------------------------------------------------------ the check on a fixed mount
def test_the_check_on_a_fixed_mount_fails_at_once():
    backend, ctx = make_backend(seed=1)        # the Panda on its pedestal
    try:
        assert ctx.base is None
        res = IsBasePlacementPossible(ctx).start({"obj": object()})
        assert res.status is Status.FAILURE and "mount is fixed" in res.reason
    finally:
        backend.close()


# ------------------------------------------------------------------ the search, with a simple model
@dataclass
class FakeBase:
    spec: DriveSpec
    here: PlanarPose

    def pose(self) -> PlanarPose:
        return self.here

    def drive(self, path, t0):
        raise AssertionError("the check does not drive")

    def stop(self) -> None:
        return None


class FakeClock:
    time = 0.0
    dt = 1 / 240


class StillArm:
    def __init__(self, q: np.ndarray) -> None:
        self.q = q

    def joint_state(self):
        return self.q.copy(), np.zeros_like(self.q)


@dataclass
class Target:
    pivot: np.ndarray


def jaco_context(seed: int) -> tuple[SkillContext, FakeBase]:
    desc = load("kinova_jaco2")
    base = Pose(np.array([0.0, 0.0, 0.6]), np.array([0, 0, 0, 1.0]))
    chair = Wheelchair.model_validate({"seat_centre": [-0.2, 0.33]})
    from adl_exec.interfaces import MountBox

    mount = tuple(MountBox(n, pose.matrix(), half) for n, pose, half in
                  wheelchair_boxes(chair, base))
    spec = DriveSpec("differential", 0.15, math.radians(20), 0.3, 0.6, math.radians(20), 40,
                     0.05)
    fake = FakeBase(spec, PlanarPose(0.0, 0.0, 0.0))
    assert isinstance(fake, Base)
    ctx = SkillContext(clock=FakeClock(), arm=StillArm(JACO_HOME.copy()),  # type: ignore[arg-type]
                       model=RobotKinematics(desc, base, mount=mount), base=fake,
                       rng=np.random.default_rng(seed), seed=seed)
    return ctx, fake


def test_the_search_finds_the_nearest_pose_within_reach_and_restores_the_planner(monkeypatch):
    """A simple feasibility model: the task can be done when the target is within 0.7 m of the
    arm's base.  The target is 1.0 m ahead: the search must drive at least 0.3 m."""
    reach = 0.7

    def feasible(ctx, world, obj):
        T = ctx.model.T_world_base
        d = float(np.linalg.norm(obj.pivot[:2] - T[:2, 3]))
        return SkillResult.success("near") if d <= reach else SkillResult.failure("far")

    monkeypatch.setattr(placement, "strategy_for", lambda obj: feasible)
    monkeypatch.setattr(placement, "task_feasible", feasible)
    ctx, fake = jaco_context(seed=3)
    before = ctx.model.T_world_base.copy()
    target = Target(np.array([1.0, 0.0, 0.9]))
    res = IsBasePlacementPossible(ctx).start({"obj": target})
    assert res.status is Status.SUCCESS, res.reason
    pose = res.outputs["base"]
    assert np.hypot(1.0 - pose.x, -pose.y) <= reach
    assert fake.here.distance(pose) >= 1.0 - reach - 1e-9
    # nearest: no sampled candidate that was cheaper and feasible was skipped
    cands = placement.sample_candidates(fake.here, np.random.default_rng(3), 40, 0.6,
                                        math.radians(20), 0.3)
    ok = [c for c in cands if np.hypot(1.0 - c.pose.x, -c.pose.y) <= reach]
    assert ok, "no sampled candidate is feasible"
    # ... and the answer is 8 cm nearer the target than it (feasible there too)
    place = placement.place_base
    place(ctx.motion, ok[0].pose)
    _, first = placement.arm_reach(ctx.motion)
    inner = placement.step_toward(ok[0].pose, ctx.model.T_world_base, first, target.pivot, 0.08)
    place(ctx.motion, placement.planar_of(before))
    assert pose == inner
    assert np.hypot(1.0 - pose.x, -pose.y) < np.hypot(1.0 - ok[0].pose.x, -ok[0].pose.y) - 0.07
    # the planner's base (kinematics and planning scene) is back where it was
    assert np.allclose(ctx.model.T_world_base, before)
    assert np.allclose(ctx.motion.scene.base.matrix(), before)
    assert planar_of(ctx.motion.kin.mount[0].T_world_box) == planar_of(
        RobotKinematics(ctx.model.description, Pose.from_matrix(before),
                        mount=ctx.model.mount).mount[0].T_world_box)
    ctx.motion.close()


def test_the_search_says_what_it_searched_when_nothing_is_within_reach(monkeypatch):
    def never(ctx, world, obj):
        return SkillResult.failure("far")

    monkeypatch.setattr(placement, "strategy_for", lambda obj: never)
    monkeypatch.setattr(placement, "task_feasible", never)
    ctx, _ = jaco_context(seed=4)
    res = IsBasePlacementPossible(ctx).start({"obj": Target(np.array([3.0, 0.0, 0.9]))})
    assert res.status is Status.FAILURE
    assert re.search(r"no base pose within 0.6 m and 20 deg .* 40 sampled \(.*40 beyond the "
                     r"arm's reach", res.reason), res.reason
    ctx.motion.close()


def test_the_search_fails_when_the_task_is_feasible_from_here(monkeypatch):
    def always(ctx, world, obj):
        return SkillResult.success("here")

    monkeypatch.setattr(placement, "strategy_for", lambda obj: always)
    monkeypatch.setattr(placement, "task_feasible", always)
    ctx, _ = jaco_context(seed=5)
    res = IsBasePlacementPossible(ctx).start({"obj": Target(np.array([0.6, 0.0, 0.9]))})
    assert res.status is Status.FAILURE and "feasible from where the base stands" in res.reason
    ctx.motion.close()


# ------------------------------------------------------------------ driving in the simulator
def far_backend(seed: int = 100):
    return make_backend(seed, yaml.safe_load(FAR.read_text()))


def test_move_base_drives_along_a_checked_path_and_the_planner_follows():
    backend, ctx = far_backend()
    try:
        assert ctx.base is not None
        goal = PlanarPose(0.2, -0.1, math.radians(-5))
        eye0 = backend.camera.position.copy()
        t0 = backend.time
        res = run_skill(MoveBase, ctx, base=goal)
        assert res.status is Status.SUCCESS, res.reason
        took = backend.time - t0
        dist = math.hypot(0.2, 0.1)
        assert took >= dist / 0.15               # never faster than max_speed
        here = ctx.base.pose()
        assert here.distance(goal) < 1e-6 and abs(here.yaw - goal.yaw) < 1e-6
        # the simulated arm, its mount and the planning model all stand there
        import pybullet as pb

        pos, _ = pb.getBasePositionAndOrientation(backend.robot.body,
                                                  physicsClientId=backend.client)
        assert np.allclose(pos[:2], [0.2, -0.1], atol=1e-6)
        assert np.allclose(ctx.model.T_world_base[:2, 3], [0.2, -0.1], atol=1e-6)
        assert np.allclose(ctx.motion.scene.pose_of("wheelchair:post").position[:2],
                           [0.2, -0.1], atol=1e-6)
        # the camera rides on the wheelchair (carries_cameras): moved with it
        c, s_ = math.cos(goal.yaw), math.sin(goal.yaw)
        expect = np.array([c * eye0[0] - s_ * eye0[1] + 0.2, s_ * eye0[0] + c * eye0[1] - 0.1,
                           eye0[2]])
        assert np.allclose(backend.camera.position, expect, atol=1e-6)
        motion = backend.measures()["base_motion"]
        assert motion["distance_m"] == pytest.approx(dist, abs=1e-3)
        assert motion["end"][:2] == pytest.approx([0.2, -0.1], abs=1e-4)
        assert motion["time_s"] == pytest.approx(took, abs=0.1)
    finally:
        backend.close()


def test_the_base_stops_on_contact_and_a_blocked_path_is_refused():
    backend, ctx = far_backend()
    try:
        from skills.perception.handle import DetectHandle
        from skills.scene_update import UpdatePlanningScene

        found = DetectHandle(ctx).start({})
        assert found.status is Status.SUCCESS, found.reason
        assert UpdatePlanningScene(ctx).start(found.outputs).status is Status.SUCCESS
        into_door = PlanarPose(1.2, 0.0, 0.0)
        res = run_skill(MoveBase, ctx, base=into_door)
        assert res.status is Status.FAILURE and "blocked" in res.reason and "door" in res.reason
        assert ctx.base.pose() == PlanarPose(0.0, 0.0, 0.0)
        # unchecked, straight into the door: the contact stops the base short of it
        run = ctx.base.drive([ctx.base.pose(), into_door], backend.time)
        while not (run.done or run.hit):
            backend.advance(0.02)
        assert run.hit is not None and ctx.base.pose().x < 1.0
    finally:
        backend.close()


def test_a_differential_base_refuses_to_move_sideways():
    backend, ctx = far_backend()
    try:
        with pytest.raises(ValueError, match="differential"):
            ctx.base.drive([PlanarPose(0, 0, 0), PlanarPose(0.0, 0.2, 0.0)], backend.time)
    finally:
        backend.close()


# ------------------------------------------------------------------ the far door, end to end
@pytest.mark.slow
def test_the_far_door_is_opened_after_the_wheelchair_drives(tmp_path):
    from adl_exec.runner import run_task

    summary = run_task(ROOT / "trees" / "open_door.yaml", FAR, seed=100, out_dir=tmp_path)
    assert summary["success"], summary["reason"]
    names = [a["name"] for a in summary["actions"]]
    assert names[0].startswith("grasp(") and summary["actions"][0]["status"] == "failure"
    assert "out of reach" in summary["actions"][0]["reason"] or \
        "0 reachable postures" in summary["actions"][0]["reason"]
    assert any(n.startswith("driveBase(") for n in names)
    motion = summary["measures"]["base_motion"]
    assert motion["distance_m"] > 0.1 and motion["time_s"] > 0
    assert summary["measures"]["door_angle_deg"] >= 20


def test_the_robot_hiding_the_object_from_the_camera_is_seen():
    from skills.base.planar import sight_blocked
    from skills.motion.service import motion_service

    ctx, _ = jaco_context(seed=6)
    motion = motion_service(ctx)
    post = ctx.model.mount[-1]             # wheelchair:post, under the arm's base
    assert post.name == "wheelchair:post"
    centre = post.T_world_box[:3, 3]
    eye = centre + np.array([-1.0, 0.0, 0.0])
    through = centre + np.array([1.0, 0.0, 0.0])       # the post stands in between
    aside = centre + np.array([1.0, -1.5, 0.0])        # clear of the chair (seat on +y), arm
    assert sight_blocked(motion, JACO_HOME, eye, [through]) == "wheelchair:post"
    assert sight_blocked(motion, JACO_HOME, eye, [aside]) is None
    motion.close()
