"""The simulated arm (any robot description; the Panda by default): joint encoders,
position-controlled joints, a two-finger gripper with tactile contact sensing, and the arm
controllers (hold, track a trajectory, brake).

Controllers are stepped at the physics rate by the backend, so trajectories are tracked at
240 Hz whatever the behaviour-tree tick rate is.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pybullet as p
from ruckig import ControlInterface, InputParameter, OutputParameter, Ruckig
from ruckig import Result as RuckigResult

from adl_exec.geometry import Pose
from adl_exec.interfaces import ContactHit
from skills.motion.kinematics import RobotKinematics
from skills.motion.scene import RobotIndices
from skills.motion.timing import rest_to_rest, ruckig_rollout
from skills.motion.types import Trajectory
from skills.robots import RobotDescription, load

TOUCH_EASE_M = 0.004       # m: a guarded approach that touched eases off this much along its
TOUCH_EASE_RAD = 0.02      #   path (or this much joint travel): it rests at the lips, not pressing
GRIPPER_MAX_WIDTH = 0.08   # m: the Panda hand's (a SimRobot's own is description.gripper's)
# (client, body) -> the gripper's link indices of every SimRobot built in this process, for the
# evaluator's safety monitor, which knows the robot by its body only
_GRIPPER_LINKS: dict[tuple[int, int], frozenset[int]] = {}


def gripper_links_of(client: int, body: int) -> frozenset[int]:
    """The gripper links of the simulated robot ``body`` in ``client`` (pybullet indices)."""
    return _GRIPPER_LINKS[(client, body)]


class HoldController:
    """Hold a configuration (zero velocity)."""

    def __init__(self, q: np.ndarray) -> None:
        self.q = np.asarray(q, float).copy()

    def command(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return self.q, np.zeros_like(self.q)

    done = True


class TrackController:
    """Follow a time-stamped trajectory that starts at sim time ``t0``."""

    def __init__(self, traj: Trajectory, t0: float) -> None:
        self.traj, self.t0 = traj, t0
        self.done = False

    def command(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        rel = t - self.t0
        self.done = rel >= self.traj.duration
        return self.traj.sample(rel)


class BrakeController:
    """A jerk-limited stop (ruckig, velocity interface) from the state at ``t0`` to standstill."""

    def __init__(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, t0: float, dt: float,
                 vmax: np.ndarray, amax: np.ndarray, jmax: np.ndarray) -> None:
        dof = len(q)
        otg, inp, out = Ruckig(dof, dt), InputParameter(dof), OutputParameter(dof)
        inp.control_interface = ControlInterface.Velocity
        inp.current_position = [float(v) for v in q]
        inp.current_velocity = [float(v) for v in np.clip(qd, -vmax, vmax)]
        inp.current_acceleration = [float(v) for v in np.clip(qdd, -amax, amax)]
        inp.target_velocity = [0.0] * dof
        inp.target_acceleration = [0.0] * dof
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = (
            [float(v) for v in vmax], [float(v) for v in amax], [float(v) for v in jmax])
        self.q, self.qd, _ = ruckig_rollout(otg, inp, out, np.asarray(q, float),
                                            np.asarray(qd, float), 10_000)
        self.t0, self.dt = t0, dt
        self.duration = (len(self.q) - 1) * dt
        self.done = False

    def command(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        i = min(int(round((t - self.t0) / self.dt)), len(self.q) - 1)
        self.done = i >= len(self.q) - 1
        return self.q[i], self.qd[i]


class RetractController:
    """Hold at once, then back off along the path just travelled.  The command stops dead at
    the measured position of ``t0`` (the joints' own velocity loop brakes with their full
    torque: a jerk-limited stop would drive on into the contact for tens of milliseconds),
    then a jerk-limited move (ruckig, position interface) goes back to ``q_back``, an earlier
    point of the trajectory that met the contact."""

    def __init__(self, q: np.ndarray, q_back: np.ndarray, t0: float, dt: float,
                 vmax: np.ndarray, amax: np.ndarray, jmax: np.ndarray) -> None:
        dof = len(q)
        self.q, self.qd, result = rest_to_rest(q, q_back, vmax, amax, jmax, dt, 10_000)
        if result not in (RuckigResult.Finished, RuckigResult.Working):
            self.q, self.qd = np.asarray(q, float)[None], np.zeros((1, dof))
        self.t0, self.dt = t0, dt
        self.done = False

    def command(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        i = min(int(round((t - self.t0) / self.dt)), len(self.q) - 1)
        self.done = i >= len(self.q) - 1
        return self.q[i], self.qd[i]


@dataclass
class ContactGuard:
    """The controller's contact reflex, armed for one tracked trajectory and checked every
    physics step (240 Hz), not every tree tick: a contact that is not allowed and pushes
    harder than ``limit_n`` N -- or is rising faster than ``rate_n_s`` N/s past ``onset_n`` N
    (a hit, not a brush) -- switches the arm at once to a retract controller."""

    track: TrackController
    gripper_allowed: bool
    limit_n: float = 5.0
    onset_n: float = 2.0
    rate_n_s: float = 400.0
    back_off_rad: float = 0.08      # joint travel to back off along the path (max over joints)
    back_off_m: float = 0.03        # ... or TCP travel, whichever comes first
    hit: ContactHit | None = None
    retract: RetractController | None = None
    touch_stop: tuple[float, float] | None = None   # (after s, N): a guarded approach
    touched: ContactHit | None = None
    _last_force: float = 0.0


@dataclass
class SimRobot:
    """The arm in the simulated world.  Everything here is what a real robot could sense."""

    client: int
    base: Pose
    home: np.ndarray
    dt: float
    body: int = -1
    controller: object = None
    gripper_target: float = -1.0                      # m; set to fully open when built
    gripper_force: float = 40.0
    description: RobotDescription | None = None       # None: franka_panda
    kin: RobotKinematics = field(init=False)
    idx: RobotIndices = field(init=False)
    # actuator-side fault hooks (set by skills/sim/faults.py, never by skills)
    q_offset: np.ndarray = field(init=False)          # added to the commanded joint targets
    stalled: dict = field(default_factory=dict)       # joint -> position it is stuck at
    gripper_open_override: bool = False               # fingers give way (a slip)
    # a soft-finger patch holding an object (skills/sim/feeding.py SoftGrip): the width the
    # object stops the pads at, and the pad forces the tactile sensors then report
    patch: tuple[float, tuple[float, float]] | None = None
    ignore_next_close: bool = False                   # the next close command does nothing
    allowed_contacts: frozenset = frozenset()         # what the running motion may touch
    held_bodies: frozenset = frozenset()              # held rigidly in the hand (the soft
    #   grip's): a push on them reaches the arm's joint-torque sensing as on the hand
    guard: ContactGuard | None = None                 # the contact reflex (set by execute)
    t: float = 0.0                                    # s: when the controller last stepped
    _last_qd: np.ndarray = field(init=False)
    _qdd: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        if self.description is None:
            self.description = load("franka_panda")
        desc = self.description
        self.body = p.loadURDF(desc.urdf, self.base.position.tolist(), self.base.quat.tolist(),
                               useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE,
                               physicsClientId=self.client)
        self.idx = RobotIndices.of(self.client, self.body, desc)
        _GRIPPER_LINKS[(self.client, self.body)] = self.idx.gripper_links
        self.kin = RobotKinematics(desc, self.base)
        for j, v in zip(self.idx.arm_joints, self.home, strict=True):
            p.resetJointState(self.body, j, float(v), physicsClientId=self.client)
        g = desc.gripper
        if self.gripper_target < 0:
            self.gripper_target = g.max_width
        for j, v in zip(self.idx.finger_joints, g.joint_positions(g.max_width), strict=True):
            p.resetJointState(self.body, j, v, physicsClientId=self.client)
        for link in sorted({k for pad in self.idx.pad_links for k in pad}):
            p.changeDynamics(self.body, link, lateralFriction=g.friction, spinningFriction=0.01,
                             physicsClientId=self.client)
        dof = desc.dof
        self.controller = HoldController(self.home)
        self.q_offset = np.zeros(dof)
        self._last_qd = np.zeros(dof)
        self._qdd = np.zeros(dof)
        self._efforts = [float(v) for v in desc.efforts]

    @property
    def max_width(self) -> float:
        """The gripper's widest opening, m."""
        assert self.description is not None
        return self.description.gripper.max_width

    # --- sensing (encoders, tactile) -------------------------------------------------------
    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        states = p.getJointStates(self.body, list(self.idx.arm_joints),
                                  physicsClientId=self.client)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def gripper_width(self) -> float:
        assert self.description is not None
        states = p.getJointStates(self.body, list(self.idx.finger_joints),
                                  physicsClientId=self.client)
        return self.description.gripper.width_of((states[0][0], states[1][0]))

    def finger_forces(self) -> tuple[float, float]:
        """Normal force (N) on each finger's pads, as a tactile sensor would report it."""
        if self.patch is not None:
            return self.patch[1]
        forces = []
        for pad in self.idx.pad_links:
            total = 0.0
            for link in pad:
                cs = p.getContactPoints(bodyA=self.body, linkIndexA=link,
                                        physicsClientId=self.client)
                total += sum(c[9] for c in cs if c[2] != self.body)
            forces.append(float(total))
        return forces[0], forces[1]

    def external_contacts(self, gripper_allowed: bool) -> list[tuple[int, float]]:
        """(link, force) of contacts with the environment that are not allowed right now."""
        bad = []
        for c in p.getContactPoints(bodyA=self.body, physicsClientId=self.client):
            if c[2] == self.body:
                continue
            if gripper_allowed and c[3] in self.idx.gripper_links:
                continue
            bad.append((int(c[3]), float(c[9])))
        return bad

    def external_contact_points(self, gripper_allowed: bool
                                ) -> list[tuple[int, float, np.ndarray, np.ndarray]]:
        """(link, force N, point on the link, normal toward the robot) of the contacts that
        are not allowed right now -- what a skin or joint-torque sensing would localise."""
        out = []
        for c in p.getContactPoints(bodyA=self.body, physicsClientId=self.client):
            if c[2] == self.body or (gripper_allowed and c[3] in self.idx.gripper_links):
                continue
            out.append((int(c[3]), float(c[9]), np.asarray(c[5], float),
                        np.asarray(c[7], float)))
        return out

    def held_contact(self) -> tuple[float, np.ndarray, np.ndarray] | None:
        """The hardest push (N, point, normal toward the robot) on a held object from
        anything but the robot: what the joint torques feel through the grip."""
        best = None
        for body in self.held_bodies:
            for c in p.getContactPoints(bodyA=body, physicsClientId=self.client):
                if c[2] == self.body or c[2] in self.held_bodies:
                    continue
                if best is None or c[9] > best[0]:
                    best = (float(c[9]), np.asarray(c[5], float), np.asarray(c[7], float))
        return best

    def tcp_pose(self) -> np.ndarray:
        return self.kin.fk(self.joint_state()[0])

    # --- actuation ------------------------------------------------------------------------
    def set_controller(self, controller: object) -> None:
        self.controller = controller

    def command_gripper(self, width: float, force: float = 40.0) -> None:
        if self.ignore_next_close and width < self.gripper_target:
            self.ignore_next_close = False
            return
        self.gripper_target = float(np.clip(width, 0.0, self.max_width))
        self.gripper_force = float(force)

    def brake(self, t: float) -> BrakeController:
        q, qd = self.joint_state()
        ctrl = BrakeController(q, qd, self._qdd, t, self.dt, self.kin.vel_limits,
                               self.kin.acc_limits * 0.5, self.kin.jerk_limits * 0.5)
        self.controller = ctrl
        return ctrl

    def step(self, t: float) -> None:
        """Send this physics step's joint commands (called before stepSimulation)."""
        q_des, qd_des = self.controller.command(t)
        q_des = np.asarray(q_des, float) + self.q_offset
        qd_des = np.asarray(qd_des, float).copy()
        for j, held in self.stalled.items():
            q_des[j], qd_des[j] = held, 0.0
        desc = self.description
        assert desc is not None
        dof, g = desc.dof, desc.gripper
        p.setJointMotorControlArray(
            self.body, list(self.idx.arm_joints), p.POSITION_CONTROL,
            targetPositions=[float(v) for v in q_des], targetVelocities=[float(v) for v in qd_des],
            forces=self._efforts, positionGains=[desc.position_gain] * dof,
            velocityGains=[desc.velocity_gain] * dof, physicsClientId=self.client)
        width = self.max_width if self.gripper_open_override else self.gripper_target
        if self.patch is not None:
            width = max(width, self.patch[0])     # the held handle stops the pads
        p.setJointMotorControlArray(
            self.body, list(self.idx.finger_joints), p.POSITION_CONTROL,
            targetPositions=list(g.joint_positions(width)),
            forces=[g.effort(self.gripper_force)] * 2,
            positionGains=[g.position_gain] * 2, physicsClientId=self.client)

    def after_step(self, t: float = 0.0) -> None:
        self.t = float(t)
        q, qd = self.joint_state()
        self._qdd = (qd - self._last_qd) / self.dt
        self._last_qd = qd
        guard = self.guard
        if guard is not None and guard.hit is None and self.controller is guard.track:
            self._check_contacts(guard, q, qd, t)

    def _check_contacts(self, guard: ContactGuard, q: np.ndarray, qd: np.ndarray,
                        t: float) -> None:
        if guard.touch_stop is not None and t - guard.track.t0 >= guard.touch_stop[0]:
            touch = self.held_contact()
            if touch is not None and touch[0] > guard.touch_stop[1]:
                guard.touched = ContactHit(min(self.idx.gripper_links), touch[0], 0.0, touch[1],
                                           touch[2], t)
                ease = replace(guard, back_off_m=TOUCH_EASE_M, back_off_rad=TOUCH_EASE_RAD)
                self.controller = RetractController(
                    q, self._back_along_path(ease, q, t), t, self.dt, self.kin.vel_limits * 0.3,
                    self.kin.acc_limits * 0.5, self.kin.jerk_limits * 0.5)
                return
        hits = self.external_contact_points(guard.gripper_allowed)
        force = max((h[1] for h in hits), default=0.0)
        rate = (force - guard._last_force) / self.dt
        guard._last_force = force
        if not (force > guard.limit_n or (force > guard.onset_n and rate > guard.rate_n_s)):
            return
        link, f, point, normal = max(hits, key=lambda h: h[1])
        guard.hit = ContactHit(link, f, rate, point, normal, t)
        q_back = self._back_along_path(guard, q, t)
        guard.retract = RetractController(q, q_back, t, self.dt, self.kin.vel_limits * 0.3,
                                          self.kin.acc_limits * 0.5, self.kin.jerk_limits * 0.5)
        self.controller = guard.retract

    def _back_along_path(self, guard: ContactGuard, q: np.ndarray, t: float) -> np.ndarray:
        """The trajectory's configuration some way back from the arm's: ``back_off_rad`` of
        joint travel or ``back_off_m`` of TCP travel, or its start."""
        traj = guard.track.traj
        k = int(np.clip(np.searchsorted(traj.t, t - guard.track.t0), 0, len(traj.q) - 1))
        # start from the sample nearest the arm (a hit may have pushed it behind the plan)
        k = int(np.argmin(np.max(np.abs(traj.q[:k + 1] - q), axis=1)))
        tcp = self.kin.fk(q)[:3, 3]
        for i in range(k, -1, -2):
            if (np.max(np.abs(traj.q[i] - q)) >= guard.back_off_rad
                    or np.linalg.norm(self.kin.fk(traj.q[i])[:3, 3] - tcp) >= guard.back_off_m):
                return traj.q[i].copy()
        return traj.q[0].copy()
