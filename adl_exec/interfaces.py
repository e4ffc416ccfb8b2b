"""What a skill may touch: small Protocols for the robot, its sensors and the clock.

A skill reaches hardware (simulated or real) only through these.  The pybullet backend
implements them in ``skills/sim/``; a real arm and camera would implement the same ones.  The
values they exchange (frames, contact hits) are plain data defined here or in perception, so
skills, perception and the planner import no simulator.  The evaluator side (ground truth, the
safety monitor, the simulated user) is ``Evaluator``: only the runner holds it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Clock(Protocol):
    """The robot's clock.  In simulation it is sim time; it moves only between tree ticks."""

    @property
    def time(self) -> float:
        """Seconds since the world was built."""
        ...

    @property
    def dt(self) -> float:
        """Control period in seconds (one physics step in simulation)."""
        ...


@dataclass(frozen=True)
class ReflexSettings:
    """How the arm's contact reflex reacts while it tracks one trajectory (checked every
    control period): a contact that is not allowed and pushes harder than ``limit_n`` N, or
    rises faster than ``rate_n_s`` N/s past ``onset_n`` N, stops the arm and backs it off
    ``back_off_rad`` of joint travel or ``back_off_m`` of TCP travel along the path it came."""

    limit_n: float = 5.0
    onset_n: float = 2.0
    rate_n_s: float = 400.0
    back_off_rad: float = 0.08
    back_off_m: float = 0.03


@dataclass(frozen=True)
class ContactHit:
    """What the contact reflex felt: link index, force (N), rate (N/s), where on the link
    (world, m), the contact normal pointing from the thing hit toward the robot, and when."""

    link: int
    force_n: float
    rate_n_s: float
    point: np.ndarray
    normal: np.ndarray
    t: float


class Tracking(Protocol):
    """A trajectory the arm is tracking (returned by ``Arm.track``)."""

    @property
    def done(self) -> bool:
        """The trajectory's last sample has been commanded."""
        ...

    @property
    def hit(self) -> ContactHit | None:
        """The contact that stopped the arm, if the reflex fired."""
        ...

    @property
    def retracted(self) -> bool:
        """After a hit: the back-off move has been commanded to its end."""
        ...

    @property
    def touched(self) -> ContactHit | None:
        """The touch that ended a guarded approach (the trajectory's ``touch_stop``): the arm
        braked to a stop there, with no back-off."""
        ...


@runtime_checkable
class Arm(Protocol):
    """The arm: encoders, a trajectory tracker with a contact reflex, a brake."""

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (rad) and velocities (rad/s) from the encoders."""
        ...

    def tcp_pose(self) -> np.ndarray:
        """T_world_tcp (4x4) from the encoders through the robot model."""
        ...

    def track(self, traj: Any, t0: float, reflex: ReflexSettings | None = None) -> Tracking:
        """Track ``traj`` (a skills.motion.types.Trajectory) starting at time ``t0`` (s); the
        contact reflex is armed with ``reflex`` unless it is None."""
        ...

    def brake(self) -> None:
        """Bring the arm to a jerk-limited stop from wherever it is, and hold it there."""
        ...

    def allow_contacts(self, names: frozenset[str]) -> None:
        """The named obstacles the running motion may touch with the gripper (empty: none)."""
        ...

    def end_motion(self) -> None:
        """The tracked motion is over: disarm its contact reflex and allow no contacts."""
        ...

    def external_contacts(self, gripper_allowed: bool) -> list[tuple[int, float]]:
        """(link, force N) of contacts with the environment not allowed right now."""
        ...


@runtime_checkable
class Gripper(Protocol):
    """A parallel gripper with pad-force (tactile) sensing."""

    @property
    def max_width(self) -> float:
        """Widest opening, m."""
        ...

    def command(self, width: float, force: float = 40.0) -> None:
        """Move the fingers toward ``width`` (m) with at most ``force`` (N) per finger."""
        ...

    def width(self) -> float:
        """Current opening between the pads, m."""
        ...

    def pad_forces(self) -> tuple[float, float]:
        """Normal force on each finger pad, N."""
        ...


@dataclass(frozen=True)
class CameraView:
    """A named place the camera can look from: eye position and look-at point, world m."""

    position: tuple[float, float, float]
    look_at: tuple[float, float, float]


@runtime_checkable
class RGBDCamera(Protocol):
    """An RGB-D camera, possibly on a pan-tilt head with named views."""

    @property
    def name(self) -> str: ...

    def capture(self) -> Any:
        """One frame (skills.perception.frame.RGBDFrame), stamped with the clock's time."""
        ...

    def views(self) -> Mapping[str, CameraView]:
        """The named views this camera can be pointed at."""
        ...

    def current_view(self) -> CameraView:
        """Where the camera looks from now."""
        ...

    def point_at(self, view: CameraView) -> None:
        """Move the camera (head) to look from ``view``."""
        ...


@dataclass(frozen=True)
class MountBox:
    """A box of the robot's own mounting (pedestal, wheelchair frame): known, not perceived.
    ``T_world_box`` is its centre pose, ``half_extents`` in m."""

    name: str
    T_world_box: np.ndarray
    half_extents: np.ndarray


@dataclass(frozen=True)
class PlanarPose:
    """Where a mobile base stands on the floor: the arm base's x, y (world, m) and its yaw
    about world z (rad)."""

    x: float
    y: float
    yaw: float

    def distance(self, other: PlanarPose) -> float:
        """Planar distance to ``other``, m."""
        return float(np.hypot(other.x - self.x, other.y - self.y))


@dataclass(frozen=True)
class DriveSpec:
    """What a mobile base can do and where it may go: its model (``holonomic`` or
    ``differential``), top speed (m/s), yaw rate (rad/s) and acceleration (m/s^2); where a
    placement is searched: up to ``search_radius`` m and ``search_yaw`` rad from where it
    stands, ``samples`` candidate poses, inside ``region`` ((x_lo, x_hi), (y_lo, y_hi)) world
    m when given; ``clearance`` m it keeps from obstacles; ``carries_cameras``: the cameras
    ride on the base (they keep their pose relative to it)."""

    model: str
    max_speed: float
    max_yaw_rate: float
    max_accel: float
    search_radius: float
    search_yaw: float
    samples: int
    clearance: float
    region: tuple[tuple[float, float], tuple[float, float]] | None = None
    carries_cameras: bool = False


class BaseMotion(Protocol):
    """A drive the base is carrying out (returned by ``Base.drive``)."""

    @property
    def done(self) -> bool:
        """The base has reached the path's end and stands still."""
        ...

    @property
    def hit(self) -> str | None:
        """What the base (or the arm on it) touched, if a contact stopped it."""
        ...


@runtime_checkable
class Base(Protocol):
    """A mobile base the arm is mounted on (a powered wheelchair): odometry, a path follower
    at its own speed limits, a brake."""

    @property
    def spec(self) -> DriveSpec:
        """Its drive model, limits and placement search region."""
        ...

    def pose(self) -> PlanarPose:
        """Where the base stands now (odometry)."""
        ...

    def drive(self, path: list[PlanarPose], t0: float) -> BaseMotion:
        """Follow the planar ``path`` (its first pose where the base stands) from time ``t0``
        (s), within the drive's limits, stopping on any contact."""
        ...

    def stop(self) -> None:
        """Brake the base to a standstill where it is."""
        ...


@runtime_checkable
class RobotModel(Protocol):
    """The arm's kinematics, limits and collision description, built from its URDF by
    pinocchio -- independent of any simulator."""

    urdf: str
    lower: np.ndarray
    upper: np.ndarray
    vel_limits: np.ndarray
    acc_limits: np.ndarray
    jerk_limits: np.ndarray

    @property
    def T_world_base(self) -> np.ndarray:
        """Where the arm's base is mounted, 4x4."""
        ...

    @property
    def mount(self) -> tuple[MountBox, ...]:
        """The robot's own mounting geometry."""
        ...

    def fk(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """T_world_frame (4x4) at ``q``; the tool frame when ``frame`` is None."""
        ...

    def ik(self, T_world_tcp: np.ndarray, q0: np.ndarray, **kwargs: Any) -> Any:
        """Joint solution near ``q0`` reaching ``T_world_tcp`` (an IKResult)."""
        ...


@runtime_checkable
class Evaluator(Protocol):
    """The simulator's truth and the simulated world's people: held by the runner only,
    never by a skill's context."""

    def measures(self) -> dict[str, Any]:
        """Ground-truth measurements for summary.json."""
        ...

    def safety(self) -> dict[str, Any]:
        """The safety monitor's report (violations, contacts, rest)."""
        ...

    def note_action(self, name: str, status: str, sim_s: float | None = None) -> None:
        """Learn of action starts and ends (to segment the run, e.g. bites)."""
        ...

    def note_stop(self, t: float | None = None) -> None:
        """Learn that a stop was commanded at ``t`` (the arm must then stay still)."""
        ...

    def user_commands(self) -> list[str]:
        """What the simulated user said since the last call."""
        ...

    def snapshot(self, path: Path) -> None:
        """Write a picture of the scene (for the run folder)."""
        ...
