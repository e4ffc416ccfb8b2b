"""Push a hinged part further open with the closed hand: from behind its leaf, near the free
edge, the fingertips sweep it along its arc about the hinge.

A pedestal arm that pulls a cabinet or microwave door by its handle runs out of reach (or
meets its own mount) long before the door is open enough to pass: the handle comes toward
the robot as the door swings.  Pulled part of the way (``openArticulated`` to ~35 deg) and let
go, the door leaves a gap behind its free edge; the hand goes in there and pushes the leaf's
inner face on round, which keeps the hand away from the robot instead of bringing it closer.

``isPushPossible(contact, push, end, part, swing)`` (the check) searches contact poses --
insets from the free edge, heights on the leaf, the fingers tilted from the leaf's normal and
leaning down or toward the hinge, either wrist turn -- for one the arm reaches (with its
approach) from which the whole arc to ``swing`` deg and the withdrawal after it are free.  The
hand starts ``gap_m`` behind the leaf and moves as if the leaf stayed that far ahead of it
(the planning scene's leaf leads the hand by the gap), so the checks show the hand clear of
the leaf everywhere and everything else clear of both.

``pushPart(part_now, push, part)`` (the body) tracks that arc with the contact reflex (the
hand may touch the part), brakes when the tracking error says the part resists (at its stop),
then senses the part in the depth image where it came to rest."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from adl_exec.geometry import rotation_about, unit
from adl_exec.interfaces import ReflexSettings
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.manipulation.follow import GOAL_DEG, GOAL_M
from skills.manipulation.paths import MOVING, joint_path
from skills.manipulation.scene import CLEARANCE, FACE_THICKNESS, PART, place_part
from skills.manipulation.views import choose_view
from skills.motion.carried import CarriedObstacles
from skills.motion.service import MotionError, grasp_postures, line_poses, motion_service
from skills.motion.skills import retreat_pose
from skills.motion.values import ArmPose, Grasp
from skills.perception.articulated_sense import PartSenseParams, sense_part
from skills.perception.articulated_types import PartEstimate
from skills.perception.cloud import pixel_points, strided_pixels
from skills.perception.frame import Frame

TOUCH = frozenset({"handle", "part:face"})    # what the pushing hand may touch


@dataclass(frozen=True)
class PushParams:
    """The push's tuning (``skill_params: {isPushPossible: {...}}``); lengths in m."""

    insets_m: tuple[float, ...] = (0.05, 0.09)      # contact from the free edge, along the leaf
    heights: tuple[float, ...] = (0.9, 0.75, 0.5)   # contact height: share of the leaf's height
    tilts_deg: tuple[float, ...] = (45.0, 65.0)     # the fingers' angle from the leaf's normal
    leans_deg: tuple[float, ...] = (0.0, 45.0, 90.0)   # ... leaning down (0) to the hinge (90)
    tip_m: float = 0.01               # the closed fingertips beyond the tool frame
    gap_m: float = 0.03               # the fingertips start this far behind the leaf
    edge_margin_m: float = 0.04       # the planning scene's leaf reaches this far beyond the
    #                                   farther of the seen and the estimated free edge
    pre_m: float = 0.08               # the approach, back along the fingers
    beyond_deg: float = 3.0           # the hand ends this far past the goal (the leaf lags)
    min_open_deg: float = 15.0        # a leaf opened less leaves no room behind it
    withdraw_m: float = 0.06          # backing off the leaf afterwards
    max_postures: int = 12            # the cheapest this many are tried with the whole arc
    reflex_n: float = 15.0            # N: the contact reflex while pushing
    force_error_rad: float = 0.05     # rad of tracking error: the part resists
    settle_s: float = 1.0             # s after the arc for the leaf to come to rest


def leaf_frame(part: PartEstimate) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The closed leaf's (n, e, v): its normal toward the robot, the direction in it from the
    hinge toward its free edge, and up."""
    n = unit(np.asarray(part.normal, float))
    u = unit(np.asarray(part.u, float))
    e = u if u @ (np.asarray(part.point, float) - part.joint_point) > 0 else -u
    v = unit(np.cross(n, u))
    return n, e, (v if v[2] >= 0 else -v)


def leaf_now(part: PartEstimate) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The leaf where it stands at its opening now: (centre, n, e, v) of ``leaf_frame``."""
    c, n, _ = part.face_now()
    R_q, _ = part.transform(part.q)
    _, e0, v0 = leaf_frame(part)
    return c, n, R_q @ e0, R_q @ v0


def estimated_edge(part: PartEstimate) -> float:
    """The free edge's distance (m) from the hinge line, by the estimate's face."""
    _, e, _ = leaf_frame(part)
    return float(e @ (np.asarray(part.point, float) - part.joint_point)) + 0.5 * part.width


def seen_edge(frame: Frame, part: PartEstimate, min_points: int = 80) -> float | None:
    """The free edge's distance (m) from the hinge line as the depth image shows the leaf now:
    the far end of the points on its plane.  A face the detector saw closed may have merged
    with the object's front beside it (a microwave's door and its panel: 9 cm too wide), and
    the push must go in behind the leaf, not beside it.  None when too little of it is seen."""
    c, n, e, v = leaf_now(part)
    P = pixel_points(frame, strided_pixels(frame, 2))
    along = (P - np.asarray(part.joint_point, float)) @ e
    on = ((np.abs((P - c) @ n) < 0.01) & (np.abs((P - c) @ v) < 0.5 * part.height - 0.02)
          & (along > 0.0) & (along < 1.3 * estimated_edge(part)))
    if np.count_nonzero(on) < min_points:
        return None
    return float(np.percentile(along[on], 99.0))


def with_edge(part: PartEstimate, edge_m: float) -> PartEstimate:
    """The estimate with its face's free edge ``edge_m`` from the hinge line (the hinge side
    kept): wider or narrower, its centre moved along the face by half the change."""
    _, e, _ = leaf_frame(part)
    grow = float(edge_m) - estimated_edge(part)
    return replace(part, width=max(part.width + grow, 0.05),
                   point=np.asarray(part.point, float) + e * 0.5 * grow)


def edge_confirmed(frame: Frame, part: PartEstimate, edge_m: float, beyond_m: float = 0.05,
                   shares: tuple[float, ...] = (0.25, 0.4, 0.55, 0.7)) -> bool:
    """Does the depth image show the leaf ending at ``edge_m`` from the hinge?  Just beyond it,
    on the leaf's plane at several heights, the camera must see something farther away (what
    stands behind the leaf), not nearer (an arm hiding the rest of the leaf) nor the leaf
    itself; at least half the heights must say so."""
    c, n, e, v = leaf_now(part)
    foot = np.asarray(part.joint_point, float)
    foot = foot + v * (v @ (c - foot)) + n * (n @ (c - foot))   # the hinge line at the centre
    T_cam_world = np.linalg.inv(frame.T_world_cam)
    H, W = frame.depth.shape
    behind = 0
    for share in shares:
        x = foot + e * (edge_m + beyond_m) + v * (share - 0.5) * part.height
        xc = T_cam_world[:3, :3] @ x + T_cam_world[:3, 3]
        if xc[2] <= 0.05:
            continue
        col = int(round(frame.K[0, 0] * xc[0] / xc[2] + frame.K[0, 2]))
        row = int(round(frame.K[1, 1] * xc[1] / xc[2] + frame.K[1, 2]))
        if 0 <= row < H and 0 <= col < W and np.isfinite(frame.depth[row, col]):
            behind += int(float(frame.depth[row, col]) > xc[2] + 0.02)
    return behind * 2 >= len(shares)


def contact_poses(part: PartEstimate, p: PushParams, q: float,
                  edge_m: float | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
    """(TCP pose 4x4, approach) candidates with the fingertips on the leaf's inner face at
    opening ``q`` (rad), world frame, the free edge ``edge_m`` from the hinge line (default:
    the estimate's)."""
    n, e, v = leaf_frame(part)
    R_q, t_q = part.transform(q)
    centre = np.asarray(part.point, float)
    from_hinge = float(e @ (centre - part.joint_point))
    edge = estimated_edge(part) if edge_m is None else float(edge_m)
    out = []
    for inset in p.insets_m:
        for share in p.heights:
            point = (centre + e * (edge - inset - from_hinge)
                     + v * (share - 0.5) * part.height - n * (FACE_THICKNESS + CLEARANCE))
            for tilt in np.radians(p.tilts_deg):
                for lean in np.radians(p.leans_deg):
                    w = np.cos(lean) * -v + np.sin(lean) * -e
                    z = unit(np.cos(tilt) * n + np.sin(tilt) * w)
                    y0 = unit(np.cross(z, n))
                    for y in (y0, -y0):
                        T = np.eye(4)
                        T[:3, :3] = R_q @ np.column_stack([np.cross(y, z), y, z])
                        T[:3, 3] = R_q @ (point - z * p.tip_m) + t_q
                        out.append((T, T[:3, 2].copy()))
    return out


def hinge_radius(part: PartEstimate, x: np.ndarray) -> float:
    """How far (m) the point ``x`` is from the part's hinge line."""
    return float(np.linalg.norm(np.cross(unit(np.asarray(part.joint_axis, float)),
                                         np.asarray(x, float) - part.joint_point)))


def lag_angle(part: PartEstimate, T: np.ndarray, gap_m: float) -> float:
    """The angle (rad) about the hinge that puts the hand at ``T`` ``gap_m`` behind the leaf."""
    return gap_m / max(hinge_radius(part, T[:3, 3]), 0.05)


def lag_pose(part: PartEstimate, T: np.ndarray, angle: float) -> np.ndarray:
    """``T`` turned about the part's hinge by ``angle`` (rad; negative: behind the leaf)."""
    R = rotation_about(unit(np.asarray(part.joint_axis, float)), angle)
    c = np.asarray(part.joint_point, float)
    out = T.copy()
    out[:3, :3] = R @ T[:3, :3]
    out[:3, 3] = R @ (T[:3, 3] - c) + c
    return out


def push_failure(motion: Any, q_start: np.ndarray, part: PartEstimate, lag: float,
                 q_goal: float, p: PushParams) -> tuple[np.ndarray, np.ndarray] | str:
    """The joint path of the whole push from ``q_start`` (the hand ``lag`` rad behind the leaf
    at the part's opening now) to ``q_goal`` and the withdrawal after it, or why not."""
    try:
        with CarriedObstacles(motion.scene, MOVING, keep=False):   # put back on exit
            path, T_end = joint_path(motion, q_start, part, part.q - lag,
                                     q_goal + np.radians(p.beyond_deg), keep_moved=True)
            motion.cartesian_path(path[-1], line_poses(T_end, retreat_pose(T_end,
                                                                           p.withdraw_m)),
                                  kind="retreat", allowed=TOUCH)
    except MotionError as err:
        return str(err)
    return path, T_end


class IsPushPossible(Skill):
    name = "isPushPossible"
    description = ("Plan pushing a hinged part further open with the closed hand from behind "
                   "its leaf: where the fingertips go in, and the arc to swing deg.")
    params = (Param("contact", "Grasp", "out", "where the hand goes in: pre-pose, start, approach"),
              Param("push", "Trajectory", "out", "the arc that pushes the part open"),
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
        if part.q >= q_goal:
            return SkillResult.failure(f"the part is open {part.opening_text()} already, "
                                       f"past {swing:.0f} deg: nothing to push")
        if part.q < np.radians(p.min_open_deg):
            return SkillResult.failure(f"the part is open {part.opening_text()}: less than "
                                       f"{p.min_open_deg:.0f} deg leaves no room behind it")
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
        candidates = contact_poses(part, p, part.q, near_edge)
        part_plan = with_edge(part, max(estimated_edge(part), edge or 0.0) + p.edge_margin_m)
        place_part(motion, part_plan)
        seen = edge_seen if edge is None else f"seen {edge:.2f} m"
        return self._plan(motion, part, part_plan, candidates, seen, p, q_goal, swing)

    def _plan(self, motion: Any, part: PartEstimate, part_plan: PartEstimate,
              candidates: list[tuple[np.ndarray, np.ndarray]], seen: str,
              p: PushParams, q_goal: float, swing: float) -> SkillResult:
        q_now, _ = self.ctx.arm.joint_state()
        lagged = [lag_pose(part, T, -lag_angle(part, T, p.gap_m)) for T, _ in candidates]
        options = grasp_postures(motion, [(T, T[:3, 2].copy()) for T in lagged], q_now,
                                 self.ctx.rng, p.pre_m)
        first = ""
        for rank, (_, T, T_pre, q, q_pre, approach) in enumerate(options[:p.max_postures], 1):
            out = push_failure(motion, q, part_plan, lag_angle(part, T, p.gap_m), q_goal, p)
            if isinstance(out, str):
                first = first or out
                continue
            path, T_end = out
            push = motion.timed(path, kind="push", allowed=TOUCH, end_pose=T_end)
            contact = Grasp("part:face", ArmPose(T_pre, q_pre), ArmPose(T, q),
                            np.asarray(approach, float), width=0.0)
            edge_text = f"{seen}, estimated {estimated_edge(part):.2f} m from the hinge"
            return SkillResult.success(
                f"push from {part.opening_text()} to {swing:.0f} deg, the free edge "
                f"{edge_text}, from contact posture {rank} of {len(options)} "
                f"({len(candidates)} contact poses), {push.duration:.1f} s", contact=contact,
                push=push, end=ArmPose(T_end, push.q[-1]))
        return SkillResult.failure(
            f"no way to push the part from {part.opening_text()} to {swing:.0f} deg: the "
            f"cheapest {min(len(options), p.max_postures)} of {len(options)} reachable "
            f"postures of {len(candidates)} contact poses" + (f"; from the cheapest: {first}"
                                                              if first else ""))


class PushPart(Skill):
    name = "pushPart"
    description = ("Push a hinged part open along the planned arc (contact reflex on, braking "
                   "when it resists), then sense where it came to rest.")
    params = (Param("part_now", "PartEstimate", "out", "the part as sensed at the end"),
              Param("push", "Trajectory", "in", "the check's arc"),
              Param("part", "PartEstimate", "in", "the part as perceived before the push"))
    long_running = True
    writes = (PART,)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        self.p = params_for(PushParams, self.ctx, "isPushPossible")
        self.part: PartEstimate = inputs["part"]
        self.traj = inputs["push"]
        q, _ = self.ctx.arm.joint_state()
        if float(np.max(np.abs(q - self.traj.q[0]))) > 0.05:
            return SkillResult.failure("the arm is not where the push was planned from")
        self.tcp0 = self.ctx.arm.tcp_pose()[:3, 3].copy()
        self.t0, self.max_err, self.resisted = self.ctx.time, 0.0, False
        self.tracking = self.ctx.arm.track(self.traj, self.t0, ReflexSettings(self.p.reflex_n))
        return SkillResult.running()

    def tick(self) -> SkillResult:
        arm = self.ctx.arm
        if self.tracking.hit is not None:
            arm.brake()
            arm.end_motion()
            return SkillResult.failure(f"unexpected contact ({self.tracking.hit.force_n:.1f} N) "
                                       "while pushing the part")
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
            traj = motion.straight_line(q0, T1, kind="retreat", allowed=TOUCH)
        except MotionError as err:
            return SkillResult.failure(f"withdrawing from the part: {err}")
        return SkillResult.success(f"withdraw in {traj.duration:.2f} s", traj=traj,
                                   end=ArmPose(T1, traj.q[-1]))
