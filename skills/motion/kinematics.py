"""Arm kinematics with pinocchio: forward kinematics, frame Jacobians and damped-least-squares IK.

The model is built from the robot description's URDF (skills/robots), the same file pybullet
simulates, reduced to the arm joints (the finger joints locked), so the planner and the
simulator agree on the geometry.  Any number of arm joints (6 or 7 here).  The robot's base
pose in the world is applied here, so callers speak world coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from adl_exec.geometry import Pose
from adl_exec.interfaces import MountBox
from skills.robots import RobotDescription, load
from skills.robots.franka import ACC, ARM, JERK, URDF

# The Panda's names, kept for the benchmarks that speak to the Panda by name.
PANDA_URDF = URDF
ARM_JOINTS = ARM
TCP_FRAME = "panda_grasptarget"
ACC_LIMITS = np.array(ACC)
JERK_LIMITS = np.array(JERK)


@dataclass
class IKResult:
    q: np.ndarray
    success: bool
    position_error: float
    rotation_error: float
    iterations: int


class RobotKinematics:
    """Arm-only kinematic model (``dof`` joints) of the described robot mounted at ``base``."""

    def __init__(self, description: RobotDescription, base: Pose,
                 mount: tuple[MountBox, ...] = ()) -> None:
        self.description = description
        self.urdf = description.urdf
        self._mount = tuple(mount)
        full = pin.buildModelFromUrdf(self.urdf)
        arm = description.arm_joints
        lock = [full.getJointId(n) for n in full.names if n not in arm and n != "universe"]
        self.model = pin.buildReducedModel(full, lock, pin.neutral(full))
        if self.model.nq != len(arm) or self.model.nv != len(arm):
            raise ValueError(f"{description.name}: the reduced model has nq={self.model.nq}, "
                             f"nv={self.model.nv} for {len(arm)} arm joints (unbounded joints?)")
        self.data = self.model.createData()
        self.dof = len(arm)
        self.tcp = self.model.getFrameId(description.tool_frame)
        self.base = base.matrix()
        self.base_inv = np.linalg.inv(self.base)
        self.lower = self.model.lowerPositionLimit.copy()
        self.upper = self.model.upperPositionLimit.copy()
        self.mid = (self.lower + self.upper) / 2
        self.half_range = (self.upper - self.lower) / 2
        self.vel_limits = self.model.velocityLimit.copy()
        self.acc_limits = np.asarray(description.acc_limits, float).copy()
        self.jerk_limits = np.asarray(description.jerk_limits, float).copy()
        self._seed_yaw = self._seed_azimuths()

    def _seed_azimuths(self) -> tuple[float, list[float]]:
        """The yaw joint's sense (+1: positive q turns the tool counter-clockwise about the
        base's z) and each seed posture's tool azimuth in the base frame (rad)."""
        j = self.description.yaw_joint
        azimuths = []
        for s in self.description.seed_postures:
            pin.framesForwardKinematics(self.model, self.data, np.asarray(s, float))
            t = self.data.oMf[self.tcp].translation
            azimuths.append(round(float(np.arctan2(t[1], t[0])), 6))
        seeds = self.description.seed_postures
        q = np.array(seeds[0] if seeds else self.mid, float)
        pin.framesForwardKinematics(self.model, self.data, q)
        t0 = self.data.oMf[self.tcp].translation.copy()
        q[j] += 0.01
        pin.framesForwardKinematics(self.model, self.data, q)
        t1 = self.data.oMf[self.tcp].translation
        turn = float(t0[0] * t1[1] - t0[1] * t1[0])   # z of t0 x t1
        return (1.0 if turn >= 0 else -1.0), azimuths

    def facing_seeds(self, yaw: float) -> list[np.ndarray]:
        """The description's seed postures turned (yaw joint) to face azimuth ``yaw`` (rad,
        base frame)."""
        sign, azimuths = self._seed_yaw
        j = self.description.yaw_joint
        out = []
        for s, a in zip(self.description.seed_postures, azimuths, strict=True):
            q = np.array(s, float)
            q[j] = s[j] + sign * (yaw - a)
            for turn in (-2 * np.pi, 2 * np.pi):   # a multi-turn joint: the turn inside limits
                if not self.lower[j] <= q[j] <= self.upper[j] and \
                        self.lower[j] <= q[j] + turn <= self.upper[j]:
                    q[j] += turn
            out.append(q)
        return out

    def set_base(self, base: Pose) -> None:
        """The base now stands at ``base`` (a mobile base drove): the mounting moves with it."""
        T_new = base.matrix()
        move = T_new @ self.base_inv
        self._mount = tuple(MountBox(b.name, move @ b.T_world_box, b.half_extents)
                            for b in self._mount)
        self.base = T_new
        self.base_inv = np.linalg.inv(T_new)

    @property
    def T_world_base(self) -> np.ndarray:
        """Where the arm's base is mounted in the world, 4x4."""
        return self.base.copy()

    @property
    def mount(self) -> tuple[MountBox, ...]:
        """The robot's own mounting geometry (known, not perceived)."""
        return self._mount

    def fk(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """World pose (4x4) of the TCP (or a named frame) at configuration ``q``."""
        fid = self.tcp if frame is None else self.model.getFrameId(frame)
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, float))
        return self.base @ self.data.oMf[fid].homogeneous

    def tcp_pose(self, q: np.ndarray) -> Pose:
        return Pose.from_matrix(self.fk(q))

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """6 x dof TCP Jacobian in the world-aligned frame at the TCP (linear rows first)."""
        q = np.asarray(q, float)
        J = pin.computeFrameJacobian(self.model, self.data, q, self.tcp, pin.LOCAL_WORLD_ALIGNED)
        R = self.base[:3, :3]
        return np.vstack([R @ J[:3], R @ J[3:]])

    def point_jacobian(self, q: np.ndarray, frame: int, point: np.ndarray) -> np.ndarray:
        """3 x dof world-frame Jacobian of a world ``point`` rigidly attached to ``frame``."""
        q = np.asarray(q, float)
        J = pin.computeFrameJacobian(self.model, self.data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        origin = self.data.oMf[frame].translation
        r = self.base_inv[:3, :3] @ np.asarray(point, float) + self.base_inv[:3, 3] - origin
        Jw = J[3:]
        # v_p = v_o + w x r  ->  rows of -[r]x Jw
        Jp = J[:3] + np.vstack([r[2] * Jw[1] - r[1] * Jw[2], r[0] * Jw[2] - r[2] * Jw[0],
                                 r[1] * Jw[0] - r[0] * Jw[1]])
        return self.base[:3, :3] @ Jp

    def limit_margin(self, q: np.ndarray) -> np.ndarray:
        """Per joint, the distance (rad) to the nearer limit."""
        return np.minimum(q - self.lower, self.upper - q)

    def centred_turns(self, q: np.ndarray) -> np.ndarray:
        """``q`` with each multi-turn joint (a range of a full turn or more: the JACO2's
        joints 1, 4 and 6) moved by whole turns to the equivalent angle nearest its range's
        centre: the same pose, with a turn of freedom either way for what follows (a goal at
        6.2 of +-6.28 rad leaves the level spoon transport no room to turn the wrist)."""
        out = np.array(q, float)
        span = self.upper - self.lower
        for j in np.flatnonzero(span >= 2 * np.pi - 1e-6):
            centre = 0.5 * (self.lower[j] + self.upper[j])
            out[j] -= 2 * np.pi * np.round((out[j] - centre) / (2 * np.pi))
            out[j] = float(np.clip(out[j], self.lower[j], self.upper[j]))
        return out

    def within_limits(self, q: np.ndarray, margin: float = 0.0) -> bool:
        return bool(np.all(q >= self.lower + margin) and np.all(q <= self.upper - margin))

    def ik(self, target: np.ndarray, seed: np.ndarray, *, free_axis: np.ndarray | None = None,
           pos_tol: float = 1e-3, rot_tol: float = 1e-2, max_iter: int = 100,
           damping: float = 1e-3, posture_gain: float = 0.05,
           fallback: bool = True) -> IKResult:
        """Damped least squares IK to a world pose ``target`` (4x4), joint limits clamped.

        ``free_axis`` (unit vector, world frame) leaves rotation about that axis unconstrained,
        e.g. a grasp that may spin about its approach direction.  ``posture_gain`` weighs a
        null-space drift towards mid-range; 0 gives the least joint motion (Cartesian paths).
        ``fallback`` runs bounded least squares when DLS stalls (costly: skip it when many
        seeds are tried anyway).
        """
        q = np.clip(np.asarray(seed, float).copy(), self.lower, self.upper)
        target_in_base = self.base_inv @ target
        goal = pin.SE3(target_in_base[:3, :3], target_in_base[:3, 3])
        e_pos = e_rot = np.inf
        for it in range(max_iter):
            pin.framesForwardKinematics(self.model, self.data, q)
            cur = self.data.oMf[self.tcp]
            e_p = goal.translation - cur.translation
            e_r = cur.rotation @ pin.log3(cur.rotation.T @ goal.rotation)
            if free_axis is not None:
                a = self.base_inv[:3, :3] @ free_axis
                e_r = e_r - a * (a @ e_r)
            e_pos, e_rot = float(np.linalg.norm(e_p)), float(np.linalg.norm(e_r))
            if e_pos < pos_tol and e_rot < rot_tol:
                return IKResult(q, True, e_pos, e_rot, it)
            J = pin.computeFrameJacobian(self.model, self.data, q, self.tcp,
                                         pin.LOCAL_WORLD_ALIGNED)
            if free_axis is not None:
                a = self.base_inv[:3, :3] @ free_axis
                P = np.eye(3) - np.outer(a, a)
                J = np.vstack([J[:3], P @ J[3:]])
            err = np.concatenate([e_p, e_r])
            J_pinv = J.T @ np.linalg.inv(J @ J.T + damping * np.eye(6))
            # secondary task in the null space: drift towards the middle of the joint ranges,
            # which keeps long Cartesian paths (turn, pull) away from the limits
            # (faded out near the goal, where the damped pseudo-inverse's null space leaks)
            gain = posture_gain * min(1.0, e_pos / 0.01)
            null = np.eye(self.dof) - J_pinv @ J
            dq = J_pinv @ err + null @ (gain * (self.mid - q) / self.half_range)
            step = np.max(np.abs(dq))
            if step > 0.3:
                dq *= 0.3 / step
            q = np.clip(q + dq, self.lower, self.upper)
        if not fallback:
            return IKResult(q, False, e_pos, e_rot, max_iter)
        return self._ik_bounded(goal, q, free_axis, pos_tol, rot_tol)

    def _ik_bounded(self, goal: pin.SE3, seed: np.ndarray, free_axis: np.ndarray | None,
                    pos_tol: float, rot_tol: float) -> IKResult:
        """Fallback when clamped DLS stalls at a joint limit: bounded least squares (scipy TRF)."""
        a = None if free_axis is None else self.base_inv[:3, :3] @ free_axis

        def residual(q: np.ndarray) -> np.ndarray:
            pin.framesForwardKinematics(self.model, self.data, q)
            cur = self.data.oMf[self.tcp]
            e_r = cur.rotation @ pin.log3(cur.rotation.T @ goal.rotation)
            if a is not None:
                e_r = e_r - a * (a @ e_r)
            return np.concatenate([cur.translation - goal.translation, -0.3 * e_r])

        def jac(q: np.ndarray) -> np.ndarray:
            J = pin.computeFrameJacobian(self.model, self.data, q, self.tcp,
                                         pin.LOCAL_WORLD_ALIGNED)
            Jr = J[3:] if a is None else (np.eye(3) - np.outer(a, a)) @ J[3:]
            return np.vstack([J[:3], 0.3 * Jr])

        eps = 1e-6
        x0 = np.clip(seed, self.lower + eps, self.upper - eps)
        sol = least_squares(residual, x0, jac=jac, bounds=(self.lower, self.upper),
                            method="trf", xtol=1e-10, ftol=1e-10, max_nfev=100)
        r = residual(sol.x)
        e_pos, e_rot = float(np.linalg.norm(r[:3])), float(np.linalg.norm(r[3:]) / 0.3)
        return IKResult(sol.x, e_pos < pos_tol and e_rot < rot_tol, e_pos, e_rot, int(sol.nfev))


class PandaKinematics(RobotKinematics):
    """The Panda's model (franka_panda), as before the registry: ``PandaKinematics(base)``."""

    def __init__(self, base: Pose, urdf: str = PANDA_URDF,
                 mount: tuple[MountBox, ...] = ()) -> None:
        desc = load("franka_panda")
        if urdf != desc.urdf:
            desc = load(urdf)
        super().__init__(desc, base, mount)
