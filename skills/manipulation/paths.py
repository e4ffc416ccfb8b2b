"""Hand paths along a part's hypothesised joint: a straight line along a drawer's axis or an
arc about a door's hinge, turned into joint paths by the motion service, with the part's face
and handle moving along in the collision checks."""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.geometry import Pose, rotation_about
from skills.motion.carried import CarriedObstacles
from skills.motion.errors import MotionError, StoppedAtPose
from skills.motion.service import arc_poses, line_poses
from skills.motion.skills import retreat_pose
from skills.perception.articulated_types import PartEstimate

HELD = frozenset({"handle"})              # the gripper may touch the handle it holds
CLEARANCE_M = 0.015                       # m the moving arm keeps from everything else
BASE_LINKS = 1                            # links up to this one sit on the mount: not checked
MOVING = ("part:face", "handle:part")     # obstacles that move with the part


def goal_q(part: PartEstimate, slide_m: float, swing_deg: float) -> float:
    """The task's opening for the part's joint as now hypothesised, in joint units: ``slide_m``
    (m) if it slides, ``swing_deg`` (deg, as rad) if it swings -- so a task need not know which
    it is, and a hypothesis that changes on the way changes the goal with it."""
    return float(slide_m) if part.joint == "prismatic" else float(np.radians(swing_deg))


def hand_poses(part: PartEstimate, T0: np.ndarray, dq: float,
               turn_share: float = 1.0) -> list[np.ndarray]:
    """TCP poses from ``T0`` moving with the part by ``dq`` (m or rad) along its joint; about a
    hinge the hand turns by ``turn_share`` of the arc (a hand that holds the part turns with
    it; fingertips pushing it need not, and a long arc may leave the wrist no room to)."""
    axis = np.asarray(part.joint_axis, float)
    if part.joint == "prismatic":
        T1 = T0.copy()
        T1[:3, 3] += axis * dq
        return line_poses(T0, T1)
    poses = arc_poses(T0, np.asarray(part.joint_point, float), axis, dq, step_deg=0.75)
    if turn_share != 1.0:
        for k, T in enumerate(poses, 1):
            T[:3, :3] = rotation_about(axis, dq * turn_share * k / len(poses)) @ T0[:3, :3]
    return poses


def moved_pose(part: PartEstimate, pose: Pose, q_from: float, q_to: float) -> Pose:
    """An obstacle's pose carried with the part from opening ``q_from`` to ``q_to``."""
    R1, t1 = part.transform(q_to)
    R0, t0 = part.transform(q_from)
    R = R1 @ R0.T
    return Pose.from_rotation(R @ (pose.position - t0) + t1, R @ pose.rotation)


def joint_path(motion: Any, q_start: np.ndarray, part: PartEstimate, q_from: float,
               q_to: float, *, keep_moved: bool = False, turn_share: float = 1.0,
               near: frozenset[str] = frozenset()) -> tuple[np.ndarray, np.ndarray]:
    """Joint path (and the last TCP pose) taking the held part from ``q_from`` to ``q_to``;
    its face and handle move along in the checks (and stay moved with ``keep_moved``); the
    hand turns by ``turn_share`` of the arc (``hand_poses``); the arm may come nearer than
    the clearance to the obstacles ``near``, and the gripper touch them.  Raises
    MotionError."""
    scene = motion.scene
    T0 = motion.kin.fk(q_start)
    poses = hand_poses(part, T0, q_to - q_from, turn_share)
    with CarriedObstacles(scene, MOVING, keep_moved) as rest:

        def carry(i: int) -> None:
            q_i = q_from + (q_to - q_from) * (i + 1) / len(poses)
            for name, pose in rest.items():
                scene.move(name, moved_pose(part, pose, q_from, q_i))

        path = motion.cartesian_path(q_start, poses, kind="pull", allowed=HELD | near,
                                     before_check=carry, avoid_limits=True)
        for i, q in enumerate(path[1:]):   # and keep clear of all else but the part (the arm
            carry(i)                       # is stiff: a plan that shaves the pedestal hits it)
            close = [(link, d) for link, d, _, _ in scene.closest(q, HELD | {"part:face"} | near,
                                                                  CLEARANCE_M)
                     if link > BASE_LINKS]
            if close:
                link, d = min(close, key=lambda ld: ld[1])
                raise StoppedAtPose("pull", i + 1, len(poses), f"robot link {link} "
                                    f"{d * 1000:.0f} mm from an obstacle (< "
                                    f"{CLEARANCE_M * 100:.1f} cm) at pose {i + 1}/{len(poses)}")
    return path, poses[-1]


def retreat_failure(motion: Any, q: np.ndarray, distances: tuple[float, ...], *,
                    allowed: frozenset[str] = HELD, T: np.ndarray | None = None) -> None:
    """Back the hand off along its fingers from ``q`` (its TCP at ``T``, default the forward
    kinematics of ``q``) by the first of ``distances`` (m) that is free, touching only
    ``allowed``; raises the MotionError of the last when none is."""
    T = motion.kin.fk(q) if T is None else T
    for i, d in enumerate(distances):
        try:
            motion.cartesian_path(q, line_poses(T, retreat_pose(T, d)), kind="retreat",
                                  allowed=allowed)
            return
        except MotionError:
            if i == len(distances) - 1:
                raise
