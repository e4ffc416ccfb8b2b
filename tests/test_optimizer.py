"""The trajectory optimiser: finite-difference checks of every linearised cost and constraint,
known optima, and a level-constrained transport executed in pybullet with its tilt measured."""

import numpy as np
import pybullet as p
import pytest
from sim_helpers import make_backend, run_skill

from adl_exec.geometry import Pose
from adl_exec.skill import Status
from skills.execution import Execute
from skills.motion.constraints import Constraints
from skills.motion.kinematics import PandaKinematics
from skills.motion.optimizer import (
    PathConstraint,
    PoseTarget,
    Problem,
    TrajectoryOptimiser,
    resample,
)
from skills.motion.scene import PlanningScene
from skills.motion.skills import IsConstrainedMotionPossible, SetConstraints

BASE = Pose(np.array([0.0, 0.0, 0.6]), np.array([0.0, 0.0, 0.0, 1.0]))
Q_A = np.array([0.1, -0.3, 0.05, -2.2, 0.1, 1.9, 0.7])
Q_B = np.array([0.6, 0.1, -0.1, -1.9, -0.1, 2.1, 0.9])


@pytest.fixture(scope="module")
def kin():
    return PandaKinematics(BASE)


@pytest.fixture
def scene():
    s = PlanningScene(BASE)
    yield s
    s.close()


def fd_check(rows_of, X, var, n, eps=1e-6, tol=2e-4):
    """Compare the Jacobian of linearised rows with central differences, variable by variable."""
    rows = rows_of(X)
    J = rows.matrix(n).toarray()
    r0 = np.asarray(rows.r)
    assert len(r0) > 0
    for t in range(len(X)):
        if var[t] < 0:
            continue
        for j in range(X.shape[1]):
            Xp, Xm = X.copy(), X.copy()
            Xp[t, j] += eps
            Xm[t, j] -= eps
            fd = (np.asarray(rows_of(Xp).r) - np.asarray(rows_of(Xm).r)) / (2 * eps)
            assert np.allclose(J[:, var[t] + j], fd, atol=tol), (t, j)
    return r0


def variables(N):
    var = -np.ones(N, dtype=int)
    for k, t in enumerate(range(1, N)):
        var[t] = k * 7
    return var, (N - 1) * 7


def test_point_jacobian_matches_finite_differences(kin):
    frame = kin.model.getFrameId("panda_link6")
    q = Q_A.copy()
    point = kin.fk(q, "panda_link6")[:3, 3] + np.array([0.03, -0.02, 0.05])
    local = np.linalg.inv(kin.fk(q, "panda_link6")) @ np.append(point, 1.0)
    J = kin.point_jacobian(q, frame, point)
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = 1e-6
        fd = ((kin.fk(q + dq, "panda_link6") @ local)[:3]
              - (kin.fk(q - dq, "panda_link6") @ local)[:3]) / 2e-6
        assert np.allclose(J[:, i], fd, atol=1e-6)


def test_goal_pose_residual_jacobian_is_exact(kin, scene):
    opt = TrajectoryOptimiser(kin, scene)
    X = resample(np.array([Q_A, Q_B]), 4)
    var, n = variables(4)
    goal = kin.fk(Q_B + 0.2)                       # far from reached: a large residual
    prob = Problem(Q_A, 4, poses=[PoseTarget(goal)])
    r0 = fd_check(lambda Y: opt._equalities(Y, prob, var), X, var, n)
    assert np.max(np.abs(r0)) > 0.1


def test_free_axis_goal_jacobian_near_the_goal(kin, scene):
    """With a free axis the Jacobian is first-order accurate in the residual: check it near the
    goal (the goal spun 1 rad about the free axis, so the raw rotation error is large)."""
    opt = TrajectoryOptimiser(kin, scene)
    X = resample(np.array([Q_A, Q_B]), 4)
    var, n = variables(4)
    goal = kin.fk(Q_B + 0.01)
    c, s_ = np.cos(1.0), np.sin(1.0)
    Rz = np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])
    goal[:3, :3] = Rz @ goal[:3, :3]
    prob = Problem(Q_A, 4, poses=[PoseTarget(goal, free_axis=np.array([0.0, 0.0, 1.0]))])
    fd_check(lambda Y: opt._equalities(Y, prob, var), X, var, n, tol=5e-4)


@pytest.mark.parametrize("kind", ["level", "axis"])
def test_path_orientation_residual_jacobian(kin, scene, kind):
    """Level: exact.  Axis: first-order in the off-axis error, checked on a path that turns
    0.8 rad about the allowed axis and leaves it by ~0.01 rad."""
    opt = TrajectoryOptimiser(kin, scene)
    X = resample(np.array([Q_A, Q_B]), 4)
    var, n = variables(4)
    if kind == "axis":
        X = np.array([Q_A + np.array([0.8 * k / 3, 0, 0, 0, 0, 0, 0.01 * k]) for k in range(4)])
    c = PathConstraint(kind, np.array([0.0, 0.0, 1.0]), np.radians(2.0),
                       reference=kin.fk(Q_A)[:3, :3] if kind == "axis" else None)
    prob = Problem(Q_A, 4, path=[c])
    fd_check(lambda Y: opt._inequalities(Y, prob, var)[0], X, var, n, tol=5e-4)


def test_collision_hinge_jacobian(kin, scene):
    """The signed-distance gradient from the contact normal and the point Jacobian."""
    T = kin.fk(Q_A)
    scene.add_box("block", Pose(T[:3, 3] + np.array([0.0, 0.0, -0.09]), np.array([0, 0, 0, 1.0])),
                  np.array([0.05, 0.05, 0.02]))
    opt = TrajectoryOptimiser(kin, scene)
    X = np.array([Q_A, Q_A + 0.01])
    var, n = variables(2)
    prob = Problem(Q_A, 2, safety=0.05)
    rows = opt._inequalities(X, prob, var)[0]
    assert rows.r, "the block must be within the hinge distance"
    fd_check(lambda Y: opt._inequalities(Y, prob, var)[0], X, var, n, eps=1e-5, tol=5e-3)


def test_smooth_cost_quadratic_matches_the_cost(kin, scene):
    opt = TrajectoryOptimiser(kin, scene)
    X = resample(np.array([Q_A, Q_B]), 6)
    var, _ = variables(6)
    var[-1] = -1                                   # a fixed goal
    P, c = opt._smooth_qp(6, var, X, Q_A)
    rng = np.random.default_rng(0)
    x_of = lambda Y: np.concatenate([Y[t] for t in range(1, 5)])  # noqa: E731
    Y = X.copy()
    Y[1:5] += rng.normal(0, 0.1, (4, 7))
    model = lambda Z: 0.5 * x_of(Z) @ (P @ x_of(Z)) + c @ x_of(Z)  # noqa: E731
    assert np.isclose(model(Y) - model(X), opt._smooth_cost(Y, Q_A) - opt._smooth_cost(X, Q_A))


def test_unconstrained_optimum_is_the_evenly_spaced_straight_line(kin, scene):
    opt = TrajectoryOptimiser(kin, scene)
    opt.s.q2 = 0.0
    rng = np.random.default_rng(1)
    seed = resample(np.array([Q_A, Q_B]), 10) + np.vstack([np.zeros(7), rng.normal(0, 0.15, (8, 7)),
                                                          np.zeros(7)])
    res = opt.optimise(Problem(Q_A, 10, q_goal=Q_B), seed)
    assert res.success, res.reason
    assert np.allclose(res.q, resample(np.array([Q_A, Q_B]), 10), atol=2e-3)


def test_level_goal_is_reached_and_every_waypoint_is_level(kin, scene):
    q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
    goal = kin.fk(q0)
    goal[:3, 3] += [0.05, 0.3, 0.1]
    cons = Constraints("level", np.radians(2.0))
    opt = TrajectoryOptimiser(kin, scene)
    seed = np.array([q0, kin.ik(goal, q0).q + np.array([0, 0, 0, 0, 0.3, 0, 0])])
    prob = Problem(q0, 15, poses=[PoseTarget(goal, free_axis=cons.goal_free_axis)],
                   path=cons.path_constraints(kin, q0))
    res = opt.optimise(prob, seed)
    assert res.success, res.reason
    assert np.linalg.norm(kin.fk(res.q[-1])[:3, 3] - goal[:3, 3]) < 3e-3
    assert cons.worst_violation(kin, res.q, q0) <= np.radians(2.0) * 1.01


def test_level_transport_executed_in_pybullet_stays_level():
    world = {"physics": {"rate_hz": 240},
             "entities": [{"kind": "robot", "name": "arm", "description": "franka_panda",
                           "base": {"position": [0, 0, 0.6]},
                           "named_configs": {"home": [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]}}]}
    backend, ctx = make_backend(seed=0, world=world)
    try:
        cons = run_skill(SetConstraints, ctx, kind="level", tolerance=3.0).outputs["constraints"]
        q0, _ = backend.robot.joint_state()
        goal = backend.robot.kin.fk(q0)
        goal[:3, 3] += [0.1, 0.25, 0.05]
        plan = run_skill(IsConstrainedMotionPossible, ctx, start=q0, goal=goal, constraints=cons)
        assert plan.status == Status.SUCCESS, plan.reason
        skill = Execute(ctx)
        assert skill.start({"traj": plan.outputs["traj"]}).status == Status.RUNNING
        worst = 0.0
        while True:
            backend.advance(1 / 240)
            state = p.getLinkState(backend.robot.body, 11, physicsClientId=backend.client)
            R = np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
            worst = max(worst, np.degrees(np.arccos(min(1.0, abs(R[2, 2])))))
            res = skill.tick()
            if res.status != Status.RUNNING:
                break
        assert res.status == Status.SUCCESS, res.reason
        assert worst <= 3.0
        assert np.linalg.norm(backend.robot.tcp_pose()[:3, 3] - goal[:3, 3]) < 0.01
    finally:
        backend.close()


def test_unreachable_constrained_goal_fails_with_a_reason():
    world = {"physics": {"rate_hz": 240},
             "entities": [{"kind": "robot", "name": "arm", "description": "franka_panda",
                           "base": {"position": [0, 0, 0.6]},
                           "named_configs": {"home": Q_A.tolist()}}]}
    backend, ctx = make_backend(seed=0, world=world)
    try:
        far = Pose(np.array([1.5, 0.0, 1.0]), np.array([1.0, 0, 0, 0])).matrix()
        res = run_skill(IsConstrainedMotionPossible, ctx, start=Q_A, goal=far,
                        constraints=Constraints("level", np.radians(3.0)))
        assert res.status == Status.FAILURE and "IK" in res.reason
        bad = run_skill(SetConstraints, ctx, kind="sideways", tolerance=3.0)
        assert bad.status == Status.FAILURE and "unknown constraint kind" in bad.reason
    finally:
        backend.close()
