"""Self-feeding skills (thesis ch. 4, 5.2.2): grasp the spoon, scoop, feed, trace back.

Everything here plans from what the robot perceived and knows: the spoon estimate (its handle),
the spoon's known model (skills/spoon_model.py), the bowl's rim circle, the table plane and the
user's mouth.  The held spoon is attached to the planning scene in two parts -- ``spoon:tip``
(scoop and neck) and ``spoon:handle`` -- so free and constrained motions keep it clear of the
table, the bowl and the user; only the tip may enter the user's clearance zone, and only on the
final, slow approach to the mouth.

Frames: the spoon frame of skills/spoon_model.py (origin scoop centre on its floor, x toward the
handle's end, z the scoop's normal).  A level spoon has z vertical.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pybullet as p
from scipy.spatial.transform import Rotation, Slerp

from adl_exec.geometry import Pose, angle_between_rotations, rotation_about, unit
from adl_exec.skill import Param, Skill, SkillResult
from skills.motion.constraints import Constraints
from skills.motion.service import (
    MotionError,
    MotionService,
    grasp_postures,
    line_poses,
    motion_service,
)
from skills.motion.skills import concatenate
from skills.motion.timing import servo_move
from skills.motion.types import Trajectory
from skills.motion.values import ArmPose, Grasp, HeldObject, config_of, start_config
from skills.perception.cloud import pixel_points, ransac_planes, strided_pixels
from skills.perception.food import food_in_bowl
from skills.spoon_model import (
    HANDLE_RISE,
    NECK_LEN,
    NOMINAL_HANDLE_LENGTH,
    SCOOP_LEN,
    SCOOP_PLATE,
    SCOOP_RIM,
    SCOOP_W,
    SCOOP_WALL,
    spoon_frame_from_handle,
)

PRE_GRASP = 0.10            # m: stand-off before closing on the handle
GRASP_TILTS_DEG = (0.0, 30.0, -30.0, 50.0, -50.0)
SCOOP_PITCH = np.radians(25.0)  # tip down while dipping and dragging
DIP_EDGE = 0.005            # m: the front edge above the bowl's floor while dragging: below the
#                             centres of 15 mm pieces, so they ride over the lip, not ahead of it
DRAG_START = 0.60           # of the rim radius: scoop centre on the handle's side at the dip
WALL_MARGIN = 0.012         # m: the front edge stops this short of the (prior) wall ...
WALL_MARGIN_LOCATED = 0.006  # m: ... or this once the camera has located the spoon in the hand
#   (IsFoodOnSpoon).  The late bites' food lies at the wall's foot: with the estimate corrected
#   (9 mm) and 12 mm, seed 201's last bite lifted nothing in five scoops; 6 mm lifted a piece
ROLL_BACK = np.radians(-6.0)  # the roll ends tilted back: food rests against the back rim
ROLL_RISE = 0.03            # m: the front edge rises this much while rolling
ROLL_STEPS = 8
SCOOP_YAWS_DEG = (0.0, 28.0, -28.0, 14.0, -14.0, 40.0, -40.0)  # successive scoops turn the drag
SCOOP_NEAR_BEST = 0.8       # directions seeing this share of the best one's food are "as good"
SPOON_AXIAL_UNCERTAINTY = 0.012  # m: the spoon may sit this far off along its axis in the hand
HANDLE_HALF_THICKNESS = 0.004  # m: the handle's underside below its axis
HANDLE_MARGIN = 0.006       # m: neck and handle clear the bowl's wall and rim by this
BOWL_WALL = 0.006           # m: prior wall thickness
BOWL_FLOOR_FRACTION = 0.45  # prior: a cereal bowl's flat floor spans this much of its rim
LIFT_HEIGHT = 0.10          # m: above the rim, level, at the end of the scoop
BOWL_BOTTOM = 0.006         # m: prior, a bowl's floor is this far above the table
MOUTH_STANDOFF = 0.045      # m: scoop centre in front of the perceived lips when feeding: the
#   front edge 1.25 cm from them, which leaves room for ~9 mm of hand-spoon error along the
#   handle on the first bite (not yet corrected: a heaped scoop hides its floor).  3.5 cm put
#   the edge at the lips, and on seed 206 the tip hit the face: the spoon tilted 61 degrees in
#   the hand and a piece fell on the user
MOUTH_STANDOFF_LOCATED = 0.035  # m: ... once the camera has located the spoon in the hand
#   (IsFoodOnSpoon, within ~2 mm): the front edge at the lips, 7.5 mm from the skull under them,
#   so pieces at the back rim come 1 cm nearer the mouth (seed 245: 0 of 3 delivered at 4.5 cm)
APPROACH = 0.10             # m: the slow final approach to the mouth
APPROACH_SPEED = 0.08       # fraction of the joint velocity limits on that approach
FEED_YAWS_DEG = (0.0, 20.0, -20.0, 35.0, -35.0)  # handle directions tried at the mouth
TORSO_HALF = (0.13, 0.22)   # m, front-back and across: a seated adult's torso (prior)
TORSO_BACK = 0.04           # m, the torso's centre behind the head's
TORSO_DROP = 0.08           # m, the torso's top below the head's bottom (the neck)
USER_CLEARANCE = 0.05       # m: nothing but the spoon's tip comes closer to the user
DESCENT_LEVEL = 0.0         # m: the level scoop goes back down to this far above the rim
LEVEL_TOL_DEG = 5.0         # the planned tolerance (the task's hard limit is 10 deg)
IN_BOWL = frozenset({"spoon~bowl"})
CLEAR = frozenset()   # nothing may touch: the planning bowl is hollow, the tray stays off it
AT_MOUTH = frozenset({"spoon:tip~user_zone"})


# ---------------------------------------------------------------------------------- geometry
def level_frame(centre: np.ndarray, x_dir: np.ndarray) -> np.ndarray:
    """A level spoon frame at ``centre`` whose x axis is ``x_dir`` made horizontal."""
    x = np.asarray(x_dir, float).copy()
    x[2] = 0.0
    x = unit(x)
    z = np.array([0.0, 0.0, 1.0])
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = centre
    return T


def tcp_for(T_spoon: np.ndarray, held: HeldObject) -> np.ndarray:
    """The TCP pose that puts the held spoon's frame at ``T_spoon``."""
    return T_spoon @ np.linalg.inv(held.T_tcp_obj)


def spoon_poses(S0: np.ndarray, S1: np.ndarray, step: float = 0.004,
                step_deg: float = 1.5) -> list[np.ndarray]:
    """Spoon frames along a straight line from S0 to S1 (orientation slerped), at most
    ``step`` m and ``step_deg`` degrees apart."""
    turn = float(np.degrees(angle_between_rotations(S0[:3, :3], S1[:3, :3])))
    dist = float(np.linalg.norm(S1[:3, 3] - S0[:3, 3]))
    n = max(2, int(np.ceil(max(dist / step, turn / step_deg))))
    return line_poses(S0, S1, max(dist / n, 1e-6)) if dist > 1e-6 else \
        line_poses_rot(S0, S1, n)


def line_poses_rot(S0: np.ndarray, S1: np.ndarray, n: int) -> list[np.ndarray]:
    """``n`` frames turning in place from S0 to S1."""
    slerp = Slerp([0, 1], Rotation.from_matrix([S0[:3, :3], S1[:3, :3]]))
    out = []
    for k in range(1, n + 1):
        T = S0.copy()
        T[:3, :3] = slerp(k / n).as_matrix()
        out.append(T)
    return out


def attach_spoon(motion: MotionService, held: HeldObject) -> None:
    """The held spoon becomes part of the robot in the planning scene (tip and handle)."""
    scene = motion.scene
    tip = np.eye(4)
    tip[:3, 3] = [SCOOP_WALL / 2 + NECK_LEN / 2 - SCOOP_WALL, 0.0, SCOOP_RIM / 2]
    scene.attach("spoon:tip", p.GEOM_BOX,
                 [SCOOP_LEN / 2 + SCOOP_WALL + NECK_LEN / 2, SCOOP_W / 2 + SCOOP_WALL,
                  SCOOP_RIM / 2 + 0.001],
                 held.T_tcp_obj @ tip)
    handle_len = NOMINAL_HANDLE_LENGTH - NECK_LEN
    h = np.eye(4)
    h[:3, :3] = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], float)   # cylinder z -> spoon x
    h[:3, 3] = [SCOOP_LEN / 2 + SCOOP_WALL + NECK_LEN + handle_len / 2, 0.0, HANDLE_RISE]
    scene.attach("spoon:handle", p.GEOM_CYLINDER, [0.008, handle_len], held.T_tcp_obj @ h)


def spoon_grasp_candidates(spoon: Any) -> list[tuple[np.ndarray, np.ndarray]]:
    """(TCP grasp pose, approach) on the handle (sec. 4.4): approach normal to the vertical plane
    through the axis, fingers closing across the handle; also pitched about the axis."""
    d = unit(spoon.axis)
    out = []
    for tilt in GRASP_TILTS_DEG:
        ang = np.radians(tilt)
        Rt = rotation_about(d, ang)
        a = Rt @ unit(spoon.approach)
        for y0 in (unit(spoon.closing), -unit(spoon.closing)):
            y = Rt @ y0
            T = np.eye(4)
            T[:3, :3] = np.column_stack([np.cross(y, a), y, a])
            T[:3, 3] = spoon.point
            out.append((T, a))
    return out


def pitched_frame(centre: np.ndarray, u: np.ndarray, pitch: float) -> np.ndarray:
    """A spoon frame with x along horizontal ``u`` raised by ``pitch`` rad (tip down)."""
    T = level_frame(centre, u)
    R = rotation_about(T[:3, 1], -pitch)
    T[:3, :3] = R @ T[:3, :3]
    return T


def bowl_wall_radius(R: float, depth: float, height: float) -> float:
    """Prior on a bowl's inside (a round-bottomed cereal bowl of rim radius ``R`` and inner
    ``depth``): the flat floor spans BOWL_FLOOR_FRACTION of the rim radius and the wall widens
    toward the rim; linear in height here, which is inside any convex (bulging) profile."""
    f = float(np.clip(height / max(depth, 1e-3), 0.0, 1.0))
    return R * (BOWL_FLOOR_FRACTION + (1.0 - BOWL_FLOOR_FRACTION) * f)


def _centre_for_edge(xy: np.ndarray, u: np.ndarray, pitch: float, edge_z: float) -> np.ndarray:
    """Scoop centre such that the front edge of a spoon pitched ``pitch`` (tip down) is at
    height ``edge_z``; ``xy`` is the centre's horizontal position."""
    lip = SCOOP_LEN / 2 + SCOOP_WALL
    return np.array([xy[0], xy[1], edge_z + lip * np.sin(pitch) + SCOOP_PLATE * np.cos(pitch)])


def _handle_points(handle_length: float = NOMINAL_HANDLE_LENGTH) -> np.ndarray:
    """Spoon-frame points on the underside of the tray, neck and handle: what must stay above
    the bowl's floor, wall and rim while the tray is inside the bowl."""
    x0 = SCOOP_LEN / 2 + SCOOP_WALL
    xs = np.linspace(x0, x0 + handle_length, 24)
    handle = np.column_stack([xs, np.zeros_like(xs), np.full_like(xs, HANDLE_RISE -
                                                                   HANDLE_HALF_THICKNESS)])
    xt = np.linspace(-x0, x0, 12)       # the tray's underside: it may not scrape the bowl
    tray = np.column_stack([xt, np.zeros_like(xt), np.full_like(xt, -SCOOP_PLATE)])
    return np.vstack([tray, handle])


def clear_handle(T: np.ndarray, centre: np.ndarray, R: float, floor: float,
                 uncertainty: float = SPOON_AXIAL_UNCERTAINTY) -> np.ndarray:
    """Raise spoon frame ``T`` just enough that its neck and handle clear the bowl prior's wall
    and rim by HANDLE_MARGIN, for the spoon anywhere within ``uncertainty`` along its axis in
    the hand (the grasp moves it that much along the handle)."""
    depth = centre[2] - floor
    r0 = bowl_wall_radius(R, depth, 0.0)
    need = 0.0
    for shift in (-uncertainty, 0.0, uncertainty):
        pts = (T[:3, :3] @ (_handle_points() + [shift, 0.0, 0.0]).T).T + T[:3, 3]
        rho = np.linalg.norm(pts[:, :2] - centre[:2], axis=1)
        wall = depth * np.clip((rho - r0) / (R - r0), 0.0, 1.0)
        near = rho < R + BOWL_WALL + HANDLE_MARGIN
        if near.any():
            need = max(need, float(np.max(floor + wall[near] + HANDLE_MARGIN - pts[near, 2])))
    out = T.copy()
    out[2, 3] += max(need, 0.0)
    return out


def scoop_spoon_frames(S_rest: np.ndarray, bowl: Any, floor_z: float | None = None,
                       yaw: float = 0.0, wall_margin: float = WALL_MARGIN,
                       ) -> tuple[list[list[np.ndarray]], np.ndarray]:
    """The scoop (dip, drag, roll, lift) as spoon frames from where the spoon rests in the bowl.

    Unstick: straight up from the rest.  Dip: tip down (SCOOP_PITCH) on the handle's side of
    the centre, the front edge DIP_EDGE above the bowl's floor -- inside the heap of food, not
    on the floor, so a few mm of error in the spoon-in-hand estimate cost no jam.  Drag: tip
    first across the bowl to short of the far wall; pieces ride over the low front lip.  Roll:
    about the front edge, to tilted back (food slides against the high back rim), the edge
    rising straight up (not along the wall: that shovels food over the rim) and the whole
    spoon as high as the handle needs to clear the rim.  Lift: level, straight up above the rim.
    ``yaw`` (rad) turns the drag about the bowl's centre from the rest direction, so repeated
    scoops take food from fresh parts of the bowl.  ``wall_margin``: the front edge stops this
    short of the prior wall (less once the spoon's place in the hand is measured).
    Returns the segments (the first, unstick, may touch the bowl with the whole spoon; the rest
    touch nothing of the planning scene's hollow bowl) and the lifted (end) frame.
    """
    c = np.asarray(bowl.centre, float)
    R = float(bowl.radius)
    x = S_rest[:3, 0]
    u = rotation_about(np.array([0.0, 0.0, 1.0]), yaw) @ unit(np.array([x[0], x[1], 0.0]))
    floor = floor_z if floor_z is not None else c[2] - 0.05
    lip = SCOOP_LEN / 2 + SCOOP_WALL
    th = SCOOP_PITCH
    unstuck = S_rest.copy()
    unstuck[2, 3] = max(S_rest[2, 3], c[2]) + 0.03
    start_xy = c[:2] + u[:2] * DRAG_START * R
    edge_room = bowl_wall_radius(R, c[2] - floor, DIP_EDGE) - wall_margin
    end_xy = c[:2] + u[:2] * (lip * np.cos(th) - edge_room)
    dip_c = _centre_for_edge(start_xy, u, th, floor + DIP_EDGE)
    above = pitched_frame(dip_c + [0, 0, c[2] + 0.02 - floor], u, th)
    dip = pitched_frame(dip_c, u, th)
    dragged = pitched_frame(_centre_for_edge(end_xy, u, th, floor + DIP_EDGE), u, th)
    edge = dragged[:3, 3] - dragged[:3, 0] * lip
    rolled = []
    for k in range(1, ROLL_STEPS + 1):
        s = k / ROLL_STEPS
        pitch = th + (ROLL_BACK - th) * s
        T = pitched_frame(np.zeros(3), u, pitch)
        z = DIP_EDGE + ROLL_RISE * s        # the edge rises straight up, off the far wall:
        #                                     following the wall pushed food over the rim
        out = bowl_wall_radius(R, c[2] - floor, z) - wall_margin
        e = np.array([c[0], c[1], floor + z]) - np.array([u[0], u[1], 0.0]) * min(
            out, float(np.linalg.norm((edge - c)[:2])))
        T[:3, 3] = e + T[:3, 0] * lip
        rolled.append(T)
    lifted = level_frame(np.array([c[0], c[1], c[2] + LIFT_HEIGHT]), u)
    drag = (spoon_poses(unstuck, above) + spoon_poses(above, dip) + spoon_poses(dip, dragged))
    prev = dragged
    for T in rolled:
        drag += spoon_poses(prev, T)
        prev = T
    drag += spoon_poses(prev, lifted)
    drag = [clear_handle(T, c, R, floor) for T in drag]
    return [spoon_poses(S_rest, unstuck), drag], lifted


def bowl_floor(motion: MotionService, bowl: Any) -> float:
    """The bowl's inside floor height: BOWL_BOTTOM over the perceived table, else (no table
    in the scene yet) 5 cm under the rim."""
    table_z = motion.notes.get("table_z")
    if table_z is None:
        return float(bowl.centre[2]) - 0.05
    return float(table_z) + BOWL_BOTTOM


def scoop_path(motion: MotionService, q0: np.ndarray, held: HeldObject,
               bowl: Any, yaw: float = 0.0) -> np.ndarray:
    S_rest = held.frame_at(motion.kin.fk(q0))
    margin = WALL_MARGIN_LOCATED if held.located else WALL_MARGIN
    (unstick, scoop), _ = scoop_spoon_frames(S_rest, bowl, bowl_floor(motion, bowl), yaw,
                                             margin)
    first = motion.cartesian_path(q0, [tcp_for(S, held) for S in unstick], kind="scoop",
                                  allowed=IN_BOWL)
    rest = motion.cartesian_path(first[-1], [tcp_for(S, held) for S in scoop], kind="scoop",
                                 allowed=CLEAR)
    return np.vstack([first, rest[1:]])


def feed_goal(mouth: Any, standoff: float, yaw: float = 0.0) -> np.ndarray:
    """The level spoon frame ``standoff`` in front of the lips, pointing at the mouth; ``yaw``
    (rad) turns the handle about the scoop's centre (the scoop still in front of the mouth)."""
    f = unit(np.array([mouth.face_dir[0], mouth.face_dir[1], 0.0]))
    x = rotation_about(np.array([0.0, 0.0, 1.0]), yaw) @ f
    return level_frame(np.asarray(mouth.position, float) + f * standoff, x)


def feed_standoff(held: HeldObject) -> float:
    """How far in front of the lips the scoop's centre stops: nearer once the spoon's place in
    the hand has been measured, since its error then no longer has to fit in the gap."""
    return MOUTH_STANDOFF_LOCATED if held.located else MOUTH_STANDOFF


def feed_reachable(motion: MotionService, held: HeldObject, mouth: Any,
                   q_seed: np.ndarray) -> bool:
    """Look-ahead for a grasp: some feeding yaw has collision-free IK at the mouth."""
    for yaw in FEED_YAWS_DEG:
        T = tcp_for(feed_goal(mouth, feed_standoff(held) + APPROACH, np.radians(yaw)), held)
        seeds = motion.ik_seeds(T, q_seed, np.random.default_rng(0))
        if motion.solve_ik(T, seeds) is not None:
            return True
    return False


def _start_q(ctx: Any, value: Any) -> np.ndarray:
    return start_config(value, ctx.backend.robot.joint_state()[0])


# ---------------------------------------------------------------------------------- grasp
def spoon_grasp(ctx: Any, spoon: Any, bowl: Any | None = None) -> SkillResult:
    """isGraspPossible for a spoon: a reachable grasp on the handle from which the scoop is
    feasible (look-ahead), with the spoon-in-hand estimate."""
    motion = motion_service(ctx.backend)
    q_now, _ = ctx.backend.robot.joint_state()
    S = spoon_frame_from_handle(spoon.end, spoon.axis)
    bowl = bowl if bowl is not None else motion.notes.get("bowl")
    cands = spoon_grasp_candidates(spoon)
    options = grasp_postures(motion, cands, q_now, ctx.rng, PRE_GRASP, max_solutions=2)
    why = "no reachable posture"
    for rank, (_, T, T_pre, q, q_pre, a) in enumerate(options, start=1):
        held = HeldObject("spoon", np.linalg.inv(T) @ S)
        mouth = motion.notes.get("mouth")
        if mouth is not None and not feed_reachable(motion, held, mouth, q):
            why = "the spoon could not be brought to the mouth level from this grasp"
            continue
        if bowl is not None:
            attach_spoon(motion, held)
            try:
                scoop_path(motion, q, held, bowl)
            except MotionError as err:
                why = str(err)
                continue
            finally:
                motion.scene.detach("spoon")
        grasp = Grasp("spoon", ArmPose(T_pre, q_pre), ArmPose(T, q), a,
                      width=2 * float(spoon.radius))
        grasp.held = held   # type: ignore[attr-defined]
        return SkillResult.success(f"spoon grasp posture {rank} of {len(options)} "
                                   f"({len(cands)} grasp poses)", grasp=grasp)
    return SkillResult.failure(
        f"no grasp on the spoon's handle at {np.round(spoon.point, 3).tolist()} lets the arm "
        f"scoop: {len(options)} reachable postures of {len(cands)} grasp poses (last: {why})")


class HoldObject(Skill):
    name = "holdObject"
    description = "After a verified grasp: the object in the hand, attached to the planning scene."
    params = (Param("held", "HeldObject", "out", "the spoon and its pose in the hand"),
              Param("grasp", "Grasp", "in", "the grasp that was executed"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        held = getattr(inputs["grasp"], "held", None)
        if held is None:
            return SkillResult.failure("this grasp carries no object model (not a spoon grasp)")
        motion = motion_service(self.ctx.backend)
        attach_spoon(motion, held)
        motion.notes["held"] = held
        return SkillResult.success("spoon attached to the planning scene", held=held)


class ReleaseObject(Skill):
    name = "releaseObject"
    description = "The hand is empty again: the held object leaves the planning scene."
    params = ()

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx.backend)
        motion.scene.detach("spoon")
        motion.notes.pop("held", None)
        return SkillResult.success("spoon detached from the planning scene")


# ---------------------------------------------------------------------------------- checks
class _FeedingSkill(Skill):
    def motion(self) -> MotionService:
        return motion_service(self.ctx.backend)


class IsScoopPossible(_FeedingSkill):
    name = "isScoopPossible"
    description = "Plan the scoop: dip into the food, roll level, lift above the rim."
    params = (Param("traj", "Trajectory", "out", "the scooping trajectory"),
              Param("end", "Pose", "out", "the arm pose with the spoon lifted, level"),
              Param("start", "Any", "in", "the pose the spoon rests in the bowl at"),
              Param("held", "HeldObject", "in", "the spoon in the hand"),
              Param("bowl", "BowlEstimate", "in", "the perceived bowl"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = self.motion()
        q0 = _start_q(self.ctx, inputs["start"])
        held, bowl = inputs["held"], inputs["bowl"]
        done = int(motion.notes.get("scoops", 0))
        recent = list(motion.notes.get("scoop_yaws", []))[-2:]
        food = self._food_points(motion, held, bowl)
        x = held.frame_at(motion.kin.fk(q0))[:3, 0]
        order, scores = scoop_order(food, bowl, unit(np.array([x[0], x[1], 0.0])), done, recent)
        why = ""
        for yaw in order:
            try:
                path = scoop_path(motion, q0, held, bowl, np.radians(yaw))
                break
            except MotionError as err:
                why = str(err)
        else:
            return SkillResult.failure(f"no scoop direction works ({len(order)} tried; "
                                       f"last: {why})")
        motion.notes["scoops"] = done + 1
        motion.notes["scoop_yaws"] = [*motion.notes.get("scoop_yaws", []), yaw]
        traj = motion.timed(path, kind="scoop", allowed=IN_BOWL, speed=0.10)
        end = ArmPose(motion.kin.fk(path[-1]), path[-1])
        seen = (f", food seen along it {scores[yaw]:.0f} (best {max(scores.values()):.0f})"
                if scores else ", no food seen: the next direction in turn")
        res = SkillResult.success(f"scoop {done + 1}, {yaw:+.0f} deg from the rest direction"
                                  f"{seen}, {traj.duration:.1f} s", traj=traj, end=end)
        res.info = {"yaw_deg": yaw, "food_points": int(len(food)),
                    "scores": {f"{k:+.0f}": round(v, 1) for k, v in scores.items()}}
        return res

    def _food_points(self, motion: MotionService, held: HeldObject, bowl: Any) -> np.ndarray:
        """The food the camera sees in the bowl now (skills/perception/food.py)."""
        backend = self.ctx.backend
        c = np.asarray(bowl.centre, float)
        floor = bowl_floor(motion, bowl)
        frame = backend.camera.capture(backend.time)
        R = float(bowl.radius)
        return food_in_bowl(frame, c, R, floor,
                            lambda h: bowl_wall_radius(R, c[2] - floor, h),
                            held.frame_at(backend.robot.tcp_pose()))


def scoop_order(food: np.ndarray, bowl: Any, u_rest: np.ndarray, done: int,
                recent: list[float]) -> tuple[list[float], dict[float, float]]:
    """The scoop directions (SCOOP_YAWS_DEG) to try, most food first.

    A direction's score is the food seen where its drag collects: points in a lane as wide as
    the scoop from the bowl's centre to the far wall (the drag pushes food there and the roll
    lifts it), each weighted by its height above the lowest food point (a deeper layer gives
    more to scoop).  The last
    two directions count half (the food there was just disturbed or scooped).  Directions
    within SCOOP_NEAR_BEST of the best keep the fixed turn-by-turn order from the scoop count
    (a full bowl scores alike everywhere, and the first scoop from the rest, straight along the
    spoon, starts under the food where the camera cannot see); the others follow, most food
    first.  With no food seen, the fixed order."""
    k = done % len(SCOOP_YAWS_DEG)
    fixed = list(SCOOP_YAWS_DEG[k:] + SCOOP_YAWS_DEG[:k])
    if len(food) < 20:
        return fixed, {}
    c = np.asarray(bowl.centre, float)
    R = float(bowl.radius)
    rel = food[:, :2] - c[:2]
    weight = food[:, 2] - food[:, 2].min() + 0.003
    scores: dict[float, float] = {}
    for yaw in SCOOP_YAWS_DEG:
        u = (rotation_about(np.array([0.0, 0.0, 1.0]), np.radians(yaw)) @ u_rest)[:2]
        along = -(rel @ u)                     # the drag runs from +u (dip) toward -u
        across = np.abs(rel @ np.array([-u[1], u[0]]))
        lane = (along > 0.0) & (along < R) & (across < SCOOP_W / 2)
        score = float(weight[lane].sum()) * 1000.0
        scores[yaw] = score * (0.5 if yaw in recent else 1.0)
    best = max(scores.values())
    near_best = [y for y in fixed if scores[y] >= SCOOP_NEAR_BEST * best]
    rest = sorted((y for y in fixed if y not in near_best), key=lambda y: -scores[y])
    return near_best + rest, scores


def _check_level(motion: MotionService, traj: Trajectory, held: HeldObject,
                 tol_deg: float) -> float:
    axis = held.T_tcp_obj[:3, 2]
    worst = 0.0
    for q in traj.q[::3]:
        z = motion.kin.fk(q)[:3, :3] @ axis
        worst = max(worst, float(np.degrees(np.arccos(np.clip(z[2], -1.0, 1.0)))))
    if worst > tol_deg:
        raise MotionError(f"the spoon would tilt {worst:.1f} deg > {tol_deg:.1f}")
    return worst


def _servo(motion: MotionService, q0: np.ndarray, T_goal: np.ndarray, allowed: frozenset[str],
           kind: str) -> Trajectory:
    """Slow, jerk-limited (ruckig) straight-ish move; collision checked with the held spoon."""
    path = motion.cartesian_path(q0, line_poses(motion.kin.fk(q0), T_goal, 0.01), kind=kind,
                                 allowed=allowed)
    kin = motion.kin
    traj = servo_move(q0, path[-1], kin.vel_limits * APPROACH_SPEED, kin.acc_limits * 0.1,
                      kin.jerk_limits * 0.05, dt=motion.dt, kind=kind, allowed=allowed)
    for k in range(0, len(traj.q), 6):
        hits = motion.scene.collisions(traj.q[k], allowed)
        if hits:
            raise MotionError(f"{kind}: collision at t={traj.t[k]:.2f} s: {hits[0]}")
    traj.end_pose = kin.fk(path[-1])
    return traj


class IsFeedPossible(_FeedingSkill):
    name = "isFeedPossible"
    description = ("Plan feeding: a level transport (OMPL + optimiser, hard tilt tolerance) to "
                   "in front of the mouth, then a slow jerk-limited approach.")
    params = (Param("traj", "Trajectory", "out", "transport + approach"),
              Param("end", "Pose", "out", "the arm pose with the spoon at the mouth"),
              Param("start", "Any", "in", "the arm pose with the spoon lifted above the bowl"),
              Param("held", "HeldObject", "in", "the spoon in the hand"),
              Param("mouth", "MouthEstimate", "in", "the perceived mouth"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion, held, mouth = self.motion(), inputs["held"], inputs["mouth"]
        q0 = _start_q(self.ctx, inputs["start"])
        level = Constraints("level", float(np.radians(LEVEL_TOL_DEG)),
                            tool_axis=held.T_tcp_obj[:3, 2], free_yaw=False)
        why = ""
        standoff = feed_standoff(held)
        for yaw in FEED_YAWS_DEG:   # the handle straight out from the face first
            T_pre = tcp_for(feed_goal(mouth, standoff + APPROACH, np.radians(yaw)), held)
            T_at = tcp_for(feed_goal(mouth, standoff, np.radians(yaw)), held)
            try:
                transport, _ = motion.plan_constrained(q0, T_pre, level)
                approach = _servo(motion, transport.q[-1], T_at, AT_MOUTH, "approach")
                traj = concatenate(transport, approach)
                worst = _check_level(motion, traj, held, LEVEL_TOL_DEG)
            except MotionError as err:
                why = f"yaw {yaw:+.0f} deg: {err}"
                continue
            end = ArmPose(T_at, traj.q[-1])
            return SkillResult.success(
                f"transport {transport.duration:.1f} s + approach {approach.duration:.1f} s, "
                f"handle {yaw:+.0f} deg off the face direction, spoon tilt <= {worst:.1f} deg",
                traj=traj, end=end)
        return SkillResult.failure(f"no level way to the mouth ({len(FEED_YAWS_DEG)} handle "
                                   f"directions; last: {why})")


def descent_goal(S_rest: np.ndarray, bowl: Any, floor: float) -> np.ndarray:
    """Where the spoon waits in the bowl between scoops: level, its handle the rest's way, the
    scoop over where it rested with its floor DESCENT_LEVEL above the rim (pushed up until the
    handle clears the rim prior).  Level, so food left on the spoon after a bite does not slide
    off while it goes down; above the food, so the compliant arm is not pushed off the pose the
    next scoop starts from.  It depends on the rest's position and heading only, so a wait pose
    maps to itself."""
    c = np.asarray(bowl.centre, float)
    x = S_rest[:3, 0]
    centre = np.array([S_rest[0, 3], S_rest[1, 3], c[2] + DESCENT_LEVEL])
    T = level_frame(centre, unit(np.array([x[0], x[1], 0.0])))
    return clear_handle(T, c, float(bowl.radius), floor)


def descend_into_bowl(motion: MotionService, q_above: np.ndarray,
                      q_rest: np.ndarray) -> Trajectory:
    """A slow straight line, level, from above the bowl down to the wait pose over where the
    spoon rested (``descent_goal``); the bowl and the held spoon are the planning scene's."""
    held, bowl = motion.notes.get("held"), motion.notes.get("bowl")
    if held is None or bowl is None:
        raise MotionError("descend into the bowl: no spoon in the hand or no bowl in the scene")
    floor = bowl_floor(motion, bowl)
    S_above = held.frame_at(motion.kin.fk(q_above))
    S_goal = descent_goal(held.frame_at(motion.kin.fk(q_rest)), bowl, floor)
    poses = [tcp_for(S, held) for S in spoon_poses(S_above, S_goal)]
    return motion.cartesian(q_above, poses, kind="descend", allowed=IN_BOWL, speed=0.10)


def level_return(motion: MotionService, q0: np.ndarray,
                 q_above: np.ndarray) -> tuple[Trajectory, str]:
    """From the mouth back above the bowl, level like the way there: the user rarely takes
    every piece, and what is left on the spoon must not be tipped onto the user or the table.
    When no level way is found, the unconstrained one (said so in the result)."""
    held = motion.notes.get("held")
    if held is not None:
        level = Constraints("level", float(np.radians(LEVEL_TOL_DEG)),
                            tool_axis=held.T_tcp_obj[:3, 2], free_yaw=True)
        try:
            traj, _ = motion.plan_constrained(q0, motion.kin.fk(q_above), level)
            _check_level(motion, traj, held, LEVEL_TOL_DEG)
            return traj, "level return"
        except MotionError as err:
            free, _ = motion.plan_free(q0, q_above)
            return free, f"no level return ({err}): unconstrained"
    free, _ = motion.plan_free(q0, q_above)
    return free, "unconstrained return"


def _first_retreat(motion: MotionService, q0: np.ndarray) -> Trajectory:
    """Out of the mouth level and slowly: the full APPROACH back, else shorter (the arm's own
    links may be in the way of the longest)."""
    err: MotionError | None = None
    for share in (1.0, 0.7, 0.5):
        try:
            return _retreat_level(motion, q0, APPROACH * share)
        except MotionError as exc:
            err = exc
    assert err is not None
    raise err


class IsTraceBackPossible(_FeedingSkill):
    name = "isTraceBackPossible"
    description = "Plan the way back: out of the mouth slowly, above the bowl, into the food."
    params = (Param("traj", "Trajectory", "out", "retreat + transport + descent"),
              Param("end", "Pose", "out", "the arm pose with the spoon back in the bowl"),
              Param("start", "Any", "in", "the arm pose at the mouth"),
              Param("above", "Any", "in", "the arm pose above the bowl (end of the scoop)"),
              Param("goal", "Any", "in", "the pose the spoon rests in the bowl at"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = self.motion()
        q0 = _start_q(self.ctx, inputs["start"])
        try:
            back = _first_retreat(motion, q0)
            transport, how = level_return(motion, back.q[-1], config_of(inputs["above"]))
            descent = descend_into_bowl(motion, transport.q[-1], config_of(inputs["goal"]))
        except MotionError as err:
            return SkillResult.failure(str(err))
        traj = concatenate(concatenate(back, transport), descent)
        out = ArmPose(motion.kin.fk(traj.q[-1]), traj.q[-1])
        return SkillResult.success(f"trace back {traj.duration:.1f} s ({how})", traj=traj,
                                   end=out)


class IsDescentPossible(_FeedingSkill):
    name = "isDescentPossible"
    description = "Lower the spoon straight back into the bowl, level, over where it rested."
    params = (Param("traj", "Trajectory", "out", "the descent"),
              Param("end", "Pose", "out", "the arm pose with the spoon waiting in the bowl"),
              Param("start", "Any", "in", "the arm pose above the bowl"),
              Param("goal", "Any", "in", "the pose the spoon rests in the bowl at"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = self.motion()
        q0 = _start_q(self.ctx, inputs["start"])
        try:
            traj = descend_into_bowl(motion, q0, config_of(inputs["goal"]))
        except MotionError as err:
            return SkillResult.failure(str(err))
        end = ArmPose(motion.kin.fk(traj.q[-1]), traj.q[-1])
        return SkillResult.success(f"descent {traj.duration:.1f} s", traj=traj, end=end)


def _retreat_level(motion: MotionService, q0: np.ndarray, distance: float) -> Trajectory:
    """Back the spoon out, level, slowly: straight away from the face the way the approach
    came in (the perceived face direction), else along the spoon's own axis.  With the handle
    turned at the mouth (FEED_YAWS_DEG) the axis is not the way in, and backing along it ran
    the elbow into the robot's own links (seed 209)."""
    T0 = motion.kin.fk(q0)
    mouth = motion.notes.get("mouth")
    if mouth is not None:
        x = np.asarray(mouth.face_dir, float)
    else:
        tip = motion.scene.attached.get("spoon:tip")
        x = T0[:3, :3] @ tip[1][:3, 0] if tip is not None else -T0[:3, 2]
    x = unit(np.array([x[0], x[1], 0.0]))
    goal = T0.copy()
    goal[:3, 3] += x * distance + np.array([0, 0, 0.01])
    return _servo(motion, q0, goal, AT_MOUTH | IN_BOWL, "retreat")


class IsLevelRetreatPossible(_FeedingSkill):
    name = "isLevelRetreatPossible"
    description = "Back the held spoon away along its axis, level and slow (after a stop)."
    params = (Param("traj", "Trajectory", "out", "the retreat"),
              Param("start", "Any", "in", "the arm pose now"),
              Param("distance", "float", "in", "metres"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        try:
            traj = _retreat_level(self.motion(), _start_q(self.ctx, inputs["start"]),
                                  float(inputs["distance"]))
        except MotionError as err:
            return SkillResult.failure(str(err))
        return SkillResult.success(f"level retreat {traj.duration:.1f} s", traj=traj)


# ---------------------------------------------------------------------------------- scene
def _table_height(backend: Any, bowl_centre: np.ndarray) -> float | None:
    """Height of the horizontal plane the bowl stands on, from a depth frame (RANSAC)."""
    frame = backend.camera.capture(backend.time)
    pts = pixel_points(frame, strided_pixels(frame, 4))
    best = None
    for c, n, _k in ransac_planes(pts, 0.0, 0.008, n_planes=3, min_inliers=300, seed=0):
        if abs(n[2]) < 0.99 or c[2] > bowl_centre[2]:
            continue
        if best is None or c[2] > best:
            best = float(c[2])
    return best


def torso_zone(mouth: Any) -> tuple[Pose, np.ndarray]:
    """The user's body below the head as a clearance box (pose, half extents): a prior on a
    seated adult's torso (TORSO_HALF, behind the head's centre by TORSO_BACK, its top
    TORSO_DROP below the chin), grown by USER_CLEARANCE, yawed with the face."""
    head = np.asarray(mouth.head_centre, float)
    f = unit(np.array([mouth.face_dir[0], mouth.face_dir[1], 0.0]))
    top = head[2] - float(mouth.head_radius) - TORSO_DROP
    half = np.array([TORSO_HALF[0], TORSO_HALF[1], top / 2]) + USER_CLEARANCE
    half[2] = top / 2 + USER_CLEARANCE / 2
    centre = head - f * TORSO_BACK
    centre[2] = half[2]
    T = level_frame(centre, f)
    return Pose.from_matrix(T), half


def add_bowl_prior(scene: Any, rim_centre: np.ndarray, R: float, table_z: float,
                   n_walls: int = 16) -> None:
    """The bowl as the planner sees it: hollow, so the spoon's tray may go inside while its
    neck and handle must clear the rim.  Floor and wall follow the bowl prior
    (``bowl_wall_radius``), the wall as tilted boxes inside the real (bulging) wall."""
    floor = table_z + BOWL_BOTTOM
    depth = rim_centre[2] - floor
    r0 = bowl_wall_radius(R, depth, 0.0)
    scene.add_cylinder("bowl:floor", Pose(np.array([rim_centre[0], rim_centre[1],
                                                    (table_z + floor) / 2]),
                                          np.array([0, 0, 0, 1.0])), r0 + 0.004, BOWL_BOTTOM)
    slope = np.arctan2(depth, R - r0)
    length = float(np.hypot(depth, R - r0))
    half = np.array([length / 2, np.pi * R / n_walls * 1.1, BOWL_WALL / 2])
    for k in range(n_walls):
        a = 2 * np.pi * k / n_walls
        radial = np.array([np.cos(a), np.sin(a), 0.0])
        along = np.cos(slope) * radial + np.array([0.0, 0.0, np.sin(slope)])
        tangent = np.array([-np.sin(a), np.cos(a), 0.0])
        normal = np.cross(along, tangent)             # inward-up: the wall is outside it
        mid = rim_centre + radial * (r0 + R) / 2 + np.array([0, 0, (floor - rim_centre[2]) / 2])
        T = np.eye(4)
        T[:3, :3] = np.column_stack([along, tangent, normal])
        T[:3, 3] = mid - normal * BOWL_WALL / 2
        scene.add_box(f"bowl:wall{k}", Pose.from_matrix(T), half)


class UpdateFeedingScene(Skill):
    name = "updateFeedingScene"
    description = "Put the perceived table, bowl and user (with a clearance zone) in the scene."
    params = (Param("bowl", "BowlEstimate", "in", "the perceived bowl"),
              Param("mouth", "MouthEstimate", "in", "the perceived mouth and head"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        motion = motion_service(self.ctx.backend)
        bowl, mouth = inputs["bowl"], inputs["mouth"]
        scene = motion.scene
        c = np.asarray(bowl.centre, float)
        table_z = _table_height(self.ctx.backend, c)
        if table_z is None:
            return SkillResult.failure("no table plane under the bowl in the camera's view")
        top = np.array([c[0] + 0.10, c[1], table_z - 0.02])
        scene.add_box("table", Pose(top, np.array([0, 0, 0, 1.0])), np.array([0.28, 0.45, 0.02]))
        add_bowl_prior(scene, c, float(bowl.radius), table_z)
        head = np.asarray(mouth.head_centre, float)
        r = float(mouth.head_radius)
        scene.add_sphere("user_zone", head, r + USER_CLEARANCE)
        scene.add_box("user_zone:body", *torso_zone(mouth))
        motion.notes["bowl"] = bowl
        motion.notes["mouth"] = mouth
        motion.notes["table_z"] = table_z
        return SkillResult.success(f"table at z={table_z:.3f}, bowl r={bowl.radius:.3f}, user "
                                   f"zone r={r + USER_CLEARANCE:.2f} m")
