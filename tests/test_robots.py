"""Robot descriptions, per robot: the description loads, pinocchio's forward kinematics agrees
with pybullet's link poses at random configurations (< 1 mm), the gripper's opening is what the
fingers show, and one planned motion around an obstacle is executed in the simulator without
touching it."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest
from sim_helpers import make_backend, run_skill

from adl_exec.geometry import Pose
from adl_exec.skill import Status
from skills.execution import Execute
from skills.motion.kinematics import RobotKinematics
from skills.motion.scene import PlanningScene
from skills.motion.service import motion_service
from skills.motion.skills import IsMotionPossible
from skills.robots import DescriptionError, builtin_names, load
from skills.robots.measure import link_indices

ROBOTS = ("franka_panda", "kinova_jaco2")
BASE = Pose(np.array([0.1, -0.2, 0.6]), np.array([0.0, 0.0, np.sin(0.35), np.cos(0.35)]))
HOME = {"franka_panda": [0.0, -1.0, 0.0, -2.7, 0.0, 1.75, 0.785]}


def test_the_registry_knows_both_robots_and_refuses_unknown_names():
    assert set(ROBOTS) <= set(builtin_names())
    with pytest.raises(DescriptionError, match="unknown robot description 'kinova_jac02'"):
        load("kinova_jac02")
    jaco = load("kinova_jaco2")
    assert jaco.dof == 6 and load("franka_panda").dof == 7
    assert jaco.gripper.kind == "revolute" and jaco.tool_frame == "adl_tool"
    # limits come from the URDF: the JACO2's big actuators turn at 36 deg/s
    assert np.allclose(jaco.vel_limits[:3], np.radians(36.0), atol=1e-3)


@pytest.mark.parametrize("name", ROBOTS)
def test_pinocchio_fk_matches_pybullet_link_poses(name):
    desc = load(name)
    kin = RobotKinematics(desc, BASE)
    client = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(desc.urdf, BASE.position.tolist(), BASE.quat.tolist(),
                          useFixedBase=True, physicsClientId=client)
        links = link_indices(client, body)
        joints = {p.getJointInfo(body, i, physicsClientId=client)[1].decode(): i
                  for i in range(p.getNumJoints(body, physicsClientId=client))}
        frames = [n for n in links if links[n] >= 0 and kin.model.existFrame(n)]
        assert desc.tool_frame in frames
        rng = np.random.default_rng(15)
        worst_mm = worst_rad = 0.0
        for _ in range(20):
            q = rng.uniform(desc.lower, desc.upper)
            for jn, v in zip(desc.arm_joints, q, strict=True):
                p.resetJointState(body, joints[jn], float(v), physicsClientId=client)
            for jn in desc.gripper.joints:     # the model locks the fingers at 0
                p.resetJointState(body, joints[jn], 0.0, physicsClientId=client)
            for frame in frames:
                pos, quat = p.getLinkState(body, links[frame], computeForwardKinematics=True,
                                           physicsClientId=client)[4:6]
                T_pb = Pose(np.array(pos), np.array(quat)).matrix()
                T_pin = kin.fk(q, frame)
                worst_mm = max(worst_mm, 1000 * float(np.linalg.norm(T_pb[:3, 3] - T_pin[:3, 3])))
                cos = (np.trace(T_pb[:3, :3].T @ T_pin[:3, :3]) - 1) / 2
                worst_rad = max(worst_rad, float(np.arccos(np.clip(cos, -1, 1))))
        assert worst_mm < 1.0, f"{name}: FK differs by {worst_mm:.3f} mm"
        assert worst_rad < 1e-3, f"{name}: FK rotation differs by {worst_rad:.2e} rad"
    finally:
        p.disconnect(client)



def test_multi_turn_joints_are_centred_by_whole_turns_and_keep_the_pose():
    """The JACO2's joints 1, 4 and 6 span two turns: an IK goal is moved to the equivalent
    angle nearest the centre of each (same pose); the Panda's joints are left alone."""
    base = Pose(np.array([0.0, 0.0, 0.6]), np.array([0.0, 0.0, 0.0, 1.0]))
    jaco = RobotKinematics(load("kinova_jaco2"), base)
    q = np.array([5.9, 2.0, 3.0, 6.1, 2.0, -5.5])
    c = jaco.centred_turns(q)
    assert np.allclose(c, [5.9 - 2 * np.pi, 2.0, 3.0, 6.1 - 2 * np.pi, 2.0, -5.5 + 2 * np.pi])
    assert np.allclose(jaco.fk(c), jaco.fk(q), atol=1e-9)
    panda = RobotKinematics(load("franka_panda"), base)
    qp = panda.upper - 0.01
    assert np.array_equal(panda.centred_turns(qp), qp)

@pytest.mark.parametrize("name", ROBOTS)
def test_gripper_width_table_inverts_and_the_planning_scene_loads_it(name):
    desc = load(name)
    g = desc.gripper
    for w in np.linspace(0.0, g.max_width, 9):
        assert abs(g.width_of(g.joint_positions(w)) - w) < 1e-3
    scene = PlanningScene(BASE, description=desc)
    try:
        assert len(scene.idx.arm_joints) == desc.dof
        assert scene.idx.tcp_link in scene.idx.gripper_links
        q = desc.named_configs.get("home", np.array(HOME.get(name, desc.named_configs["ready"])))
        assert scene.is_free(q), scene.collisions(q)[:1]
    finally:
        scene.close()


def _world(name: str, home: list[float], box_at: list[float]) -> dict:
    return {"physics": {"rate_hz": 240},
            "entities": [{"kind": "robot", "name": "arm", "description": name,
                          "mount": {"pedestal": {"size": [0.3, 0.3, 0.6]}},
                          "base": {"position": [0, 0, 0.6]}, "named_configs": {"home": home}},
                         {"kind": "primitive", "name": "box",
                          "shape": {"box": [0.08, 0.08, 0.08]}, "pose": {"position": box_at}}]}


@pytest.mark.parametrize("name", ROBOTS)
def test_plan_and_execute_around_an_obstacle(name):
    desc = load(name)
    ready = np.array(desc.named_configs["ready"], float)
    home, goal = ready.copy(), ready.copy()       # a sweep of the arm about its base
    home[desc.yaw_joint] -= 0.6
    goal[desc.yaw_joint] += 0.6
    kin = RobotKinematics(desc, Pose(np.array([0, 0, 0.6]), np.array([0, 0, 0, 1.0])))
    # the box sits where the tool passes halfway along the straight joint-space path
    box_at = kin.fk((home + goal) / 2)[:3, 3].tolist()
    backend, ctx = make_backend(seed=3, world=_world(name, home.tolist(), box_at))
    try:
        motion = motion_service(ctx)
        box = Pose(np.array(box_at), np.array([0, 0, 0, 1.0]))
        motion.scene.add_box("box", box, np.array([0.04, 0.04, 0.04]))
        assert motion.scene.first_collision_on_path(np.array([home, goal])) is not None
        plan = run_skill(IsMotionPossible, ctx, start=home, goal=goal)
        assert plan.status == Status.SUCCESS, plan.reason
        body = next(e for e in backend.entities.values() if e.kind == "primitive").body
        # the hand at the opening the planning scene models (an open hand is wider than the
        # model, for both robots: a known limit of the planning scene)
        ctx.gripper.command(desc.gripper.planning_width)
        backend.advance(1.0)
        result = run_skill(Execute, ctx, max_sim_s=120.0, traj=plan.outputs["traj"])
        assert result.status == Status.SUCCESS, result.reason
        touches = p.getContactPoints(bodyA=backend.robot.body, bodyB=body,
                                     physicsClientId=backend.client)
        assert not touches
        q, _ = backend.robot.joint_state()
        assert np.max(np.abs(q - goal)) < 0.02
        assert backend.monitor.env_peak_n == 0.0
    finally:
        backend.close()


POSITIONED_CASES = [   # (text replaced, replacement, message), in worlds/door_jaco.yaml
    ("description: kinova_jaco2", "description: kinova_jaco",
     r"^\S+door_jaco.yaml:\d+:\d+: error: .*'kinova_jaco'.*did you mean 'kinova_jaco2'"),
    ("home: [1.57, 3.6, 5.9, 3.14, 2.0, -4.71]", "home: [1.57, 3.6, 5.9, 3.14, 2.0, -4.71, 0]",
     r"7 joint value\(s\), expected 6 values, one per joint of kinova_jaco2"),
    ("home: [1.57, 3.6, 5.9,", "home: [1.57, 0.2, 5.9,",
     r"0.2 rad for joint 2, expected a value in \[0.820305, 5.46288\]"),
    ("description: kinova_jaco2", "description: /etc/robot.urdf",
     r"a .urdf path relative to the world's folder"),
]


@pytest.mark.parametrize(("old", "new", "message"), POSITIONED_CASES)
def test_robot_entity_errors_are_positioned(tmp_path, capsys, old, new, message):
    import re
    from pathlib import Path

    from adl_exec.cli import main

    text = (Path(__file__).resolve().parents[1] / "worlds" / "door_jaco.yaml").read_text()
    assert old in text
    bad = tmp_path / "door_jaco.yaml"
    bad.write_text(text.replace(old, new, 1))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err, re.M), err


@pytest.mark.parametrize("name", ROBOTS)
def test_moving_the_planning_base_keeps_the_link_frame_on_the_pose(name):
    """PlanningScene.set_base puts the URDF's base link frame (not its inertial frame, where
    pybullet's reset puts it) on the pose: re-setting the loaded pose moves no link."""
    base = Pose(np.array([0.1, -0.2, 0.6]), np.array([0.0, 0.0, 0.0, 1.0]))
    scene = PlanningScene(base, description=load(name))
    try:
        def links() -> np.ndarray:
            return np.array([p.getLinkState(scene.robot, i, physicsClientId=scene.client)[4]
                             for i in range(p.getNumJoints(scene.robot,
                                                           physicsClientId=scene.client))])
        before = links()
        scene.set_base(base)
        assert np.allclose(links(), before, atol=1e-6)
        moved = Pose(base.position + np.array([0.3, 0.0, 0.0]), base.quat)
        scene.set_base(moved)
        assert np.allclose(links() - before, [0.3, 0.0, 0.0], atol=1e-6)
    finally:
        scene.close()
