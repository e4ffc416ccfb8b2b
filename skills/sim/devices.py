"""The simulated robot and camera seen through the Protocols of adl_exec/interfaces.py.

These adapters are all a skill's context holds of the simulation: each wraps the simulated
hardware (``SimRobot``'s encoders, motors, tactile pads; ``RGBDCamera``'s renderer) and nothing
else, so no attribute path from a skill reaches the world's ground truth, the safety monitor
or the simulated user.  The clock reads the time the robot's controller was last stepped at.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from adl_exec.interfaces import CameraView, ContactHit, MountBox, ReflexSettings
from skills.motion.kinematics import RobotKinematics
from skills.perception.frame import RGBDFrame
from skills.sim.base_drive import SimBase
from skills.sim.camera import RGBDCamera
from skills.sim.robot import ContactGuard, SimRobot, TrackController


class SimClock:
    """Sim time as the robot's controller sees it (updated every physics step)."""

    def __init__(self, robot: SimRobot) -> None:
        self._robot = robot

    @property
    def time(self) -> float:
        return float(self._robot.t)

    @property
    def dt(self) -> float:
        return float(self._robot.dt)


@dataclass
class SimTracking:
    """A tracked trajectory: its controller and, when armed, the contact reflex."""

    controller: TrackController
    guard: ContactGuard | None

    @property
    def done(self) -> bool:
        return bool(self.controller.done)

    @property
    def hit(self) -> ContactHit | None:
        return None if self.guard is None else self.guard.hit

    @property
    def touched(self) -> ContactHit | None:
        return None if self.guard is None else self.guard.touched

    @property
    def retracted(self) -> bool:
        retract = None if self.guard is None else self.guard.retract
        return retract is not None and bool(retract.done)


class SimArm:
    """The simulated arm's encoders, trajectory tracker, reflex and brake."""

    def __init__(self, robot: SimRobot) -> None:
        self._robot = robot

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        return self._robot.joint_state()

    def tcp_pose(self) -> np.ndarray:
        return self._robot.tcp_pose()

    def track(self, traj: Any, t0: float, reflex: ReflexSettings | None = None) -> SimTracking:
        ctrl = TrackController(traj, t0)
        guard = None
        if reflex is not None:
            guard = ContactGuard(ctrl, bool(traj.allowed), limit_n=reflex.limit_n,
                                 onset_n=reflex.onset_n, rate_n_s=reflex.rate_n_s,
                                 back_off_rad=reflex.back_off_rad, back_off_m=reflex.back_off_m,
                                 touch_stop=traj.touch_stop)
        self._robot.allowed_contacts = frozenset(traj.allowed)
        self._robot.guard = guard
        self._robot.set_controller(ctrl)
        return SimTracking(ctrl, guard)

    def brake(self) -> None:
        self._robot.brake(self._robot.t)

    def allow_contacts(self, names: frozenset[str]) -> None:
        self._robot.allowed_contacts = frozenset(names)

    def end_motion(self) -> None:
        self._robot.guard = None
        self._robot.allowed_contacts = frozenset()

    def external_contacts(self, gripper_allowed: bool) -> list[tuple[int, float]]:
        return self._robot.external_contacts(gripper_allowed)


class SimGripper:
    """The simulated two-finger gripper: finger encoders and pad (tactile) forces."""

    def __init__(self, robot: SimRobot) -> None:
        self._robot = robot

    @property
    def max_width(self) -> float:
        return self._robot.max_width

    def command(self, width: float, force: float = 40.0) -> None:
        self._robot.command_gripper(width, force)

    def width(self) -> float:
        return self._robot.gripper_width()

    def pad_forces(self) -> tuple[float, float]:
        return self._robot.finger_forces()


def _view(cfg: Mapping[str, Any]) -> CameraView:
    pos, at = cfg["position"], cfg["look_at"]
    return CameraView((float(pos[0]), float(pos[1]), float(pos[2])),
                      (float(at[0]), float(at[1]), float(at[2])))


class SimCamera:
    """The simulated RGB-D camera on its pan-tilt head, with the world file's named views."""

    def __init__(self, camera: RGBDCamera, clock: SimClock,
                 views: Mapping[str, Mapping[str, Any]]) -> None:
        self._camera, self._clock = camera, clock
        self._views = {str(k): _view(v) for k, v in views.items()}

    @property
    def name(self) -> str:
        return self._camera.name

    def capture(self) -> RGBDFrame:
        return self._camera.capture(self._clock.time)

    def views(self) -> Mapping[str, CameraView]:
        return dict(self._views)

    def current_view(self) -> CameraView:
        return _view({"position": self._camera.position, "look_at": self._camera.look_at})

    def point_at(self, view: CameraView) -> None:
        self._camera.set_pose(list(view.position), list(view.look_at))


@dataclass
class Devices:
    """What the backend hands to the skills' context."""

    clock: SimClock
    arm: SimArm
    gripper: SimGripper
    camera: SimCamera | None
    model: RobotKinematics
    base: SimBase | None = None     # a wheelchair that drives (skills/sim/base_drive.py)
    object_models: dict[str, Any] | None = None   # name -> keypoint model, built offline


def make_devices(backend: Any) -> Devices:
    """Wrap a PybulletBackend's robot and camera.  The robot model is built afresh from the
    URDF (pinocchio), with the mounting the world file states, not taken from the simulator."""
    robot: SimRobot = backend.robot
    clock = SimClock(robot)
    mount = tuple(getattr(backend, "mount", ()) or ())
    if not mount and getattr(backend, "pedestal", None) is not None:
        size = backend.world["robot"]["pedestal"]["size"]
        mount = (MountBox("pedestal", backend.pedestal.matrix(), np.array(size, float) / 2),)
    assert robot.description is not None
    model = RobotKinematics(robot.description, backend.base, mount=mount)
    camera = None
    if backend.camera is not None:
        cfg = getattr(backend, "camera_config", None) or backend.world.get("camera", {})
        cfg = cfg or {}
        own = {"position": cfg.get("position", backend.camera.position),
               "look_at": cfg.get("look_at", backend.camera.look_at)}
        camera = SimCamera(backend.camera, clock, {"default": own, **(cfg.get("views") or {})})
    drive = getattr(getattr(backend, "_arm", None), "drive", None)
    return Devices(clock, SimArm(robot), SimGripper(robot), camera, model,
                   SimBase(drive) if drive is not None else None, object_models(backend))


def object_models(backend: Any) -> dict[str, Any]:
    """The keypoint models of the world file's ``model: true`` objects, built from their
    sections (print and stated size), not from the seeded scene."""
    from skills.sim.object_models import box_model

    modelled = [e.section for e in getattr(backend, "entities", {}).values()
                if getattr(getattr(e, "section", None), "model", False)]
    if not modelled:
        return {}
    return {s.name: box_model(s.name, s.model_size(), int(s.texture_seed))
            for s in modelled}
