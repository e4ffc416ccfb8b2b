"""A Cartesian step whose IK solution jumps: followed in sub-steps, a fast but continuous sweep
is kept and a flip to another IK branch is refused (skills/motion/cartesian.py).  The IK is a
stand-in whose solution is a known function of the pose's x (a steep ramp, or a step)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from skills.motion.cartesian import between, follow_poses, refine_step
from skills.motion.errors import StoppedAtPose

MAX_JUMP = 0.15


def pose_at(x: float) -> np.ndarray:
    T = np.eye(4)
    T[0, 3] = x
    return T


def fake_kin(solution):
    """IK that returns ``solution(x)`` (a joint vector) for a pose at ``x``."""
    def ik(T, seed, **_):
        return SimpleNamespace(q=solution(float(T[0, 3])), success=True,
                               position_error=0.0, rotation_error=0.0)
    lower, upper = np.full(2, -10.0), np.full(2, 10.0)
    return SimpleNamespace(ik=ik, fk=lambda q: pose_at(float(q[0]) / 40.0),
                           lower=lower, upper=upper,
                           within_limits=lambda q, m=0.0: True,
                           limit_margin=lambda q: np.minimum(q - lower, upper - q))


def ramp(x: float) -> np.ndarray:        # 0.4 rad over the 1 cm step: steep, continuous
    return np.array([40.0 * x, 0.0])


def flip(x: float) -> np.ndarray:        # another branch past x = 0.005
    return np.array([0.0, 0.0 if x < 0.005 else 1.0])


def test_between_ends_at_the_target_and_steps_evenly():
    poses = between(pose_at(0.0), pose_at(0.01), 5)
    assert len(poses) == 5 and np.isclose(poses[-1][0, 3], 0.01)
    assert np.allclose(np.diff([T[0, 3] for T in poses]), 0.002)


def test_a_continuous_sweep_is_kept_and_a_branch_flip_refused():
    sweep = refine_step(fake_kin(ramp), ramp(0.0), pose_at(0.0), pose_at(0.01), MAX_JUMP)
    assert sweep is not None and np.allclose(sweep[-1], ramp(0.01))
    assert max(np.max(np.abs(b - a)) for a, b in zip([ramp(0.0), *sweep], sweep, strict=False)) \
        < MAX_JUMP / 2
    assert refine_step(fake_kin(flip), flip(0.0), pose_at(0.0), pose_at(0.01), MAX_JUMP) is None


def test_follow_poses_takes_the_sweep_and_checks_its_sub_steps():
    kin = fake_kin(ramp)
    hits: list[np.ndarray] = []
    path = follow_poses(kin, lambda q: hits.append(q) and None, ramp(0.0), [pose_at(0.01)],
                        kind="pull")
    assert len(path) == 1 + 6 and len(hits) == 6          # every sub-step collision-checked
    try:
        follow_poses(fake_kin(flip), lambda q: None, flip(0.0), [pose_at(0.01)], kind="pull")
    except StoppedAtPose as err:
        assert "jump" in str(err) and "singularity" in str(err)
    else:
        raise AssertionError("a branch flip was followed")
