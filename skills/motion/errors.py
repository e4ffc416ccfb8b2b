"""Why a motion request cannot be met: exceptions that carry where along the motion it failed."""

from __future__ import annotations


class MotionError(Exception):
    """A motion request that cannot be met, with the reason."""


class StoppedAtPose(MotionError):
    """A Cartesian motion that cannot go past its pose ``pose`` of ``poses`` (1-based): the
    poses before it were met (a collision, a posture jump there)."""

    def __init__(self, kind: str, pose: int, poses: int, reason: str) -> None:
        super().__init__(f"{kind}: {reason}")
        self.kind, self.pose, self.poses = kind, pose, poses


def reached_m(err: StoppedAtPose, full_m: float) -> float:
    """How far (m) a straight motion of ``full_m`` m, stopped by ``err``, got: to the last of
    its evenly spaced poses before the one it stopped at."""
    return full_m * (err.pose - 2) / max(err.poses - 1, 1)


class OutOfReach(StoppedAtPose):
    """A Cartesian motion's pose ``pose`` of ``poses`` that no joint configuration reaches:
    the IK's remaining position error (m) says by how much."""

    def __init__(self, kind: str, pose: int, poses: int, position_error_m: float,
                 rotation_error_deg: float) -> None:
        super().__init__(kind, pose, poses, f"pose {pose}/{poses} is out of reach (IK error "
                         f"{position_error_m * 1000:.1f} mm, {rotation_error_deg:.1f} deg)")
        self.position_error_m, self.rotation_error_deg = position_error_m, rotation_error_deg


class JointLimitReached(StoppedAtPose):
    """A Cartesian motion's pose ``pose`` of ``poses`` puts joint ``joint`` (0-based) at
    ``value`` rad, within the safety band of its limit."""

    def __init__(self, kind: str, pose: int, poses: int, joint: int, value: float) -> None:
        super().__init__(kind, pose, poses, f"pose {pose}/{poses} puts joint {joint + 1} at "
                         f"its limit ({value:.2f} rad)")
        self.joint, self.value = joint, value
