"""Open or close a held articulated part along its joint, re-estimating the joint as it goes.

``isPartMotionPossible(traj, end, part, start, slide, swing)`` (the action's check) plans the
whole motion along the hypothesised joint -- a line along a drawer's axis, an arc about a
door's hinge -- with the part's face and handle moving along in the collision checks, from
the part's opening now to ``slide`` m if it slides or ``swing`` deg if it swings (0, 0
closes it).  When the whole motion is not possible along the hypothesis it plans the first
segment only: the hypothesis is to be corrected on the way.

``followPart(part_now, traj, part, slide, swing)`` (the body) does not replay that plan: it moves
in short segments (``step_m`` / ``step_deg``; the first shorter, where every hypothesis
agrees: at the closed face a drawer's line and any hinge's arc leave along the normal) and
after each one

* senses the part in the depth image (skills/perception/articulated_sense.py): its opening,
  and its joint from the face's motion -- a face that turned is a door, whose hinge is where
  the closed and the turned face planes meet, so a drawer taken for a door or a hinge on the
  wrong side corrects itself;
* takes a drawer's axis from the hand's own motion (the TCP's displacement since the grasp);
* moves the planning scene's part there and plans the next segment from the arm's measured
  configuration.

Force limit: the arm is position controlled, so the joint torque it applies grows with its
tracking error; beyond ``force_error_rad`` the part is taken to resist (at its stop, or a wrong
hypothesis), the arm brakes and the part is sensed where it stopped.  A contact of the arm
with anything else stops it at once (the contact reflex).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from adl_exec.geometry import unit
from adl_exec.interfaces import ReflexSettings
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from adl_exec.worldmodel import Entry
from skills.manipulation.paths import HELD, goal_q, joint_path
from skills.manipulation.scene import PART, place_part
from skills.manipulation.views import choose_view
from skills.motion.service import MotionError, motion_service
from skills.motion.values import ArmPose, start_config
from skills.perception.articulated_sense import PartSenseParams, sense_part
from skills.perception.articulated_types import PartEstimate

GOAL_M = Entry("part_goal_m", "float", "the slide (m) the last part motion was planned to")
GOAL_DEG = Entry("part_goal_deg", "float", "the swing (deg) it was planned to")


@dataclass(frozen=True)
class FollowParams:
    """followPart's tuning (``skill_params: {followPart: {...}}``)."""

    step_m: float = 0.06              # m per segment (prismatic)
    step_deg: float = 12.0            # deg per segment (revolute)
    first_share: float = 0.5          # the first segment is this share of a step
    tolerance_m: float = 0.01         # m: close enough to the goal
    tolerance_deg: float = 2.0        # deg
    force_error_rad: float = 0.04     # rad of tracking error: the part resists
    max_segments: int = 16
    settle_s: float = 1.5             # s after a segment's end to come to rest
    reflex_n: float = 5.0             # N: the contact reflex on anything but the handle
    accept_share: float = 0.85        # of the goal: enough when the arm can go no further
    max_unseen: int = 2               # segments on proprioception when the face is not seen
    implausible_m: float = 0.05       # a sensed opening this far from where the unresisted
    implausible_deg: float = 15.0     # hand took the part is a misreading (m, deg)
    hinge_check_m: float = 0.04       # the hand (on the handle) off the sensed hinge's arc


def hinge_mismatch(part: PartEstimate, tcp: np.ndarray) -> float:
    """How far (m) the hand, which holds the handle, is from the circle the handle travels on
    about the part's hinge: a hinge the camera misplaced does not pass this check."""
    axis = unit(np.asarray(part.joint_axis, float))

    def radius(x: np.ndarray) -> float:
        d = np.asarray(x, float) - part.joint_point
        return float(np.linalg.norm(d - axis * (axis @ d)))

    return abs(radius(tcp) - radius(part.handle_centre))


def tcp_path_log(path: list[np.ndarray], most: int = 12) -> list[list[float]]:
    """At most ``most`` points of a TCP path (world m), evenly picked, first and last kept:
    the event log keeps the first 12 items of a list."""
    idx = np.unique(np.round(np.linspace(0, len(path) - 1, min(most, len(path)))).astype(int))
    return [[round(float(x), 4) for x in path[i]] for i in idx]


class IsPartMotionPossible(Skill):
    name = "isPartMotionPossible"
    description = ("Plan moving a held articulated part along its hypothesised joint to an "
                   "opening: slide m if it slides, swing deg if it swings (0, 0 closes it).")
    params = (Param("traj", "Trajectory", "out", "the planned motion (for feasibility)"),
              Param("end", "Pose", "out", "the arm pose at the planned end"),
              Param("part", "PartEstimate", "in", "the perceived part"),
              Param("start", "Any", "in", "the pose the arm holds the handle in"),
              Param("slide", "float", "in", "the opening to reach if it slides, m"),
              Param("swing", "float", "in", "the opening to reach if it swings, deg"))
    writes = (GOAL_M, GOAL_DEG)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx)
        part: PartEstimate = inputs["part"]
        q_goal = goal_q(part, inputs["slide"], inputs["swing"])
        p = params_for(FollowParams, self.ctx, "followPart")
        first = (p.step_m if part.joint == "prismatic" else np.radians(p.step_deg)) \
            * p.first_share * np.sign(q_goal - part.q)
        note = ""
        try:
            q0 = start_config(inputs["start"], self.ctx.arm.joint_state()[0])
            try:
                path, T_end = joint_path(motion, q0, part, part.q, q_goal)
            except MotionError as err:   # along the hypothesis: re-estimated on the way
                note = f" (first segment only: the whole way {err})"
                q_to = part.q + float(first) if abs(q_goal - part.q) > abs(first) else q_goal
                path, T_end = joint_path(motion, q0, part, part.q, q_to)
        except MotionError as err:
            return SkillResult.failure(f"moving the {part.joint} part from "
                                       f"{part.opening_text()} to "
                                       f"{part.opening_text(q_goal)}: {err}")
        traj = motion.timed(path, kind="pull", allowed=HELD, end_pose=T_end)
        self.world.set("part_goal_m", float(inputs["slide"]))
        self.world.set("part_goal_deg", float(inputs["swing"]))
        return SkillResult.success(f"{part.joint} part {part.opening_text()} -> "
                                   f"{part.opening_text(q_goal)} in {traj.duration:.1f} s"
                                   + note, traj=traj, end=ArmPose(T_end, traj.q[-1]))


class FollowPart(Skill):
    name = "followPart"
    description = ("Move a held part along its joint in segments, re-sensing it (camera) and "
                   "re-estimating the joint from its motion after each; force-limited.")
    params = (Param("part_now", "PartEstimate", "out", "the part as sensed at the end"),
              Param("traj", "Trajectory", "in", "the check's plan (its start is checked)"),
              Param("part", "PartEstimate", "in", "the part as perceived"),
              Param("slide", "float", "in", "the opening to reach if it slides, m (0: closed)"),
              Param("swing", "float", "in", "the opening to reach if it swings, deg"))
    long_running = True
    writes = (PART,)
    tuning: ClassVar[type] = FollowParams

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        self.p = params_for(FollowParams, self.ctx, self.name)
        self.sense_p = params_for(PartSenseParams, self.ctx, "sensePart")
        self.part: PartEstimate = inputs["part"]
        self.slide, self.swing = float(inputs["slide"]), float(inputs["swing"])
        self.q_goal = goal_q(self.part, self.slide, self.swing)
        q, _ = self.ctx.arm.joint_state()
        if float(np.max(np.abs(q - inputs["traj"].q[0]))) > 0.05:
            return SkillResult.failure("the arm is not where the part motion was planned from")
        self.tcp_grasp = self.ctx.arm.tcp_pose()[:3, 3].copy()
        # the hand's path (world m, forward kinematics of the measured joints), 1 cm apart:
        # the first point is where the gripper holds the part (the affordance memory's record)
        self.tcp_path: list[np.ndarray] = [self.tcp_grasp.copy()]
        self.log: list[dict] = []
        self.segments, self.stuck, self.unseen, self.tracking = 0, 0, 0, None
        return self._next_segment()

    # ------------------------------------------------------------------ segments
    def _tolerance(self) -> float:
        return (self.p.tolerance_m if self.part.joint == "prismatic"
                else float(np.radians(self.p.tolerance_deg)))

    def _next_segment(self) -> SkillResult:
        part, p = self.part, self.p
        left = self.q_goal - part.q
        if abs(left) <= self._tolerance():
            return self._done(f"reached {part.opening_text()}")
        if self.segments >= p.max_segments:
            return self._fail(f"still {part.opening_text(abs(left))} short after "
                              f"{self.segments} segments")
        step = p.step_m if part.joint == "prismatic" else float(np.radians(p.step_deg))
        if self.segments == 0:
            step *= p.first_share
        dq = float(np.sign(left) * min(abs(left), step))
        motion = motion_service(self.ctx)
        q0, _ = self.ctx.arm.joint_state()
        try:
            path, T_end = joint_path(motion, q0, part, part.q, part.q + dq)
        except MotionError as err:
            if abs(part.q) >= self.p.accept_share * abs(self.q_goal) > 0:
                return self._done(f"went as far as the arm can, {part.opening_text()} ({err})")
            return self._fail(f"no way on along the {part.joint} joint at "
                              f"{part.opening_text()}: {err}")
        self.traj = motion.timed(path, kind="pull", allowed=HELD, end_pose=T_end)
        self.q_planned = part.q + dq
        self.segments += 1
        self.t0, self.max_err = self.ctx.time, 0.0
        self.tracking = self.ctx.arm.track(self.traj, self.t0, ReflexSettings(p.reflex_n))
        return SkillResult.running(segment=self.segments, dq=round(dq, 4))

    def tick(self) -> SkillResult:
        arm = self.ctx.arm
        if self.tracking.hit is not None:
            arm.brake()
            arm.end_motion()
            return self._fail(f"unexpected contact ({self.tracking.hit.force_n:.1f} N) while "
                              f"moving the part")
        q, qd = arm.joint_state()
        tcp = arm.tcp_pose()[:3, 3]
        if np.linalg.norm(tcp - self.tcp_path[-1]) >= 0.01:
            self.tcp_path.append(tcp.copy())
        q_des, _ = self.traj.sample(self.ctx.time - self.t0)
        err = float(np.max(np.abs(q - q_des)))
        self.max_err = max(self.max_err, err)
        resisting = err > self.p.force_error_rad
        still = float(np.max(np.abs(qd))) < 0.02
        over = self.ctx.time - self.t0 > self.traj.duration + self.p.settle_s
        if resisting:
            arm.brake()
        elif not (self.tracking.done and still) and not over:
            return SkillResult.running()
        if resisting and not still:
            return SkillResult.running()        # braking; sense once it rests
        arm.end_motion()
        return self._after_segment(resisting)

    def _after_segment(self, resisted: bool) -> SkillResult:
        t0 = time.perf_counter()
        view = choose_view(self.ctx.camera, self.part, self.q_planned)
        sensed = sense_part(self.ctx.camera.capture(), self.part, self.q_planned, self.sense_p)
        entry = {"segment": self.segments, "planned": round(self.q_planned, 4),
                 "max_tracking_error": round(self.max_err, 4), "resisted": resisted,
                 "view": view, "sense_s": round(time.perf_counter() - t0, 3)}
        if (not isinstance(sensed, str) and sensed.part.joint == self.part.joint
                and not sensed.switched) and abs(sensed.part.q - self.q_planned) > (
                self.p.implausible_m if sensed.part.joint == "prismatic"
                else np.radians(self.p.implausible_deg)) and not resisted:
            planned = self.part.opening_text(self.q_planned)
            sensed = (f"the face seen at {sensed.part.opening_text()} is implausibly far from "
                      f"where the unresisted hand took it ({planned})")
        if not isinstance(sensed, str) and sensed.part.joint == "revolute":
            off = hinge_mismatch(sensed.part, self.ctx.arm.tcp_pose()[:3, 3])
            if off > self.p.hinge_check_m or not -0.2 < sensed.part.q < 2.8:
                sensed = (f"a hinge the hand is {off * 100:.0f} cm off the arc of, at "
                          f"{sensed.part.opening_text()}: a misreading")
        if isinstance(sensed, str):
            entry["sensed"] = sensed
            self.log.append(entry)
            self.unseen += 1
            if resisted or self.unseen > self.p.max_unseen:
                return self._fail(f"lost sight of the part: {sensed}")
            # the hand, still on the handle and unresisted, went where it was sent: the part
            # went with it (proprioception, until the camera sees the face again)
            self.part = self.part.at(self.q_planned)
            return self._next_segment()
        self.unseen = 0
        part = sensed.part
        entry.update(sensed.to_log())
        if part.joint == "prismatic":   # the hand's own motion gives the drawer's axis
            moved = self.ctx.arm.tcp_pose()[:3, 3] - self.tcp_grasp
            if np.linalg.norm(moved) > 0.03:
                along = unit(moved) * np.sign(moved @ part.joint_axis)   # closing: backwards
                if along @ part.joint_axis > np.cos(np.radians(15.0)):
                    part = replace(part, joint_axis=along)
        self.log.append(entry)
        self.part = part
        self.q_goal = goal_q(part, self.slide, self.swing)   # the joint may have changed
        place_part(motion_service(self.ctx), part)
        self.world.set("part", part)
        if resisted:
            self.stuck += 1
            if abs(self.q_goal - part.q) <= self._tolerance() or self.stuck >= 2:
                return self._done(f"the part stopped at {part.opening_text()}")
        return self._next_segment()

    def _done(self, why: str) -> SkillResult:
        res = SkillResult.success(f"{why} in {self.segments} segments ({self.part.joint}, "
                                  f"{self.part.hypothesis})", part_now=self.part)
        res.info = {"segments": self.log, "part": self.part.to_log(),
                    "tcp_path": tcp_path_log([*self.tcp_path, self.ctx.arm.tcp_pose()[:3, 3]])}
        return res

    def _fail(self, why: str) -> SkillResult:
        self.ctx.arm.brake()
        self.ctx.arm.end_motion()
        return SkillResult.failure(why, segments=self.log, part=self.part.to_log())

    def halt(self) -> None:
        self.ctx.arm.brake()
        self.ctx.arm.end_motion()
