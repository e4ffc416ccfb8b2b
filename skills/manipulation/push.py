"""Push a hinged part with the closed hand along its arc about the hinge: further open from
behind its leaf, or closed from in front of it.

A pedestal arm that pulls a cabinet or microwave door by its handle runs out of reach (or
meets its own mount) long before the door is open enough to pass: the handle comes toward
the robot as the door swings.  Pulled part of the way (``openArticulated`` to ~35 deg) and let
go, the door leaves a gap behind its free edge; the hand goes in there and pushes the leaf's
inner face on round, which keeps the hand away from the robot instead of bringing it closer.
A door left open is closed the same way from the other side: the fingertips on its outer face
near the free edge sweep it back to its box's front, as a person closes one with the back of
the hand; at its stop the part resists and the contact reflex ends the push.

``isPushPossible(contact, push, end, part, swing)`` (the check) pushes toward ``swing`` deg --
open when it is past the part's opening now, closed when short of it -- and searches contact
poses (skills/manipulation/push_geometry.py) for one the arm reaches (with its approach) from
which the whole arc and the withdrawal after it are free.  The hand starts ``gap_m`` off the
leaf and moves as if the leaf stayed that far ahead of it (the planning scene's leaf leads the
hand by the gap), so the checks show the hand clear of the leaf everywhere and everything
else clear of both.

``pushPart(part_now, push, part)`` (the body) tracks that arc with the contact reflex (the
hand may touch the part), brakes when the tracking error says the part resists (at its stop),
then senses the part in the depth image where it came to rest."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from adl_exec.geometry import unit
from adl_exec.interfaces import ReflexSettings
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.manipulation.follow import GOAL_DEG, GOAL_M
from skills.manipulation.paths import MOVING, joint_path, retreat_failure
from skills.manipulation.push_geometry import (
    PushParams,
    contact_poses,
    edge_confirmed,
    estimated_edge,
    lag_angle,
    lag_pose,
    seen_edge,
    with_edge,
)
from skills.manipulation.scene import PART, place_part
from skills.manipulation.views import choose_view
from skills.motion.carried import CarriedObstacles
from skills.motion.errors import StoppedAtPose
from skills.motion.service import MotionError, grasp_postures, motion_service
from skills.motion.skills import retreat_pose
from skills.motion.values import ArmPose, Grasp
from skills.perception.articulated_sense import PartSenseParams, sense_part
from skills.perception.articulated_types import PartEstimate

TOUCH = frozenset({"handle", "part:face"})    # what the pushing hand may touch
CLOSING_NEAR = frozenset({"part:body", "carcass"})   # a leaf pushed flush: the hand ends at its box


def touch_for(closing: bool) -> frozenset[str]:
    """What the pushing hand may touch: the leaf and handle; closing, the box it closes on."""
    return TOUCH | CLOSING_NEAR if closing else TOUCH


def hand_end(q_goal: float, side: int, p: PushParams) -> float:
    """Where (rad) the hand's arc ends: past an opening goal (the leaf lags the hand), a
    little past closed (the part's stop ends it)."""
    return q_goal + (np.radians(p.beyond_deg) if side > 0 else -np.radians(p.close_beyond_deg))


def push_path(motion: Any, q_start: np.ndarray, part: PartEstimate, lag: float,
              q_end: float, p: PushParams, turn_share: float = 1.0
              ) -> tuple[np.ndarray, np.ndarray] | MotionError:
    """The joint path of the whole push from ``q_start`` (the hand at the part's opening now
    minus ``lag`` rad) to the hand at ``q_end`` (turning ``turn_share`` of the arc) and the
    withdrawal after it; or why not (the arc's failure says at which of its poses)."""
    closing = q_end < part.q
    try:
        with CarriedObstacles(motion.scene, MOVING, keep=False):   # put back on exit
            path, T_end = joint_path(motion, q_start, part, part.q - lag, q_end,
                                     keep_moved=True, turn_share=turn_share,
                                     near=CLOSING_NEAR if closing else frozenset())
            # the hand backs off the leaf 6 cm, or 3 when the elbow folded at the push's end
            # meets its limit first (the trees withdraw by the same two distances)
            retreat_failure(motion, path[-1], (p.withdraw_m, p.min_withdraw_m),
                            allowed=touch_for(closing), T=T_end)
    except MotionError as err:
        return err
    return path, T_end


def stroke_end(err: MotionError, part: PartEstimate, lag: float, q_end: float,
               p: PushParams) -> float | None:
    """Where (rad) a closing arc that stopped at one of its poses can end instead, a few
    poses short of it; None when it did not stop along the arc."""
    if not isinstance(err, StoppedAtPose) or err.kind != "pull":
        return None
    q0 = part.q - lag
    return q0 + (q_end - q0) * max(err.pose - p.stroke_back_poses, 0) / err.poses


class IsPushPossible(Skill):
    name = "isPushPossible"
    description = ("Plan pushing a hinged part with the closed hand to swing deg: further "
                   "open from behind its leaf, or closed from in front of it; where the "
                   "fingertips go in, and the arc.")
    params = (Param("contact", "Grasp", "out", "where the hand goes in: pre-pose, start, approach"),
              Param("push", "Trajectory", "out", "the arc that pushes the part"),
              Param("end", "Pose", "out", "the arm pose at the end of the arc"),
              Param("part", "PartEstimate", "in", "the part where it stands now"),
              Param("swing", "float", "in", "the opening to push it to, deg"))
    writes = (GOAL_M, GOAL_DEG)
    tuning: ClassVar[type] = PushParams

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        p = params_for(PushParams, self.ctx, self.name)
        part: PartEstimate = inputs["part"]
        swing = float(inputs["swing"])
        self.world.set("part_goal_m", 0.0)
        self.world.set("part_goal_deg", swing)
        q_goal = float(np.radians(swing))
        if part.joint != "revolute":
            return SkillResult.failure(f"a {part.joint} part is not pushed round a hinge")
        side = 1 if q_goal > part.q else -1
        why = self._refusal(part, q_goal, swing, side, p)
        if why:
            return SkillResult.failure(why)
        motion = motion_service(self.ctx)
        frame = self.ctx.camera.capture()
        edge, edge_seen = seen_edge(frame, part), "not seen"
        if edge is not None and not edge_confirmed(frame, part, edge):
            edge, edge_seen = None, "hidden"   # the rest of the leaf: the estimate's edge stands
        # the fingertips go in from the nearer of the two edges (the estimate is too wide
        # where the leaf merged with what stands beside it); the planning scene's leaf reaches
        # past the farther one by a margin, from now until the push has sensed it again, so
        # the way in keeps clear
        near_edge = min(estimated_edge(part), edge or np.inf)
        candidates = contact_poses(part, p, part.q, near_edge, side)
        part_plan = with_edge(part, max(estimated_edge(part), edge or 0.0) + p.edge_margin_m)
        place_part(motion, part_plan)
        seen = edge_seen if edge is None else f"seen {edge:.2f} m"
        return self._plan(motion, part, part_plan, candidates, seen, p, side,
                          hand_end(q_goal, side, p), swing)

    @staticmethod
    def _refusal(part: PartEstimate, q_goal: float, swing: float, side: int,
                 p: PushParams) -> str:
        """Why this push is not to be planned ('' when it is)."""
        if side < 0 and q_goal > np.radians(p.min_close_deg):
            return (f"the part is open {part.opening_text()} already, past {swing:.0f} deg: "
                    f"nothing to push")
        if side > 0 and part.q < np.radians(p.min_open_deg):
            return (f"the part is open {part.opening_text()}: less than {p.min_open_deg:.0f} "
                    f"deg leaves no room behind it")
        if side < 0 and part.q - q_goal < np.radians(p.min_close_deg):
            return (f"the part is open {part.opening_text()}, within {p.min_close_deg:.0f} "
                    f"deg of {swing:.0f} deg: nothing to push")
        return ""

    def _plan(self, motion: Any, part: PartEstimate, part_plan: PartEstimate,
              candidates: list[tuple[np.ndarray, np.ndarray]], seen: str,
              p: PushParams, side: int, q_end: float, swing: float) -> SkillResult:
        q_now, _ = self.ctx.arm.joint_state()
        lagged = [lag_pose(part, T, -lag_angle(part, T, p.gap_m, side)) for T, _ in candidates]
        options = grasp_postures(motion, [(T, T[:3, 2].copy()) for T in lagged], q_now,
                                 self.ctx.rng, p.pre_m, fallback=side > 0)
        closing = side < 0
        shares = p.close_turn_shares if closing else (1.0,)
        tried = options[:p.max_close_postures if closing else p.max_postures]
        first, stroke = "", None
        for rank, option in enumerate(tried, 1):
            lag = lag_angle(part, option[1], p.gap_m, side)
            for share in shares:
                out = push_path(motion, option[3], part_plan, lag, q_end, p, share)
                if not isinstance(out, MotionError):
                    return self._success(motion, part, out, option, rank, len(options),
                                         f"to {swing:.0f} deg", seen, len(candidates), closing)
                first = first or str(out)
                q_stop = stroke_end(out, part, lag, q_end, p) if closing else None
                if q_stop is not None and (stroke is None or q_stop < stroke[0]):
                    stroke = (q_stop, rank, option, share, lag)
        if stroke is not None and part.q - stroke[0] >= np.radians(p.min_stroke_deg):
            # no arm posture sweeps the whole arc: push as far as the best one can; the
            # part, sensed short of closed, is pushed again from where it stands
            q_stop, rank, option, share, lag = stroke
            out = push_path(motion, option[3], part_plan, lag, q_stop, p, share)
            if not isinstance(out, MotionError):
                return self._success(motion, part, out, option, rank, len(options),
                                     f"to {np.degrees(q_stop):.0f} deg (a stroke toward "
                                     f"{swing:.0f} deg)", seen, len(candidates), closing)
        return SkillResult.failure(
            f"no way to push the part from {part.opening_text()} to {swing:.0f} deg: the "
            f"cheapest {len(tried)} of {len(options)} reachable postures of "
            f"{len(candidates)} contact poses" + (f"; from the cheapest: {first}"
                                                  if first else ""))

    @staticmethod
    def _success(motion: Any, part: PartEstimate, out: tuple[np.ndarray, np.ndarray],
                 option: tuple, rank: int, n_options: int, goal: str, seen: str,
                 n_candidates: int, closing: bool) -> SkillResult:
        path, T_end = out
        _, T, T_pre, q, q_pre, approach = option
        push = motion.timed(path, kind="push", allowed=touch_for(closing),
                            end_pose=T_end)
        contact = Grasp("part:face", ArmPose(T_pre, q_pre), ArmPose(T, q),
                        np.asarray(approach, float), width=0.0)
        edge_text = f"{seen}, estimated {estimated_edge(part):.2f} m from the hinge"
        return SkillResult.success(
            f"push from {part.opening_text()} {goal}, the free edge {edge_text}, from contact "
            f"posture {rank} of {n_options} ({n_candidates} contact poses), "
            f"{push.duration:.1f} s", contact=contact, push=push, end=ArmPose(T_end, push.q[-1]))


class PushPart(Skill):
    name = "pushPart"
    description = ("Push a hinged part open or closed along the planned arc (contact reflex "
                   "on, braking when it resists; a hit at the closed stop ends a closing push), "
                   "then sense where it came to rest.")
    params = (Param("part_now", "PartEstimate", "out", "the part as sensed at the end"),
              Param("push", "Trajectory", "in", "the check's arc"),
              Param("part", "PartEstimate", "in", "the part as perceived before the push"))
    long_running = True
    reads = ("part_goal_deg",)
    writes = (PART,)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        self.p = params_for(PushParams, self.ctx, "isPushPossible")
        self.part: PartEstimate = inputs["part"]
        self.traj = inputs["push"]
        q, _ = self.ctx.arm.joint_state()
        if float(np.max(np.abs(q - self.traj.q[0]))) > 0.05:
            return SkillResult.failure("the arm is not where the push was planned from")
        self.tcp0 = self.ctx.arm.tcp_pose()[:3, 3].copy()
        self.t0, self.max_err, self.resisted, self.at_stop = self.ctx.time, 0.0, False, False
        self.tracking = self.ctx.arm.track(self.traj, self.t0, ReflexSettings(self.p.reflex_n))
        return SkillResult.running()

    def tick(self) -> SkillResult:
        arm = self.ctx.arm
        if self.tracking.hit is not None and not self.at_stop:
            arm.brake()
            if not self._at_stop():
                arm.end_motion()
                return SkillResult.failure(f"unexpected contact ({self.tracking.hit.force_n:.1f}"
                                           f" N) while pushing the part")
            self.at_stop = self.resisted = True   # closed against its stop: sensed at rest
        q, qd = arm.joint_state()
        q_des, _ = self.traj.sample(self.ctx.time - self.t0)
        err = float(np.max(np.abs(q - q_des)))
        self.max_err = max(self.max_err, err)
        if err > self.p.force_error_rad:
            self.resisted = True
            arm.brake()
        still = float(np.max(np.abs(qd))) < 0.02
        over = self.ctx.time - self.t0 > self.traj.duration + self.p.settle_s
        if not still and not over:
            return SkillResult.running()
        if not (self.tracking.done or self.resisted) and not over:
            return SkillResult.running()
        arm.end_motion()
        return self._sense()

    def _at_stop(self) -> bool:
        """Is the hand, pushing the part closed, within ``stop_window_deg`` of closed?"""
        goal = self.world.get("part_goal_deg")
        if goal is None or self.part.q <= np.radians(float(goal)):
            return False           # a push open: its goal is no stop
        q_hand = self.part.q + self._hand_angle()
        return bool(q_hand < np.radians(float(goal) + self.p.stop_window_deg))

    def _hand_angle(self) -> float:
        """How far (rad) the hand went round the hinge since the push began."""
        axis = unit(np.asarray(self.part.joint_axis, float))
        c = np.asarray(self.part.joint_point, float)
        a0, a1 = self.tcp0 - c, self.ctx.arm.tcp_pose()[:3, 3] - c
        a0, a1 = a0 - axis * (axis @ a0), a1 - axis * (axis @ a1)
        return float(np.arctan2(axis @ np.cross(a0, a1), a0 @ a1))

    def _sense(self) -> SkillResult:
        q_hand = self.part.q + self._hand_angle()
        choose_view(self.ctx.camera, self.part, q_hand)
        sensed = sense_part(self.ctx.camera.capture(), self.part, q_hand,
                            params_for(PartSenseParams, self.ctx, "sensePart"))
        info = {"max_tracking_error": round(self.max_err, 4), "resisted": self.resisted,
                "at_stop": self.at_stop,
                "hand_deg": round(float(np.degrees(q_hand)), 1)}
        if isinstance(sensed, str):   # the hand went round with the leaf ahead of it
            part, how = self.part.at(q_hand), f"not seen ({sensed}); by the hand"
        else:
            part, how = sensed.part, "seen"
        place_part(motion_service(self.ctx), part)
        self.world.set("part", part)
        res = SkillResult.success(f"pushed the part to {part.opening_text()} ({how})",
                                  part_now=part)
        res.info = info
        return res

    def halt(self) -> None:
        self.ctx.arm.brake()
        self.ctx.arm.end_motion()


class IsWithdrawPossible(Skill):
    name = "isWithdrawPossible"
    description = ("Plan backing the empty hand straight off the part it pushed, back along "
                   "its fingers (m).")
    params = (Param("traj", "Trajectory", "out", "the withdrawal"),
              Param("end", "Pose", "out", "the arm pose after it"),
              Param("distance", "float", "in", "metres to back off"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx)
        q0, _ = self.ctx.arm.joint_state()
        T1 = retreat_pose(motion.kin.fk(q0), float(inputs["distance"]))
        try:
            traj = motion.straight_line(q0, T1, kind="retreat", allowed=touch_for(True))
        except MotionError as err:
            return SkillResult.failure(f"withdrawing from the part: {err}")
        return SkillResult.success(f"withdraw in {traj.duration:.2f} s", traj=traj,
                                   end=ArmPose(T1, traj.q[-1]))
