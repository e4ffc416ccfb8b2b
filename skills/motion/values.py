"""Values bound by the motion and grasp skills: arm poses and grasps (with joint solutions)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adl_exec.geometry import Pose


@dataclass
class ArmPose:
    """An end-effector pose (world 4x4) together with the joint configuration that reaches it."""

    T: np.ndarray
    q: np.ndarray

    def to_log(self) -> dict:
        return {"tcp": Pose.from_matrix(self.T).to_dict(), "q": np.round(self.q, 3).tolist()}


@dataclass
class Grasp:
    """A grasp: where to stand off (pre-grasp), where to close the fingers, and on what."""

    target: str
    pre: ArmPose
    grasp: ArmPose
    approach: np.ndarray       # unit vector, world frame, the direction the hand moves in
    width: float               # expected finger opening on the object (m)

    @property
    def q(self) -> np.ndarray:
        return self.grasp.q

    @property
    def T(self) -> np.ndarray:
        return self.grasp.T

    def to_log(self) -> dict:
        return {"target": self.target, "pre": self.pre.to_log(), "grasp": self.grasp.to_log(),
                "approach": np.round(self.approach, 3).tolist(), "width": round(self.width, 4)}


@dataclass
class HeldObject:
    """An object in the hand: ``T_tcp_obj`` places its frame (the spoon frame of
    skills/spoon_model.py for the spoon) in the TCP frame, as estimated at the grasp."""

    name: str
    T_tcp_obj: np.ndarray
    located: bool = False   # corrected by a camera measurement since the grasp

    def frame_at(self, T_tcp: np.ndarray) -> np.ndarray:
        """The object's world frame when the TCP is at ``T_tcp``."""
        return np.asarray(T_tcp, float) @ self.T_tcp_obj

    def correct(self, offset: np.ndarray) -> None:
        """Move the object's frame by ``offset`` (m, along its own axes): the camera located
        it in the hand better than the grasp estimate (the spoon slides while the fingers
        close).  In place, so every skill holding this estimate sees the better one."""
        self.T_tcp_obj = self.T_tcp_obj.copy()
        self.T_tcp_obj[:3, 3] += self.T_tcp_obj[:3, :3] @ np.asarray(offset, float)
        self.located = True

    def to_log(self) -> dict:
        return {"name": self.name, "T_tcp_obj": np.round(self.T_tcp_obj, 4).tolist(),
                "located": self.located}


NEAR_START = 0.15   # rad: an arm this close to a symbolic pose is "at" it (contact pushes it)


def start_config(value: object | None, q_now: np.ndarray) -> np.ndarray:
    """Where a motion planned from the symbolic pose ``value`` starts.

    The measured configuration when the arm is within NEAR_START of the pose: the arm is there,
    give or take what contact did to it (food and a bowl push a compliant arm a few hundredths
    of a radian), and execute() refuses a trajectory that starts away from the measured state.
    Otherwise the symbolic pose: a check that looks ahead to a pose the arm has not reached yet.
    No pose at all: the measured configuration.
    """
    if value is None:
        return np.asarray(q_now, float)
    q = config_of(value)
    return np.asarray(q_now, float) if np.max(np.abs(q_now - q)) < NEAR_START else q


def config_of(value: object) -> np.ndarray:
    """The joint configuration a pose-like value stands for (JointConfig, ArmPose or Grasp)."""
    q = getattr(value, "q", value)
    arr = np.asarray(q, float)
    if arr.ndim != 1 or not 3 <= arr.shape[0] <= 9:
        raise TypeError(f"expected a joint configuration of an arm (one value per joint) or "
                        f"an arm pose, got {type(value).__name__} of shape {arr.shape}")
    return arr


@dataclass(frozen=True)
class SweptMotion:
    """A planned sweep of the hand about a line: a lever turn about its pivot, or a door pull
    about the hinge.  ``point`` and ``axis`` (unit) in the world frame, m; ``angle`` in rad;
    ``T_world_tcp_start`` / ``T_world_tcp_end`` the hand's poses at its ends, when planned
    (a look-ahead leaves them out).  The sensors check the hand against it."""

    point: np.ndarray
    axis: np.ndarray
    angle: float
    T_world_tcp_start: np.ndarray | None = None
    T_world_tcp_end: np.ndarray | None = None

    def to_log(self) -> dict:
        return {"point": np.round(self.point, 4).tolist(), "axis": np.round(self.axis, 4).tolist(),
                "angle_deg": round(float(np.degrees(self.angle)), 2)}
