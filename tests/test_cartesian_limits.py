"""Cartesian paths and joint limits: the self-motion step stays in the Jacobian's null space
(finite differences) and moves near-limit joints back; a path that meets a limit without it
is followed with it; the motion service retries with it only when asked."""

import numpy as np
import pytest

from adl_exec.geometry import Pose
from skills.motion.cartesian import (
    AVOID_WITHIN_RAD,
    SELF_MOTION_STEP_RAD,
    follow_poses,
    self_motion_step,
)
from skills.motion.errors import JointLimitReached, MotionError
from skills.motion.kinematics import PandaKinematics
from skills.motion.scene import PlanningScene
from skills.motion.service import MotionService, arc_poses

BASE = Pose(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))


def _free(q):
    return None


@pytest.fixture(scope="module")
def kin():
    return PandaKinematics(BASE)


def test_the_step_moves_the_tcp_only_to_second_order(kin):
    rng = np.random.default_rng(3)
    moved_joints = 0
    for _ in range(30):
        q = kin.mid + rng.uniform(-0.3, 0.3, 7)          # only joint j is near a limit
        j = int(rng.integers(7))
        q[j] = kin.upper[j] - 0.05                       # deep in the band of its upper limit
        dq = self_motion_step(kin, q)
        null = np.linalg.svd(kin.jacobian(q))[2][6]       # the Panda's one self-motion
        if null[j] ** 2 < 1e-6:          # joint j takes no part in it (the Panda's elbow)
            assert not dq.any()
            continue
        moved_joints += 1
        depth = (AVOID_WITHIN_RAD - 0.05) / AVOID_WITHIN_RAD
        assert np.max(np.abs(dq)) == pytest.approx(SELF_MOTION_STEP_RAD * depth ** 2)
        assert dq[j] < 0                                 # away from that limit
        assert abs(abs(dq @ null) - np.linalg.norm(dq)) < 1e-9   # along the self-motion
        T0 = kin.fk(q)
        for eps in (1.0, 0.5):
            moved = np.linalg.norm(kin.fk(q + eps * dq)[:3, 3] - T0[:3, 3])
            assert moved < 2e-3 * eps ** 2 + 1e-9, moved   # no first-order term
    assert moved_joints >= 15


def test_no_step_far_from_the_limits(kin):
    q = kin.mid.copy()
    assert np.all(kin.limit_margin(q) > AVOID_WITHIN_RAD)
    assert not self_motion_step(kin, q).any()


def _a_path_that_meets_a_limit(kin, hit=_free):
    """The first random 40-deg arc (seeded) that plain IK follows into a joint limit and
    self-motion follows through, collision-free by ``hit``."""
    rng = np.random.default_rng(1)
    for _ in range(200):
        q0 = rng.uniform(kin.lower + 0.3, kin.upper - 0.3)
        T0 = kin.fk(q0)
        pivot = T0[:3, 3] + rng.normal(size=3) * 0.3
        axis = rng.normal(size=3)
        poses = arc_poses(T0, pivot, axis / np.linalg.norm(axis), np.radians(40))
        try:
            follow_poses(kin, hit, q0, poses, kind="arc")
        except JointLimitReached:
            try:
                follow_poses(kin, hit, q0, poses, kind="arc", self_motion=True)
            except MotionError:
                continue
            return q0, poses
        except MotionError:
            continue
    raise AssertionError("no arc in 200 meets a limit that self-motion avoids")


def test_self_motion_follows_a_path_plain_ik_drives_into_a_limit(kin):
    q0, poses = _a_path_that_meets_a_limit(kin)
    path = follow_poses(kin, _free, q0, poses, kind="arc", self_motion=True)
    assert len(path) == len(poses) + 1
    for q, T in zip(path[1:], poses, strict=True):
        assert np.linalg.norm(kin.fk(q)[:3, 3] - T[:3, 3]) < 1e-3
        assert kin.within_limits(q, 0.01)


def test_the_service_retries_only_when_asked(kin):
    scene = PlanningScene(BASE)
    try:
        q0, poses = _a_path_that_meets_a_limit(
            kin, lambda q: (scene.collisions(q) or [None])[0])
        motion = MotionService(kin, scene, dt=1 / 240)
        with pytest.raises(JointLimitReached) as err:
            motion.cartesian_path(q0, poses, kind="pull", allowed=frozenset())
        assert "at its limit" in str(err.value) and err.value.pose <= len(poses)
        path = motion.cartesian_path(q0, poses, kind="pull", allowed=frozenset(),
                                     avoid_limits=True)
        assert len(path) == len(poses) + 1
    finally:
        scene.close()
