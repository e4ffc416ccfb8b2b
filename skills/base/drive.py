"""moveBase(base): drive the mobile base to a planar pose, slowly, along a checked path.

The path is the drive model's (skills/base/planar.py: straight for a holonomic base; turn,
straight, turn for a differential one).  Every pose along it, 2 cm and 3 deg apart, is checked
in the planning scene: the wheelchair's boxes and the arm on it (held where it is) must keep
the drive's clearance from everything perceived.  The base then follows it at its own speed
limits (``Base.drive``), stopping on any contact; the arm must stand still meanwhile.  When the
base stops, the planning model's base (kinematics, planning scene, mounting) is moved to where
the base's odometry says it stands; perception is the tree's to re-run.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from adl_exec.interfaces import BaseMotion, PlanarPose
from adl_exec.skill import Param, Skill, SkillResult
from skills.base.planar import densify, footprint_hits, path_length, place_base, planar_path
from skills.motion.service import motion_service

ARM_STILL = 0.02        # rad/s: the arm counts as still below this on every joint
OVERTIME_S = 5.0        # s of sim time past the drive's planned duration before giving up


def drive_duration(path: list[PlanarPose], max_speed: float, max_yaw_rate: float,
                   max_accel: float) -> float:
    """A generous bound on how long the base takes along ``path`` (s)."""
    dist, turn = path_length(path)
    return dist / max_speed + turn / max_yaw_rate + 2 * len(path) * max_speed / max_accel


class MoveBase(Skill):
    name = "moveBase"
    description = ("Drive the mobile base slowly to a planar pose along a collision-checked "
                   "path; the planning model's base follows.")
    params = (Param("base", "BasePose", "in", "where the base should stand"),)
    long_running = True
    reads_optional = ("door",)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        base = self.ctx.base
        if base is None:
            return SkillResult.failure("the robot's mount is fixed: no base to move")
        goal: PlanarPose = inputs["base"]
        assert self.ctx.arm is not None
        q, qd = self.ctx.arm.joint_state()
        if float(np.max(np.abs(qd))) > ARM_STILL:
            return SkillResult.failure(f"the arm is moving ({float(np.max(np.abs(qd))):.3f} "
                                       "rad/s): the base drives only with the arm still")
        spec = base.spec
        here = base.pose()
        path = planar_path(here, goal, spec.model)
        motion = motion_service(self.ctx)
        self.start_pose = here
        try:
            for k, pose in enumerate(densify(path)[1:], start=1):
                place_base(motion, pose)
                hits = footprint_hits(motion, q, spec.clearance)
                if hits:
                    return SkillResult.failure(
                        f"the base's path to x {goal.x:.3f}, y {goal.y:.3f} m is blocked at "
                        f"pose {k} (x {pose.x:.3f}, y {pose.y:.3f} m): within "
                        f"{spec.clearance * 100:g} cm of {', '.join(hits)}")
        finally:
            place_base(motion, here)
        self.path, self.t0 = path, self.ctx.time
        self.limit = drive_duration(path, spec.max_speed, spec.max_yaw_rate, spec.max_accel)
        self.motion: BaseMotion = base.drive(path, self.t0)
        dist, turn = path_length(path)
        return SkillResult.running(distance_m=round(dist, 4), turn_deg=round(math.degrees(turn), 2))

    def tick(self) -> SkillResult:
        base = self.ctx.base
        assert base is not None
        elapsed = self.ctx.time - self.t0
        if self.motion.hit is not None:
            self._follow()
            return SkillResult.failure(f"the base stopped on a contact: {self.motion.hit}")
        if self.motion.done:
            end = self._follow()
            return SkillResult.success(
                f"drove {self.start_pose.distance(end):.3f} m and "
                f"{math.degrees(end.yaw - self.start_pose.yaw):+.1f} deg in {elapsed:.2f} s to "
                f"x {end.x:.3f}, y {end.y:.3f} m, yaw {math.degrees(end.yaw):.1f} deg")
        if elapsed > self.limit + OVERTIME_S:
            base.stop()
            self._follow()
            return SkillResult.failure(f"the base did not arrive within {self.limit:.1f} s")
        return SkillResult.running()

    def halt(self) -> None:
        base = self.ctx.base
        if base is not None:
            base.stop()
            self._follow()

    def _follow(self) -> PlanarPose:
        """The planning model's base to where the base stands now.  A second collision
        checker the motion service may hold for its free-motion seeds (a coal mirror of the
        planning scene) was built for the robot at the old base: it is dropped, so the
        planning scene itself checks from here on."""
        assert self.ctx.base is not None
        end = self.ctx.base.pose()
        motion = motion_service(self.ctx)
        place_base(motion, end)
        if getattr(motion, "checker", None) is not None and \
                end.distance(self.start_pose) + abs(end.yaw - self.start_pose.yaw) > 1e-9:
            motion.checker = None
        return end
