"""The simulated wheelchair drive, and the ``Base`` device skills see of it.

The drive is kinematic: every physics step it puts the arm's body and the mounting's boxes at
the pose the path's velocity profile has reached (the arm's joints stay under their own
controller), so sim time passes while the base moves and the safety monitor sees the arm move
with it.  Each segment of the path is timed as a trapezoid within the drive's speed, yaw-rate
and acceleration limits.  A differential drive refuses a segment that moves sideways.  After
every step the moved bodies are checked against everything else in the world (the floor left
out): a contact stops the base where it is, as its brake would at these speeds.  The robot's
own kinematics (its TCP pose from the encoders) follows the base, and so do the cameras the
drive carries (``carries_cameras``: mounted on the wheelchair).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pybullet as p

from adl_exec.geometry import Pose
from adl_exec.interfaces import DriveSpec, PlanarPose
from skills.robots.measure import place_base

SIDEWAYS_LIMIT = 1e-3    # m: a differential segment may drift this much off its heading
YAW_ACCEL_TIME = 0.5     # s to reach the yaw rate (the angular acceleration it implies)


def _trapezoid(length: float, v_max: float, a_max: float) -> float:
    """Time (s) to cover ``length`` from rest to rest within ``v_max`` and ``a_max``."""
    if length <= 0.0:
        return 0.0
    if length < v_max ** 2 / a_max:       # triangle: never reaches v_max
        return 2.0 * math.sqrt(length / a_max)
    return length / v_max + v_max / a_max


def _fraction(t: float, duration: float) -> float:
    """Share of a segment covered after ``t`` s of ``duration`` on a symmetric trapezoid
    whose ramps take a quarter of the time each (smooth start and stop)."""
    if duration <= 0.0 or t >= duration:
        return 1.0
    if t <= 0.0:
        return 0.0
    ramp = duration / 4
    peak = 1.0 / (duration - ramp)              # speed in the middle, share/s
    if t < ramp:
        return 0.5 * peak / ramp * t * t
    if t > duration - ramp:
        return 1.0 - 0.5 * peak / ramp * (duration - t) ** 2
    return 0.5 * peak * ramp + peak * (t - ramp)


@dataclass
class DriveRun:
    """One drive along a path (the ``BaseMotion`` a skill watches)."""

    path: list[PlanarPose]
    t0: float
    durations: list[float]
    stopped: bool = False
    hit_note: str | None = None
    end_t: float | None = None
    at_end: bool = False

    @property
    def done(self) -> bool:
        return self.end_t is not None and self.hit_note is None and not self.stopped

    @property
    def hit(self) -> str | None:
        return self.hit_note

    def pose_at(self, t: float) -> tuple[PlanarPose, bool, float]:
        """Where the base is at time ``t`` (s), whether that is the path's end, and the planar
        distance travelled along the path to there (m)."""
        s, travelled = t - self.t0, 0.0
        for (a, b), d in zip(zip(self.path, self.path[1:], strict=False), self.durations,
                             strict=True):
            if s < d:
                f = _fraction(s, d)
                return PlanarPose(a.x + f * (b.x - a.x), a.y + f * (b.y - a.y),
                                  a.yaw + f * (b.yaw - a.yaw)), False, travelled + f * a.distance(b)
            s -= d
            travelled += a.distance(b)
        return self.path[-1], True, travelled


@dataclass
class BaseDrive:
    """The wheelchair: the arm's body and the mount's boxes (pybullet ids, each with its pose
    in the arm base's frame), moved together along a timed planar path."""

    client: int
    robot: Any                        # skills.sim.robot.SimRobot
    boxes: list[tuple[int, np.ndarray]]   # (body, T_base_box)
    spec: DriveSpec
    run: DriveRun | None = None
    start: PlanarPose = field(init=False)
    log: list[dict[str, Any]] = field(default_factory=list)
    # cameras riding on the base: (camera, eye and look-at point in the base frame)
    carried: list[tuple[Any, np.ndarray, np.ndarray]] = field(default_factory=list)
    _others: list[int] = field(default_factory=list)
    _travelled: float = 0.0

    def __post_init__(self) -> None:
        self.start = self.pose()

    def carry(self, cameras: list[Any]) -> None:
        """Cameras (skills.sim.camera.RGBDCamera) mounted on the base from now on: they keep
        their eye and look-at point relative to it."""
        T_base_world = np.linalg.inv(self.robot.base.matrix())
        self.carried = [(cam, T_base_world[:3, :3] @ cam.position + T_base_world[:3, 3],
                         T_base_world[:3, :3] @ cam.look_at + T_base_world[:3, 3])
                        for cam in cameras]

    def pose(self) -> PlanarPose:
        T = self.robot.base.matrix()
        return PlanarPose(float(T[0, 3]), float(T[1, 3]), float(math.atan2(T[1, 0], T[0, 0])))

    def drive(self, path: list[PlanarPose], t0: float) -> DriveRun:
        if self.spec.model == "differential":
            for a, b in zip(path, path[1:], strict=False):
                side = -(b.x - a.x) * math.sin(a.yaw) + (b.y - a.y) * math.cos(a.yaw)
                if abs(side) > SIDEWAYS_LIMIT or (a.distance(b) > 1e-4 and abs(b.yaw - a.yaw)
                                                   > 1e-4):
                    raise ValueError(f"a differential drive cannot follow the segment from "
                                     f"{a} to {b} (it moves only along its heading, or turns)")
        here = self.pose()
        if here.distance(path[0]) > 0.01:
            raise ValueError(f"the path starts at {path[0]}, {here.distance(path[0]):.3f} m "
                             f"from the base at {here}")
        yaw_accel = self.spec.max_yaw_rate / YAW_ACCEL_TIME
        durations = [max(_trapezoid(a.distance(b), self.spec.max_speed, self.spec.max_accel),
                         _trapezoid(abs(b.yaw - a.yaw), self.spec.max_yaw_rate, yaw_accel))
                     for a, b in zip(path, path[1:], strict=False)]
        # a quarter-time ramp is slower than the limits' trapezoid: stretch to stay within them
        durations = [d * 4 / 3 for d in durations]
        self._others = self._other_bodies()
        self._travelled = 0.0
        self.run = DriveRun(list(path), float(t0), durations)
        self.log.append({"t_start": round(float(t0), 4), "from": _rounded(here),
                         "to": _rounded(path[-1]), "planned_s": round(sum(durations), 3)})
        return self.run

    def stop(self) -> None:
        if self.run is not None and self.run.end_t is None:
            self.run.stopped = True

    def step(self, t: float) -> None:
        """Before a physics step: the bodies to where the profile is at ``t`` (s)."""
        run = self.run
        if run is None or run.end_t is not None:
            return
        if run.stopped:
            self._finish(t)
            return
        pose, run.at_end, self._travelled = run.pose_at(t)
        self._place(pose)

    def after_step(self, t: float) -> None:
        """After a physics step: a contact of a moved body stops the base there; at the
        path's end the drive is over."""
        run = self.run
        if run is None or run.end_t is not None:
            return
        touched = self._touching()
        if touched is not None:
            run.hit_note = touched
            self._finish(t)
        elif run.at_end:
            self._finish(t)

    def _finish(self, t: float) -> None:
        run = self.run
        assert run is not None
        if run.end_t is not None:
            return
        run.end_t = float(t)
        end = self.pose()
        entry = self.log[-1]
        entry.update({"end": _rounded(end), "time_s": round(run.end_t - run.t0, 4),
                      "distance_m": round(self._travelled, 4)})
        if run.hit_note:
            entry["hit"] = run.hit_note
        if run.stopped:
            entry["stopped"] = True

    def _place(self, pose: PlanarPose) -> None:
        height = float(self.robot.base.position[2])
        half = pose.yaw / 2
        base = Pose(np.array([pose.x, pose.y, height]),
                    np.array([0.0, 0.0, math.sin(half), math.cos(half)]))
        T = base.matrix()
        place_base(self.client, self.robot.body, base.position.tolist(), base.quat.tolist())
        for body, T_base_box in self.boxes:
            W = Pose.from_matrix(T @ T_base_box)
            p.resetBasePositionAndOrientation(body, W.position.tolist(), W.quat.tolist(),
                                              physicsClientId=self.client)
        for cam, eye, at in self.carried:
            cam.set_pose((T[:3, :3] @ eye + T[:3, 3]).tolist(),
                         (T[:3, :3] @ at + T[:3, 3]).tolist())
        self.robot.base = base
        self.robot.kin.set_base(base)

    def _other_bodies(self) -> list[int]:
        own = {self.robot.body, *(b for b, _ in self.boxes)}
        out = []
        for i in range(p.getNumBodies(physicsClientId=self.client)):
            body = p.getBodyUniqueId(i, physicsClientId=self.client)
            if body in own or p.getBodyInfo(body, physicsClientId=self.client)[1] == b"plane":
                continue
            out.append(body)
        return out

    def _touching(self) -> str | None:
        for body in [self.robot.body, *(b for b, _ in self.boxes)]:
            for other in self._others:
                for c in p.getClosestPoints(body, other, 0.0, physicsClientId=self.client):
                    if c[8] <= 0.0:
                        name = p.getBodyInfo(other, physicsClientId=self.client)[1].decode()
                        return (f"body {body} link {c[3]} touched {name or other} link {c[4]} "
                                f"at {np.round(np.asarray(c[5]), 3).tolist()}")
        return None

    def measures(self) -> dict[str, Any]:
        """The base's motion for summary.json: start and end pose, path length, time."""
        end = self.pose()
        return {"start": _rounded(self.start), "end": _rounded(end),
                "distance_m": round(sum(e.get("distance_m", 0.0) for e in self.log), 4),
                "net_distance_m": round(self.start.distance(end), 4),
                "time_s": round(sum(e.get("time_s", 0.0) for e in self.log), 4),
                "drives": list(self.log)}


def _rounded(pose: PlanarPose) -> list[float]:
    return [round(pose.x, 4), round(pose.y, 4), round(math.degrees(pose.yaw), 2)]


class SimBase:
    """The ``Base`` device: the drive's odometry (exact in simulation), path following, stop."""

    def __init__(self, drive: BaseDrive) -> None:
        self._drive = drive

    @property
    def spec(self) -> DriveSpec:
        return self._drive.spec

    def pose(self) -> PlanarPose:
        return self._drive.pose()

    def drive(self, path: list[PlanarPose], t0: float) -> DriveRun:
        return self._drive.drive(path, t0)

    def stop(self) -> None:
        self._drive.stop()
