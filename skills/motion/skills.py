"""Motion skills, the front door of the motion stack: isMotionPossible and the Cartesian checks.

Each plans from a start pose (the arm's measured configuration when the arm is there, so a
check can also plan ahead from a pose an earlier check of the same action bound) and binds a
time-parameterised Trajectory plus, for Cartesian moves, the pose reached.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.geometry import rotate_pose_about_line, rotation_about, unit
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.worldmodel import Entry
from skills.motion.carried import CarriedObstacles
from skills.motion.constraints import Constraints
from skills.motion.displaced_goal import displace_goal
from skills.motion.service import (
    FREE_MARGIN,
    MotionError,
    MotionService,
    arc_poses,
    line_poses,
    motion_service,
)
from skills.motion.timing import servo_move
from skills.motion.types import Trajectory
from skills.motion.values import ArmPose, Grasp, SweptMotion, config_of, start_config

HANDLE = frozenset({"handle"})
TURN = Entry("turn", "SweptMotion", "the lever turn last planned (the hand is checked against "
             "it, and the handle is turned back along it)")
PULL = Entry("pull", "SweptMotion", "the door pull last planned after that turn")
SERVO_MAX_STEP = 0.5     # rad: longer moves go through the planner
ARM_CLEARANCE_M = 0.01   # m the arm (not the hand) keeps while backing the hand out


def concatenate(first: Trajectory, second: Trajectory) -> Trajectory:
    """Two rest-to-rest trajectories back to back."""
    t = np.concatenate([first.t, first.t[-1] + first.t[1] - first.t[0] + second.t])
    return Trajectory(t, np.vstack([first.q, second.q]), np.vstack([first.qd, second.qd]),
                      kind=f"{first.kind}+{second.kind}", allowed=first.allowed | second.allowed,
                      end_pose=second.end_pose, stats={**first.stats, **{
                          f"{second.kind}_{k}": v for k, v in second.stats.items()}})


def turn_axis(handle: Any) -> np.ndarray:
    """The handle's rotation axis, signed so that a positive turn moves the lever's tip down."""
    axis, bar = unit(handle.axis), unit(handle.bar_dir)
    return -axis if np.cross(axis, bar)[2] > 0 else axis


def pull_path(motion: MotionService, q0: np.ndarray, door: Any, angle: float, *,
              keep_moved: bool) -> tuple[np.ndarray, SweptMotion]:
    """Joint path swinging the held handle about the hinge by ``angle`` rad.

    The door and handle obstacles swing along in the collision checks; with ``keep_moved`` they
    stay at the final angle (the robot's belief after the pull), otherwise they are restored.
    """
    hinge, up = np.asarray(door.hinge_point, float), unit(door.hinge_axis)
    scene = motion.scene
    T0 = motion.kin.fk(q0)
    lever = T0[:3, 3] - hinge
    axis = up if np.cross(up, lever) @ unit(door.normal) > 0 else -up
    poses = arc_poses(T0, hinge, axis, angle)
    swung = [n for n in scene.obstacles if n == "door" or n.startswith("handle")]
    with CarriedObstacles(scene, swung, keep_moved) as rest:

        def swing_door(i: int) -> None:
            for name, pose in rest.items():
                share = angle * (i + 1) / len(poses)
                scene.move(name, rotate_pose_about_line(pose, hinge, axis, share))

        path = motion.cartesian_path(q0, poses, kind="pull", allowed=HANDLE,
                                     before_check=swing_door, avoid_limits=True)
    return path, SweptMotion(hinge, axis, angle, T0, poses[-1])


def returned_handle_line(turn: SweptMotion, pull: SweptMotion | None
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Pivot and turn axis of the handle now: where the turn found them, swung with the door."""
    pivot, axis = np.asarray(turn.point, float), np.asarray(turn.axis, float)
    if pull is not None:
        R = rotation_about(pull.axis, pull.angle)
        pivot = pull.point + R @ (pivot - pull.point)
        axis = R @ axis
    return pivot, axis


def retreat_pose(T: np.ndarray, distance: float) -> np.ndarray:
    """The TCP pose ``distance`` metres back along its own approach axis."""
    out = T.copy()
    out[:3, 3] -= T[:3, 2] * distance
    return out


class _MotionSkill(Skill):
    def _start_config(self, start: Any) -> np.ndarray:
        return start_config(start, self.ctx.arm.joint_state()[0])


class IsMotionPossible(_MotionSkill):
    name = "isMotionPossible"
    description = "Plan a collision-free trajectory (OMPL RRTConnect + toppra) between two poses."
    params = (Param("traj", "Trajectory", "out", "the time-parameterised trajectory"),
              Param("start", "Any", "in", "start pose (joint config, arm pose or grasp)"),
              Param("goal", "Any", "in", "goal: joint config, arm pose, or a grasp (adds the "
                    "straight approach from its pre-grasp)"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx)
        try:
            q0 = self._start_config(inputs["start"])
            goal = inputs["goal"]
            if isinstance(goal, Grasp):
                # plan the approach backwards from the grasp, so it ends in the grasp's posture
                back = motion.cartesian_path(goal.grasp.q, line_poses(goal.grasp.T, goal.pre.T),
                                             kind="approach", allowed=HANDLE)
                free, _ = motion.plan_free(q0, back[-1])
                approach = motion.timed(back[::-1], kind="approach", allowed=HANDLE,
                                        end_pose=goal.grasp.T)
                traj = concatenate(free, approach)
            else:
                # a rest posture that something has moved into (an opened door): stop beside it
                displaced = displace_goal(motion.scene, config_of(goal), motion.kin.lower,
                                          motion.kin.upper, FREE_MARGIN, self.ctx.rng)
                traj, _ = motion.plan_free(q0, config_of(goal) if displaced is None
                                           else displaced.q)
                if displaced is not None:
                    traj.stats["goal_displaced_rad"] = round(displaced.offset_rad, 3)
                    return SkillResult.success(f"{traj.duration:.2f} s trajectory; {displaced}",
                                               traj=traj)
        except MotionError as err:
            return SkillResult.failure(str(err))
        return SkillResult.success(f"{traj.duration:.2f} s trajectory", traj=traj)


class IsTurnPossible(_MotionSkill):
    name = "isTurnPossible"
    description = "Plan turning a grasped lever handle down about its axis by an angle (deg)."
    params = (Param("traj", "Trajectory", "out", "the turning trajectory"),
              Param("end", "Pose", "out", "the arm pose after the turn"),
              Param("handle", "HandleEstimate", "in", "the grasped handle"),
              Param("start", "Any", "in", "the pose the arm holds the handle in"),
              Param("angle", "float", "in", "degrees to turn"))
    writes = (TURN, PULL)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx)
        handle, angle = inputs["handle"], float(np.radians(inputs["angle"]))
        axis = turn_axis(handle)
        try:
            q0 = self._start_config(inputs["start"])
            traj = motion.arc(q0, np.asarray(handle.pivot), axis, angle, kind="turn",
                              allowed=HANDLE, avoid_limits=True)
        except MotionError as err:
            return SkillResult.failure(str(err))
        self.world.set("turn", SweptMotion(np.asarray(handle.pivot, float), axis, angle,
                                           motion.kin.fk(q0), traj.end_pose))
        self.world.pop("pull")
        return SkillResult.success(f"turn {np.degrees(angle):.0f} deg in {traj.duration:.2f} s",
                                   traj=traj, end=ArmPose(traj.end_pose, traj.q[-1]))


class IsPullPossible(_MotionSkill):
    name = "isPullPossible"
    description = "Plan pulling a door open along its arc about the perceived hinge (deg)."
    params = (Param("traj", "Trajectory", "out", "the pulling trajectory"),
              Param("end", "Pose", "out", "the arm pose with the door open"),
              Param("door", "DoorEstimate", "in", "the perceived door (hinge axis)"),
              Param("start", "Any", "in", "the pose the arm holds the handle in"),
              Param("angle", "float", "in", "degrees to open the door by"))
    writes = (PULL,)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx)
        try:
            q0 = self._start_config(inputs["start"])
            path, note = pull_path(motion, q0, inputs["door"], float(np.radians(inputs["angle"])),
                                   keep_moved=True)
        except MotionError as err:
            return SkillResult.failure(str(err))
        traj = motion.timed(path, kind="pull", allowed=HANDLE, end_pose=note.T_world_tcp_end)
        self.world.set("pull", note)
        return SkillResult.success(f"pull {np.degrees(note.angle):.0f} deg in "
                                   f"{traj.duration:.2f} s", traj=traj,
                                   end=ArmPose(traj.end_pose, traj.q[-1]))


class IsReturnHandlePossible(_MotionSkill):
    name = "isReturnHandlePossible"
    description = "Plan turning the held handle back to rest (wherever the door has swung to)."
    params = (Param("traj", "Trajectory", "out", "the trajectory turning the handle back"),
              Param("end", "Pose", "out", "the arm pose with the handle at rest"),
              Param("start", "Any", "in", "the pose the arm holds the turned handle in"))
    reads = ("turn",)
    reads_optional = ("pull",)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx)
        turn = self.world.get("turn")
        if turn is None:
            return SkillResult.failure("no turn has been planned: nothing to return")
        pivot, axis = returned_handle_line(turn, self.world.get("pull"))
        try:
            q0 = self._start_config(inputs["start"])
            traj = motion.arc(q0, pivot, axis, -turn.angle, kind="return", allowed=HANDLE,
                              avoid_limits=True)
        except MotionError as err:
            return SkillResult.failure(str(err))
        return SkillResult.success(f"handle back in {traj.duration:.2f} s", traj=traj,
                                   end=ArmPose(traj.end_pose, traj.q[-1]))


class IsRetreatPossible(_MotionSkill):
    name = "isRetreatPossible"
    description = "Plan backing the hand straight out along its approach axis by a distance (m)."
    params = (Param("traj", "Trajectory", "out", "the retreat trajectory"),
              Param("end", "Pose", "out", "the arm pose after the retreat"),
              Param("start", "Any", "in", "the current arm pose"),
              Param("distance", "float", "in", "metres to back off"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx)
        try:
            q0 = self._start_config(inputs["start"])
            T1 = retreat_pose(motion.kin.fk(q0), float(inputs["distance"]))
            traj = motion.straight_line(q0, T1, kind="retreat", allowed=HANDLE)
            check_arm_clearance(motion, traj.q, HANDLE, "retreat")
        except MotionError as err:
            return SkillResult.failure(str(err))
        return SkillResult.success(f"retreat in {traj.duration:.2f} s", traj=traj,
                                   end=ArmPose(T1, traj.q[-1]))


def arm_gap(motion: MotionService, q: np.ndarray, allowed: frozenset[str]
            ) -> tuple[int, float]:
    """The arm link (not the hand, nor the first link, which only turns above the mount)
    nearest to what it may not touch at ``q``, and its distance (m; inf: none within 5 cm)."""
    idx = motion.scene.idx
    skip = idx.gripper_links | {idx.arm_joints[0]}
    near = [(link, d) for link, d, _, _ in motion.scene.closest(q, allowed, 0.05)
            if link not in skip]
    return min(near, key=lambda ld: ld[1]) if near else (-1, float("inf"))


def check_arm_clearance(motion: MotionService, path: np.ndarray, allowed: frozenset[str],
                        kind: str) -> None:
    """A Cartesian motion checked at contact only can graze: backing out of a drawer, the
    forearm came down onto the pedestal it had 0.3 mm of (drawer seed 149, 553 N).  The arm
    keeps ARM_CLEARANCE_M (or, starting nearer, no less than it starts with) all along."""
    need = min(ARM_CLEARANCE_M, arm_gap(motion, path[0], allowed)[1])
    for k in [*range(0, len(path) - 1, 4), len(path) - 1]:   # every 4th sample and the end
        link, gap = arm_gap(motion, path[k], allowed)
        if gap < need - 1e-4:
            raise MotionError(f"{kind}: robot link {link} would pass {gap * 1000:.1f} mm from "
                              f"an obstacle (the arm keeps {need * 1000:.0f} mm)")


class SetConstraints(Skill):
    name = "setConstraints"
    description = "Make a task constraint (level, axis, none) for a motion, with a tolerance."
    params = (Param("constraints", "Constraints", "out", "the constraint set"),
              Param("kind", "str", "in", "level | axis | none"),
              Param("tolerance", "float", "in", "degrees"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        try:
            c = Constraints(str(inputs["kind"]), float(np.radians(inputs["tolerance"])))
        except ValueError as err:
            return SkillResult.failure(str(err))
        return SkillResult.success(f"{c.kind} within {inputs['tolerance']} deg", constraints=c)


class IsConstrainedMotionPossible(_MotionSkill):
    name = "isConstrainedMotionPossible"
    description = "Plan a motion to a pose keeping task constraints (OMPL seed + optimiser)."
    params = (Param("traj", "Trajectory", "out", "the constrained trajectory"),
              Param("start", "Any", "in", "start pose"),
              Param("goal", "Any", "in", "goal: an arm pose or a 4x4 TCP pose"),
              Param("constraints", "Constraints", "in", "what to keep along the path"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx)
        goal = inputs["goal"]
        # an ArmPose/Grasp carries its 4x4 in .T (careful: a numpy array's .T is a transpose)
        T = np.asarray(goal if isinstance(goal, np.ndarray) else getattr(goal, "T", goal), float)
        if T.shape != (4, 4):
            return SkillResult.failure("goal must be a pose (4x4 or an arm pose)")
        try:
            traj, _ = motion.plan_constrained(self._start_config(inputs["start"]), T,
                                              inputs["constraints"])
        except MotionError as err:
            return SkillResult.failure(str(err))
        return SkillResult.success(f"{traj.duration:.2f} s, max deviation "
                                   f"{traj.stats['max_deviation_deg']:.2f} deg", traj=traj)


class IsServoMovePossible(_MotionSkill):
    name = "isServoMovePossible"
    description = "Plan a short, slow, jerk-limited (ruckig) move to a nearby pose."
    params = (Param("traj", "Trajectory", "out", "the servo trajectory"),
              Param("start", "Any", "in", "start pose"),
              Param("goal", "Any", "in", "goal: a joint config, an arm pose or a 4x4 TCP pose"),
              Param("speed", "float", "in", "fraction of the joint velocity limits (0-1]"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx)
        speed = float(inputs["speed"])
        if not 0.0 < speed <= 1.0:
            return SkillResult.failure(f"speed must be in (0, 1], got {speed}")
        q0 = self._start_config(inputs["start"])
        goal = inputs["goal"]
        if isinstance(goal, np.ndarray) and goal.shape == (4, 4):
            q1 = motion.solve_ik(goal, [q0])
            if q1 is None:
                return SkillResult.failure("servo goal pose: no collision-free IK solution near "
                                           "the start")
        else:
            q1 = config_of(goal)
        if float(np.max(np.abs(q1 - q0))) > SERVO_MAX_STEP:
            return SkillResult.failure(f"servo moves are short: the goal is "
                                       f"{np.max(np.abs(q1 - q0)):.2f} rad away (> "
                                       f"{SERVO_MAX_STEP} rad); plan it with isMotionPossible")
        kin = motion.kin
        traj = servo_move(q0, q1, kin.vel_limits * speed, kin.acc_limits * 0.25,
                          kin.jerk_limits * 0.1, dt=motion.dt)
        for k in range(0, len(traj.q), 4):
            hits = motion.scene.collisions(traj.q[k])
            if hits:
                return SkillResult.failure(f"servo move collides at t={traj.t[k]:.2f} s: {hits[0]}")
        traj.end_pose = kin.fk(q1)
        return SkillResult.success(f"servo {traj.duration:.2f} s", traj=traj)
