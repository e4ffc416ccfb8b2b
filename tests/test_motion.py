"""The motion stack on the real components: pinocchio IK, OMPL + dense re-check, toppra,
execution in pybullet with a ruckig brake on halt."""

import numpy as np
import pytest
from sim_helpers import make_backend, run_skill

from adl_exec.geometry import Pose
from adl_exec.skill import Status
from skills.execution import Execute
from skills.motion.kinematics import PandaKinematics
from skills.motion.planner import plan_joint_path
from skills.motion.scene import PlanningScene
from skills.motion.service import motion_service
from skills.motion.skills import IsMotionPossible
from skills.motion.timing import parameterise

BASE = Pose(np.array([0.0, 0.0, 0.6]), np.array([0.0, 0.0, 0.0, 1.0]))
HOME = np.array([0.0, -1.0, 0.0, -2.7, 0.0, 1.75, 0.785])
GOAL = np.array([0.9, 0.3, 0.0, -1.8, 0.0, 2.0, 0.785])


@pytest.fixture(scope="module")
def kin():
    return PandaKinematics(BASE)


@pytest.fixture
def walled_scene():
    scene = PlanningScene(BASE)
    scene.add_box("wall", Pose(np.array([0.45, 0.15, 0.95]), np.array([0, 0, 0, 1.0])),
                  np.array([0.02, 0.12, 0.25]))
    yield scene
    scene.close()


def test_ik_reaches_random_reachable_poses(kin):
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(kin.lower + 0.3, kin.upper - 0.3)
        target = kin.fk(q)
        res = kin.ik(target, np.clip(q + rng.normal(0, 0.2, 7), kin.lower, kin.upper))
        assert res.success
        assert np.linalg.norm(kin.fk(res.q)[:3, 3] - target[:3, 3]) < 2e-3


def test_ik_reports_failure_for_a_pose_out_of_reach(kin):
    far = np.eye(4)
    far[:3, 3] = [1.6, 0.0, 0.9]
    res = kin.ik(far, HOME)
    assert not res.success and res.position_error > 0.5


def test_jacobian_matches_finite_differences(kin):
    q = np.array([0.2, -0.4, 0.3, -2.0, 0.1, 1.9, 0.5])
    J = kin.jacobian(q)
    eps = 1e-6
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = eps
        dp = (kin.fk(q + dq)[:3, 3] - kin.fk(q - dq)[:3, 3]) / (2 * eps)
        assert np.allclose(J[:3, i], dp, atol=1e-5)


def test_planner_goes_around_a_wall_and_the_path_is_densely_free(walled_scene, kin):
    assert walled_scene.first_collision_on_path(np.array([HOME, GOAL])) is not None
    res = plan_joint_path(walled_scene, HOME, GOAL, kin.lower, kin.upper, budget_s=2.0)
    assert res.path is not None, res.reason
    assert np.allclose(res.path[0], HOME) and np.allclose(res.path[-1], GOAL)
    assert walled_scene.first_collision_on_path(res.path, resolution=0.005) is None


def test_goal_in_collision_fails_with_the_reason(walled_scene, kin):
    inside = kin.ik(Pose(np.array([0.45, 0.15, 0.95]), np.array([1.0, 0, 0, 0])).matrix(), GOAL)
    assert inside.success
    res = plan_joint_path(walled_scene, HOME, inside.q, kin.lower, kin.upper, budget_s=1.0)
    assert res.path is None and "goal configuration is in collision" in res.reason
    assert "wall" in res.reason


def test_toppra_trajectory_respects_velocity_limits(kin):
    path = np.array([HOME, (HOME + GOAL) / 2 + 0.2, GOAL])
    vmax = kin.vel_limits * 0.5
    traj = parameterise(path, vmax, kin.acc_limits * 0.25)
    assert np.allclose(traj.q[0], HOME) and np.allclose(traj.q[-1], GOAL)
    qd_fd = np.diff(traj.q, axis=0) / np.diff(traj.t)[:, None]
    assert np.all(np.abs(qd_fd) <= vmax * 1.05)
    assert np.all(np.diff(traj.t) > 0)


def test_halt_brakes_the_arm_to_standstill_within_limits():
    backend, ctx = make_backend(seed=0)
    try:
        plan = IsMotionPossible(ctx).start({"start": HOME, "goal": GOAL})
        assert plan.status == Status.SUCCESS, plan.reason
        skill = Execute(ctx)
        assert skill.start({"traj": plan.outputs["traj"]}).status == Status.RUNNING
        while backend.time < plan.outputs["traj"].duration * 0.45:
            backend.advance(0.02)
            assert skill.tick().status == Status.RUNNING
        _, qd = backend.robot.joint_state()
        assert np.max(np.abs(qd)) > 0.1            # moving when halted
        skill.halt()
        brake = backend.robot.controller
        kin = backend.robot.kin
        # the braking profile itself stays within the (halved) acceleration limits
        acc = np.diff(brake.qd, axis=0) / brake.dt
        assert np.all(np.abs(acc) <= kin.acc_limits * 0.5 + 1e-6)
        assert brake.duration < 1.0
        backend.advance(brake.duration + 0.2)
        _, qd = backend.robot.joint_state()
        assert np.max(np.abs(qd)) < 0.01            # at standstill
    finally:
        backend.close()


def test_executing_a_trajectory_that_does_not_start_at_the_arm_fails():
    backend, ctx = make_backend(seed=0)
    try:
        plan = IsMotionPossible(ctx).start({"start": HOME, "goal": GOAL})
        back = IsMotionPossible(ctx).start({"start": None, "goal": HOME})
        assert back.status == Status.SUCCESS
        res = run_skill(Execute, ctx, traj=plan.outputs["traj"])
        assert res.status == Status.SUCCESS
        res = run_skill(Execute, ctx, traj=plan.outputs["traj"])   # the arm is at GOAL now
        assert res.status == Status.FAILURE and "starts" in res.reason
        assert motion_service(ctx).scene.checks > 0
    finally:
        backend.close()


def test_servo_move_is_jerk_limited_and_ends_at_rest(kin):
    from skills.motion.timing import servo_move

    q1 = HOME + np.array([0.1, -0.05, 0.0, 0.08, 0.0, -0.05, 0.2])
    vmax, amax, jmax = kin.vel_limits * 0.2, kin.acc_limits * 0.25, kin.jerk_limits * 0.1
    traj = servo_move(HOME, q1, vmax, amax, jmax)
    assert np.allclose(traj.q[-1], q1, atol=1e-6) and np.allclose(traj.qd[-1], 0.0, atol=1e-6)
    dt = traj.t[1] - traj.t[0]
    acc = np.diff(traj.qd, axis=0) / dt
    jerk = np.diff(acc, axis=0) / dt
    assert np.all(np.abs(traj.qd) <= vmax + 1e-6)
    assert np.all(np.abs(acc) <= amax * 1.01 + 1e-6)
    assert np.all(np.abs(jerk) <= jmax * 1.05 + 1e-3)
