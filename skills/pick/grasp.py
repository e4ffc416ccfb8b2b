"""isPickPossible: a side grasp of an upright cylinder at mid height -- or, for an open
container wider than the hand opens (a bowl), a pinch of its rim from above -- and the whole
pick planned before the arm moves: the free motion to the pre-grasp, the straight approach
and the lift off the support.  A grasp the arm cannot lift the object from is no grasp.

Side grasps: the hand approaches horizontally (or pitched down a little) toward the axis,
from the robot's side of the object and turned up to 60 deg either way about it; the
fingers close across the object (the finger axis horizontal).  The TCP sits on the axis.
Boxes: skills/pick/box_grasp.py (the fingers across the narrower side).
Rim grasps: the hand comes down onto the rim where it faces the robot (or up to 90 deg round
it either way), the fingers closing across the wall (the finger axis radial), the TCP on the
wall ``rim_depth_m`` below the rim's top.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from adl_exec.geometry import rotation_about, unit
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.grasp import reach_shortfall
from skills.motion.errors import StoppedAtPose, reached_m
from skills.motion.service import MotionError, grasp_postures, line_poses, motion_service
from skills.motion.skills import concatenate
from skills.motion.values import ArmPose, Grasp, start_config
from skills.perception.free_object_types import BoxEstimate, CylinderEstimate
from skills.pick.box_grasp import box_candidates
from skills.pick.scene import TOUCH_OBJECT, UPRIGHT
from skills.pick.side_grasp import grasp_z, level_grasps

UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class PickParams:
    """isPickPossible's tuning (``skill_params: {isPickPossible: {...}}``)."""

    pre_grasp_m: float = 0.10                        # m back along the approach
    grasp_height: float = 0.5                        # share of the object's height: at its
    #   centre of mass (a uniform object), where gravity does not turn it in the fingers
    min_grasp_z_m: float = 0.035                     # m above the support, at least
    turns_deg: tuple[float, ...] = (0.0, 12.0, -12.0, 25.0, -25.0, 50.0, -50.0)
    pitches_deg: tuple[float, ...] = (0.0, 15.0)     # approach pitched down
    lift_m: float = 0.12                             # m straight up after the grasp
    min_lift_m: float = 0.03                         # m: a lift cut short, at least
    withdraw_m: float = 0.0                          # m drawn straight back after the lift
    #   (a world whose objects stand in cabinets sets it)
    finger_margin_m: float = 0.008                   # the open hand this much wider
    max_postures: int = 12
    cramped_seeds: int = 16                          # random IK seeds per grasp pose when
    #   the usual 4 find no posture
    far_m: float = 0.03                              # the straight grasps this far beyond
    #   reach: the object is out of reach (no search over the other candidates)
    rim_turns_deg: tuple[float, ...] = (0.0, 30.0, -30.0, 60.0, -60.0, 90.0, -90.0)
    rim_depth_m: float = 0.012                       # the pads this far below the rim's top
    rim_tilts_deg: tuple[float, ...] = (0.0, 20.0)   # the approach tilted in over the rim,
    #                                                  toward the container's axis
    rim_wall_m: float = 0.006                        # prior: the wall the fingers close on
    box_grip_depth_m: float = 0.03                   # a box: the TCP this far in from the
    #   end face the hand comes to (the pads' middle; the palm ~5 cm behind it stays clear)


def pick_candidates(obj: CylinderEstimate, base: np.ndarray, p: PickParams,
                    height: float | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
    """(grasp pose 4x4, approach) candidates, the straightest from the robot first;
    ``height`` the grasp's share of the object's height (default ``p.grasp_height``)."""
    point = np.array([obj.base[0], obj.base[1], grasp_z(obj, p, height)])
    ahead = point - base
    ahead[2] = 0.0
    a0 = unit(ahead)
    out = []
    for turn in p.turns_deg:
        a_flat = rotation_about(UP, np.radians(turn)) @ a0
        out += level_grasps(point, a_flat, unit(np.cross(UP, a_flat)), p.pitches_deg)
    return out


def rim_candidates(obj: CylinderEstimate, base: np.ndarray, p: PickParams,
                   height: float | None = None, azimuth: float | None = None
                   ) -> list[tuple[np.ndarray, np.ndarray]]:
    """(grasp pose 4x4, approach) pinches of an open container's rim from above, where the
    rim faces the robot first -- or, given ``azimuth`` (rad, world: the direction from the
    axis to the pinch, e.g. a demonstration's), there first; the fingers close across the
    wall (along the radius).  ``height``: the pads' share of the object's height (default
    ``p.rim_depth_m`` below its top)."""
    if azimuth is None:
        d0 = unit((base - obj.base) * np.array([1.0, 1.0, 0.0]))
    else:
        d0 = np.array([np.cos(azimuth), np.sin(azimuth), 0.0])
    z = obj.base[2] + (obj.height - p.rim_depth_m if height is None else height * obj.height)
    out = []
    for turn in p.rim_turns_deg:
        d = rotation_about(UP, np.radians(turn)) @ d0            # from the axis to the rim
        point = np.array([obj.base[0], obj.base[1], z]) + d * obj.radius
        t = np.cross(UP, d)                                      # along the rim
        for tilt in p.rim_tilts_deg:     # the hand outside the rim, leaning in over it
            a = rotation_about(t, np.radians(tilt)) @ -UP
            for y in (d, -d):
                y_perp = unit(y - a * (a @ y))
                T = np.eye(4)
                T[:3, :3] = np.column_stack([np.cross(y_perp, a), y_perp, a])
                T[:3, 3] = point
                out.append((T, a))
    return out


def nearest_miss(motion: Any, candidates: list[tuple[np.ndarray, np.ndarray]],
                 q_now: np.ndarray, rng: np.random.Generator) -> float:
    """The IK's smallest position error (m) over the candidates and the usual seeds."""
    best = np.inf
    for T, _ in candidates:
        for k, seed in enumerate(motion.ik_seeds(T, q_now, rng)):
            best = min(best, float(motion.kin.ik(T, seed, fallback=k == 0).position_error))
    return best


def lift_poses(T: np.ndarray, lift_m: float) -> list[np.ndarray]:
    T1 = T.copy()
    T1[:3, 3] += UP * lift_m
    return line_poses(T, T1)


def withdraw_path(motion: Any, q: np.ndarray, approach: np.ndarray, distance: float
                  ) -> np.ndarray:
    """The joint path drawing the lifted hand ``distance`` m straight back along the
    approach's level direction (out of a cabinet, before the free motion: the planner then
    starts in the open)."""
    T = motion.kin.fk(q)
    back = T.copy()
    back[:3, 3] -= unit(np.asarray(approach, float) * np.array([1.0, 1.0, 0.0])) * distance
    return np.asarray(motion.cartesian_path(q, line_poses(T, back), kind="lift",
                                            allowed=TOUCH_OBJECT))[1:]


def lift_path(motion: Any, q: np.ndarray, T: np.ndarray, p: PickParams) -> np.ndarray:
    """The joint path lifting the grasped object ``p.lift_m`` straight up -- or as far as
    the arm gets, when that is ``p.min_lift_m`` or more (a mug in a cabinet: the wrist meets
    a limit first; the free motion carries it on).  Raises the full lift's error otherwise."""
    try:
        return motion.cartesian_path(q, lift_poses(T, p.lift_m), kind="lift",
                                     allowed=TOUCH_OBJECT)
    except StoppedAtPose as err:
        got = reached_m(err, p.lift_m)
        if got < p.min_lift_m:
            raise
        return motion.cartesian_path(q, lift_poses(T, got), kind="lift",
                                     allowed=TOUCH_OBJECT)


class IsPickPossible(Skill):
    name = "isPickPossible"
    description = ("Plan a side grasp of an upright object at mid height and the whole pick: "
                   "free motion to the pre-grasp, approach, lift.")
    params = (Param("grasp", "Grasp", "out", "the grasp, with joint solutions"),
              Param("traj", "Trajectory", "out", "from the start to the grasp"),
              Param("lift", "Trajectory", "out", "the lift off the support after closing"),
              Param("end", "Pose", "out", "the arm pose after the lift"),
              Param("obj", UPRIGHT, "in", "the object to pick"),
              Param("start", "Any", "in", "where the arm starts"))
    tuning: ClassVar[type] = PickParams

    def candidates(self, obj: CylinderEstimate | BoxEstimate, base: np.ndarray, p: PickParams,
                   inputs: dict[str, Any], rim: bool) -> list[tuple[np.ndarray, np.ndarray]]:
        """The (grasp pose, approach) candidates; ``inputs``' ``height`` (the grasp's share of
        the object's height) when a subclass takes one."""
        if isinstance(obj, BoxEstimate):
            return box_candidates(obj, base, p, inputs.get("height"))
        if rim:
            return rim_candidates(obj, base, p, inputs.get("height"))
        return pick_candidates(obj, base, p, inputs.get("height"))

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        p = params_for(PickParams, self.ctx, self.name)
        obj: CylinderEstimate | BoxEstimate = inputs["obj"]
        motion = motion_service(self.ctx)
        q_now, _ = self.ctx.arm.joint_state()
        q0 = start_config(inputs.get("start"), q_now)
        box = isinstance(obj, BoxEstimate)
        width = 2 * (obj.half[1] if isinstance(obj, BoxEstimate) else obj.radius)
        rim = obj.open_top and width + p.finger_margin_m > self.ctx.gripper.max_width
        if width + p.finger_margin_m > self.ctx.gripper.max_width and not rim:
            return SkillResult.failure(
                f"the object is {width * 100:.1f} cm across: the hand opens "
                f"{self.ctx.gripper.max_width * 100:.1f} cm (needs {p.finger_margin_m * 1000:.0f}"
                f" mm to spare)")
        base = np.asarray(self.ctx.model.T_world_base[:3, 3], float)
        candidates = self.candidates(obj, base, p, inputs, rim)
        if rim:
            width = p.rim_wall_m
        # the straightest grasps first: when even they are well beyond reach, so is the rest
        # (and the search over every candidate and IK seed would take long to say so)
        straight = len(p.rim_tilts_deg if rim else p.pitches_deg) * 2
        miss = nearest_miss(motion, candidates[:straight * (2 if box else 1)], q0,
                            self.ctx.rng)
        far = miss >= p.far_m
        options = [] if far else grasp_postures(motion, candidates, q0, self.ctx.rng,
                                                p.pre_grasp_m, allowed=TOUCH_OBJECT)
        if not options and not far:     # in reach but cramped (inside a cabinet): the few
            #   postures that fit are found by a wider random search
            options = grasp_postures(motion, candidates, q0, self.ctx.rng, p.pre_grasp_m,
                                     allowed=TOUCH_OBJECT, n_random=p.cramped_seeds)
        if not options:
            why = (f"the nearest grasp pose is {miss:.2f} m beyond reach" if far
                   else reach_shortfall(motion, candidates, q0, self.ctx.rng))
            info = {"out_of_reach_m": round(miss, 4)} if far else {}   # adl_exec/reach.py
            return SkillResult.failure(
                f"no grasp on the object at {np.round(obj.base, 3).tolist()} is reachable: "
                f"{why} ({len(candidates)} grasp poses)", reach_miss_m=round(miss, 3), **info)
        first = ""
        for rank, (_, T, T_pre, q, q_pre, approach) in enumerate(options[:p.max_postures], 1):
            try:
                up = lift_path(motion, q, T, p)
                if p.withdraw_m > 0:
                    up = np.vstack([up, withdraw_path(motion, up[-1], approach, p.withdraw_m)])
                back = motion.cartesian_path(q, line_poses(T, T_pre), kind="approach",
                                             allowed=TOUCH_OBJECT)
                free, _ = motion.plan_free(q0, back[-1])
            except MotionError as err:
                first = first or str(err)
                continue
            reach = concatenate(free, motion.timed(back[::-1], kind="approach",
                                                   allowed=TOUCH_OBJECT, end_pose=T))
            lift = motion.timed(up, kind="lift", allowed=TOUCH_OBJECT)
            grasp = Grasp("object", ArmPose(T_pre, q_pre), ArmPose(T, q), approach, width=width)
            res = SkillResult.success(
                f"grasp posture {rank} of {len(options)} ({len(candidates)} grasp poses), "
                f"{reach.duration:.1f} s to the grasp", grasp=grasp, traj=reach, lift=lift,
                end=ArmPose(motion.kin.fk(up[-1]), up[-1]))
            res.info = {"grasp": grasp.to_log(), "posture": rank}
            return res
        return SkillResult.failure(
            f"no grasp on the object at {np.round(obj.base, 3).tolist()} can be reached and "
            f"lifted: the cheapest {min(len(options), p.max_postures)} of {len(options)} "
            f"reachable postures failed; from the cheapest: {first}")
