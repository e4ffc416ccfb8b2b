"""isScoopPossible: plan the scoop (dip, drag, roll, lift) from where the spoon rests in the
bowl, in the direction the camera sees the most food in.

Every scoop direction is a yaw about the bowl's centre from the rest direction (the handle's);
the directions so far this task are the world-model entry ``scoop_yaws`` (their count turns the
fixed order, the last two count half), written here and cleared with the world model.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np

from adl_exec.geometry import rotation_about, unit
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from adl_exec.worldmodel import Entry
from skills.feeding.bowl import (
    BowlPrior,
    HandleClearance,
    bowl_floor,
    bowl_wall_radius,
    clear_handle,
)
from skills.feeding.common import IN_BOWL, SCOOPING, motion, start_q
from skills.feeding.frames import level_frame, pitched_frame, spoon_poses, tcp_for
from skills.motion.service import MotionError, MotionService
from skills.motion.values import ArmPose, HeldObject
from skills.perception.food import capture, food_in_bowl, scoop_frame
from skills.spoon_model import SCOOP_LEN, SCOOP_PLATE, SCOOP_W, SCOOP_WALL


@dataclass(frozen=True)
class ScoopParams:
    """The scoop's shape and speed (isScoopPossible; the spoon grasp's look-ahead too)."""

    pitch_deg: float = 25.0          # tip down while dipping and dragging ...
    later_pitch_deg: float | None = 55.0  # ... and in the scoops after the task's first (None:
    #   the same); the first starts under the food poured over the spoon, the later ones must
    #   get under a thinning layer: a steep tray's low edge goes under the pieces, a shallow
    #   one's front lip meets them at their centres and pushes them to the wall
    #   (benchmarks/scoop_bench.py, seeds 0-3: 25 deg ~1 piece a later scoop, 55 deg ~5)
    dip_edge_m: float = 0.002        # the front edge above the bowl's floor while dragging:
    #   below the centres of 15 mm pieces, so they ride over the lip, not ahead of it
    drag_start_frac: float = 0.60    # of the rim radius: scoop centre on the handle's side
    wall_margin_m: float = 0.012     # the front edge stops this short of the (prior) wall ...
    wall_margin_located_m: float = 0.003  # ... or this once the spoon was located in the
    #   hand (refineHeldSpoon).  The late bites' food lies at the wall's foot: with the estimate
    #   corrected (9 mm) and 12 mm, seed 201's last bite lifted nothing in five scoops
    climb_m: float = 0.0             # the drag ends with the front edge climbing the (prior)
    #   wall by this much: a thinned bowl's food lies in the ring at the wall's foot (0.45-0.6
    #   of the rim radius), beyond the flat drag's end; 0 = stop at the floor's edge
    climb_steps: int = 4
    roll_back_deg: float = -6.0      # the roll ends tilted back: food rests on the back rim
    roll_rise_m: float = 0.03        # the front edge rises this much while rolling
    roll_steps: int = 8
    lift_m: float = 0.10             # above the rim, level, at the end of the scoop
    unstick_m: float = 0.03          # straight up from the rest, above the rim, first
    yaws_deg: tuple[float, ...] = (0.0, 28.0, -28.0, 14.0, -14.0, 40.0, -40.0)
    near_best_frac: float = 0.8      # directions seeing this share of the best one's food
    min_food_points: int = 20        # fewer food points seen: the fixed order
    speed_frac: float = 0.10         # of the joint velocity limits
    food_clear_m: float = 0.004      # food points: this far above the bowl's floor (prior)
    located_axial_m: float = 0.004   # the spoon's uncertainty along its axis in the hand once
    #   the camera located it there (refineHeldSpoon); before, ``clearance``'s
    bowl: BowlPrior = field(default_factory=BowlPrior)
    clearance: HandleClearance = field(   # the tray 2 mm over the floor: under the food
        default_factory=lambda: HandleClearance(tray_margin_m=0.002))


def _centre_for_edge(xy: np.ndarray, pitch: float, edge_z: float) -> np.ndarray:
    """Scoop centre such that the front edge of a spoon pitched ``pitch`` (tip down) is at
    height ``edge_z``; ``xy`` is the centre's horizontal position."""
    lip = SCOOP_LEN / 2 + SCOOP_WALL
    return np.array([xy[0], xy[1], edge_z + lip * np.sin(pitch) + SCOOP_PLATE * np.cos(pitch)])


def scoop_spoon_frames(S_rest: np.ndarray, bowl: Any, floor_z: float | None = None,
                       yaw: float = 0.0, wall_margin: float | None = None,
                       params: ScoopParams = ScoopParams(),
                       ) -> tuple[list[list[np.ndarray]], np.ndarray]:
    """The scoop (dip, drag, roll, lift) as spoon frames from where the spoon rests in the bowl.

    Unstick: straight up from the rest.  Dip: tip down (``pitch_deg``) on the handle's side of
    the centre, the front edge ``dip_edge_m`` above the bowl's floor -- inside the heap of food,
    not on the floor, so a few mm of error in the spoon-in-hand estimate cost no jam.  Drag: tip
    first across the bowl to short of the far wall; pieces ride over the low front lip.  Roll:
    about the front edge, to tilted back (food slides against the high back rim), the edge
    rising straight up (not along the wall: that shovels food over the rim) and the whole
    spoon as high as the handle needs to clear the rim.  Lift: level, straight up above the rim.
    ``yaw`` (rad) turns the drag about the bowl's centre from the rest direction, so repeated
    scoops take food from fresh parts of the bowl.  ``wall_margin`` (m, default the params'):
    the front edge stops this short of the prior wall.
    Returns the segments (the first, unstick, may touch the bowl with the whole spoon; the rest
    touch nothing of the planning scene's hollow bowl) and the lifted (end) frame.
    """
    P = params
    margin = P.wall_margin_m if wall_margin is None else wall_margin
    c = np.asarray(bowl.centre, float)
    R = float(bowl.radius)
    x = S_rest[:3, 0]
    u = rotation_about(np.array([0.0, 0.0, 1.0]), yaw) @ unit(np.array([x[0], x[1], 0.0]))
    floor = floor_z if floor_z is not None else c[2] - P.bowl.unseen_floor_depth_m
    depth = c[2] - floor
    lip = SCOOP_LEN / 2 + SCOOP_WALL
    th = float(np.radians(P.pitch_deg))
    back = float(np.radians(P.roll_back_deg))
    unstuck = S_rest.copy()
    unstuck[2, 3] = max(S_rest[2, 3], c[2]) + P.unstick_m
    start_xy = c[:2] + u[:2] * P.drag_start_frac * R
    edge_room = bowl_wall_radius(R, depth, P.dip_edge_m, P.bowl) - margin
    end_xy = c[:2] + u[:2] * (lip * np.cos(th) - edge_room)
    dip_c = _centre_for_edge(start_xy, th, floor + P.dip_edge_m)
    above = pitched_frame(dip_c + [0, 0, c[2] + 0.02 - floor], u, th)
    dip = pitched_frame(dip_c, u, th)
    dragged = pitched_frame(_centre_for_edge(end_xy, th, floor + P.dip_edge_m), u, th)
    climbed = []
    for k in range(1, P.climb_steps + 1 if P.climb_m > 0 else 1):
        z = P.dip_edge_m + P.climb_m * k / P.climb_steps
        r = bowl_wall_radius(R, depth, z, P.bowl) - margin     # the edge's radius
        xy = c[:2] + u[:2] * (lip * np.cos(th) - r)
        climbed.append(pitched_frame(_centre_for_edge(xy, th, floor + z), u, th))
    edge_lift = P.climb_m if climbed else 0.0
    if climbed:
        dragged_floor, dragged = dragged, climbed[-1]
    edge = dragged[:3, 3] - dragged[:3, 0] * lip
    rolled = []
    for k in range(1, P.roll_steps + 1):
        s = k / P.roll_steps
        T = pitched_frame(np.zeros(3), u, th + (back - th) * s)
        z = P.dip_edge_m + edge_lift + P.roll_rise_m * s   # the edge rises straight up,
        #   off the far wall: following the wall to the rim pushed food over it
        out = bowl_wall_radius(R, depth, z, P.bowl) - margin
        e = np.array([c[0], c[1], floor + z]) - np.array([u[0], u[1], 0.0]) * min(
            out, float(np.linalg.norm((edge - c)[:2])))
        T[:3, 3] = e + T[:3, 0] * lip
        rolled.append(T)
    lifted = level_frame(np.array([c[0], c[1], c[2] + P.lift_m]), u)
    drag = spoon_poses(unstuck, above) + spoon_poses(above, dip)
    prev = dip
    for T in ([dragged_floor] if climbed else []) + climbed or [dragged]:
        drag += spoon_poses(prev, T)
        prev = T
    for T in rolled:
        drag += spoon_poses(prev, T)
        prev = T
    drag += spoon_poses(prev, lifted)
    drag = [clear_handle(T, c, R, floor, P.bowl, P.clearance) for T in drag]
    return [spoon_poses(S_rest, unstuck), drag], lifted


def for_scoop(params: ScoopParams, done: int) -> ScoopParams:
    """The params for the scoop after ``done`` scoops this task (``later_pitch_deg``)."""
    if done < 1 or params.later_pitch_deg is None:
        return params
    return replace(params, pitch_deg=params.later_pitch_deg)


def for_located(params: ScoopParams, located: bool) -> tuple[float, ScoopParams]:
    """The wall margin (m) and the params for a spoon located in the hand or not: once
    located, the front edge goes nearer the wall and the tray nearer the bowl."""
    if not located:
        return params.wall_margin_m, params
    clearance = replace(params.clearance, axial_uncertainty_m=params.located_axial_m)
    return params.wall_margin_located_m, replace(params, clearance=clearance)


def scoop_path(motion: MotionService, q0: np.ndarray, held: HeldObject, bowl: Any,
               table_z: float | None, yaw: float = 0.0,
               params: ScoopParams = ScoopParams()) -> np.ndarray:
    """The scoop's joint path from ``q0`` (the spoon resting in the bowl); MotionError when
    the arm cannot follow it."""
    S_rest = held.frame_at(motion.kin.fk(q0))
    margin, params = for_located(params, held.located)
    floor = bowl_floor(table_z, bowl, params.bowl)
    (unstick, scoop), _ = scoop_spoon_frames(S_rest, bowl, floor, yaw, margin, params)
    first = motion.cartesian_path(q0, [tcp_for(S, held) for S in unstick], kind="scoop",
                                  allowed=IN_BOWL)
    rest = motion.cartesian_path(first[-1], [tcp_for(S, held) for S in scoop], kind="scoop",
                                 allowed=SCOOPING)
    return np.vstack([first, rest[1:]])


def scoop_order(food: np.ndarray, bowl: Any, u_rest: np.ndarray, done: int,
                recent: list[float], params: ScoopParams = ScoopParams(),
                ) -> tuple[list[float], dict[float, float]]:
    """The scoop directions (``yaws_deg``) to try, most food first.

    A direction's score is the food seen where its drag collects: points in a lane as wide as
    the scoop from the bowl's centre to the far wall (the drag pushes food there and the roll
    lifts it), each weighted by its height above the lowest food point (a deeper layer gives
    more to scoop).  The ``recent`` directions count half (the food there was just disturbed
    or scooped).  Directions within ``near_best_frac`` of the best keep the fixed turn-by-turn
    order from the scoop count ``done`` (a full bowl scores alike everywhere, and the first
    scoop from the rest, straight along the spoon, starts under the food where the camera
    cannot see); the others follow, most food first.  With no food seen, the fixed order."""
    yaws = tuple(params.yaws_deg)
    k = done % len(yaws)
    fixed = list(yaws[k:] + yaws[:k])
    if len(food) < params.min_food_points:
        return fixed, {}
    c = np.asarray(bowl.centre, float)
    R = float(bowl.radius)
    rel = food[:, :2] - c[:2]
    weight = food[:, 2] - food[:, 2].min() + 0.003
    scores: dict[float, float] = {}
    for yaw in yaws:
        u = (rotation_about(np.array([0.0, 0.0, 1.0]), np.radians(yaw)) @ u_rest)[:2]
        along = -(rel @ u)                     # the drag runs from +u (dip) toward -u
        across = np.abs(rel @ np.array([-u[1], u[0]]))
        lane = (along > 0.0) & (along < R) & (across < SCOOP_W / 2)
        score = float(weight[lane].sum()) * 1000.0
        scores[yaw] = score * (0.5 if yaw in recent else 1.0)
    best = max(scores.values())
    near_best = [y for y in fixed if scores[y] >= params.near_best_frac * best]
    rest = sorted((y for y in fixed if y not in near_best), key=lambda y: -scores[y])
    return near_best + rest, scores


class IsScoopPossible(Skill):
    name = "isScoopPossible"
    tuning: ClassVar[type] = ScoopParams
    description = "Plan the scoop: dip into the food, roll level, lift above the rim."
    params = (Param("traj", "Trajectory", "out", "the scooping trajectory"),
              Param("end", "Pose", "out", "the arm pose with the spoon lifted, level"),
              Param("start", "Any", "in", "the pose the spoon rests in the bowl at"),
              Param("held", "HeldObject", "in", "the spoon in the hand"),
              Param("bowl", "BowlEstimate", "in", "the perceived bowl"))
    reads: ClassVar[tuple[str, ...]] = ("table_z",)
    writes: ClassVar[tuple[Entry, ...]] = (
        Entry("scoop_yaws", "Any", "the directions of the scoops planned so far this task, deg "
              "from the rest direction (a list; its length is the scoop count)"),)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        P = params_for(ScoopParams, self.ctx, self.name)
        mo = motion(self.ctx)
        q0 = start_q(self.ctx, inputs["start"])
        held, bowl = inputs["held"], inputs["bowl"]
        table_z = self.world.get("table_z")
        history = list(self.world.get("scoop_yaws") or [])
        done = len(history)
        P = for_scoop(P, done)
        food = self._food_points(held, bowl, table_z, P)
        x = held.frame_at(mo.kin.fk(q0))[:3, 0]
        order, scores = scoop_order(food, bowl, unit(np.array([x[0], x[1], 0.0])), done,
                                    history[-2:], P)
        why = ""
        for yaw in order:
            try:
                path = scoop_path(mo, q0, held, bowl, table_z, np.radians(yaw), P)
                break
            except MotionError as err:
                why = str(err)
        else:
            return SkillResult.failure(f"no scoop direction works ({len(order)} tried; "
                                       f"last: {why})")
        self.world.set("scoop_yaws", [*history, yaw])
        traj = mo.timed(path, kind="scoop", allowed=IN_BOWL, speed=P.speed_frac)
        end = ArmPose(mo.kin.fk(path[-1]), path[-1])
        seen = (f", food seen along it {scores[yaw]:.0f} (best {max(scores.values()):.0f})"
                if scores else ", no food seen: the next direction in turn")
        res = SkillResult.success(f"scoop {done + 1}, {yaw:+.0f} deg from the rest direction"
                                  f"{seen}, {traj.duration:.1f} s", traj=traj, end=end)
        res.info = {"yaw_deg": yaw, "food_points": int(len(food)),
                    "scores": {f"{k:+.0f}": round(v, 1) for k, v in scores.items()}}
        return res

    def _food_points(self, held: HeldObject, bowl: Any, table_z: float | None,
                     P: ScoopParams) -> np.ndarray:
        """The food the camera sees in the bowl now (skills/perception/food.py)."""
        c = np.asarray(bowl.centre, float)
        floor = bowl_floor(table_z, bowl, P.bowl)
        frame = capture(self.ctx)
        R = float(bowl.radius)
        return food_in_bowl(frame, c, R, floor,
                            lambda h: bowl_wall_radius(R, c[2] - floor, h, P.bowl),
                            scoop_frame(self.ctx, held), clear_m=P.food_clear_m)
