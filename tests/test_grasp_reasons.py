"""isGraspPossible says why a handle cannot be grasped for the whole task: the look-ahead's
phase and progress, and the measured shortfall when the hand cannot reach."""

import numpy as np
import pytest

from adl_exec.geometry import Pose
from skills.grasp import LookaheadFailure, reach_shortfall
from skills.motion.kinematics import PandaKinematics
from skills.motion.scene import PlanningScene
from skills.motion.service import MotionError, MotionService, OutOfReach

BASE = Pose(np.array([0.0, 0.0, 0.6]), np.array([0.0, 0.0, 0.0, 1.0]))
HOME = np.array([0.0, -1.0, 0.0, -2.7, 0.0, 1.75, 0.785])


def test_an_out_of_reach_pose_carries_its_shortfall_into_the_reason():
    err = OutOfReach("pull", 10, 25, 0.12, 3.0)
    assert isinstance(err, MotionError) and "pose 10/25 is out of reach" in str(err)
    assert LookaheadFailure("pull", 0.4, err).describe() == \
        "the pull needs the hand 0.12 m beyond reach at 10 deg of door swing"
    assert LookaheadFailure("turn", 0.1, OutOfReach("turn", 9, 45, 0.05, 0.0)).describe() == \
        "the turn needs the hand 0.05 m beyond reach at 9 deg of lever turn"
    near = LookaheadFailure("retreat", 0.8, OutOfReach("retreat", 2, 12, 0.001, 0.0))
    assert "not in a posture the joints allow" in near.describe()
    assert LookaheadFailure("pull", 0.3, MotionError("pull: collision")).describe() == \
        "pull: collision"


@pytest.fixture
def motion():
    scene = PlanningScene(BASE)
    yield MotionService(PandaKinematics(BASE), scene, 1 / 240)
    scene.close()


def test_the_shortfall_of_a_handle_beyond_reach_is_measured(motion):
    rng = np.random.default_rng(0)
    reach = float(np.linalg.norm(motion.kin.fk(HOME)[:3, 3] - BASE.position))
    T = np.eye(4)
    T[:3, 3] = BASE.position + np.array([1.40, 0.0, 0.3])   # ~1.43 m from the shoulder base
    T[:3, :3] = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], float)
    text = reach_shortfall(motion, [(T, T[:3, 2])], HOME, rng)
    assert text.startswith("the nearest grasp pose is ") and text.endswith(" m beyond reach")
    short = float(text.split()[5])
    # the Panda reaches ~0.85 m from its shoulder (0.333 m above the base): 0.4-0.7 m short
    assert 0.3 < short < 0.8 and reach < 1.4
    T_near = motion.kin.fk(np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.9, 0.785]))
    # a pose the arm can take: no shortfall, the reason is elsewhere
    assert reach_shortfall(motion, [(T_near, T_near[:3, 2])], HOME, rng) == \
        "the grasp poses are in reach, but no posture with a reachable pre-grasp"
