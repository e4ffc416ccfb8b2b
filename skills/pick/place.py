"""isPlacePossible: put the held object upright on a perceived surface's spot -- all planned
before the arm moves: IK for the hand above the spot (the object as the hand holds it, turned
about its own vertical axis as needed), a collision-free motion there with the object in the
hand, the straight lowering until the object's base is just above the surface, and, with
the object left standing there, the hand's retreat along its approach axis.

The spot is the surface's centre (``SurfaceEstimate.centre``) shifted by ``offset`` m."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from adl_exec.geometry import rotation_about
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.motion.service import MotionError, line_poses, motion_service
from skills.motion.skills import retreat_pose
from skills.motion.values import ArmPose, start_config
from skills.pick.scene import (
    HELD_NAME,
    OBJECT,
    SET_DOWN,
    TOUCH_OBJECT,
    UPRIGHT,
    add_object,
    attach_object,
    object_frame,
)

UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class PlaceParams:
    """isPlacePossible's tuning (``skill_params: {isPlacePossible: {...}}``)."""

    above_m: float = 0.08            # the hand comes down from this far above
    release_gap_m: float = 0.001     # m: the base set down this far above the surface (let go
    #   higher, it drops and may lean on a finger)
    retreat_m: float = 0.10          # straight back along the approach after letting go
    turns_deg: tuple[float, ...] = (0.0, 20.0, -20.0, 40.0, -40.0, 60.0, -60.0, 80.0, -80.0)
    max_tries: int = 6               # turns that get as far as a free-motion plan
    carry_speed: float = 0.25        # share of the joint velocity limits with the object (the
    #   free-motion accelerations halved too): a side grasp on flat pads lets a cylinder pivot
    #   about the finger axis when the hand swings it (24 deg at the free-motion speed)


def place_tcp(T_tcp_obj: np.ndarray, spot: np.ndarray, turn: float,
              R_grasp: np.ndarray | None = None) -> np.ndarray:
    """The TCP pose that puts the object's base centre on ``spot``, turned by ``turn`` rad
    about the vertical from how it stood when grasped (``R_grasp``, its frame's axes then;
    default the world's: the object's frame is upright)."""
    T_obj = np.eye(4)
    T_obj[:3, :3] = rotation_about(UP, turn) @ (np.eye(3) if R_grasp is None else R_grasp)
    T_obj[:3, 3] = spot
    return T_obj @ np.linalg.inv(T_tcp_obj)


class IsPlacePossible(Skill):
    name = "isPlacePossible"
    description = ("Plan putting the held object upright on a surface: free motion to above "
                   "the spot, lowering, and the retreat after letting go.")
    params = (Param("traj", "Trajectory", "out", "from the start to above the spot"),
              Param("lower", "Trajectory", "out", "down until the object is on the surface"),
              Param("retreat", "Trajectory", "out", "the hand backing off the object"),
              Param("end", "Pose", "out", "the arm pose after the retreat"),
              Param("obj", UPRIGHT, "in", "the object in the hand"),
              Param("surface", "SurfaceEstimate", "in", "where to put it"),
              Param("start", "Any", "in", "where the arm starts"))
    reads = ("held_object",)
    tuning: ClassVar[type] = PlaceParams

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        p = params_for(PlaceParams, self.ctx, self.name)
        obj, surface = inputs["obj"], inputs["surface"]
        held = self.world.get("held_object")
        if held is None:
            return SkillResult.failure("no object is held (holdPicked has not run)")
        motion = motion_service(self.ctx)
        q_now, _ = self.ctx.arm.joint_state()
        q0 = start_config(inputs.get("start"), q_now)
        spot = np.asarray(surface.centre, float) + np.array([0.0, 0.0, p.release_gap_m])
        # prefer the turn that keeps the hand's bearing from the robot
        base = np.asarray(self.ctx.model.T_world_base[:3, 3], float)
        held_at = held.frame_at(motion.kin.fk(q0))[:3, 3]
        bearing = float(np.arctan2(*(spot - base)[1::-1]) - np.arctan2(*(held_at - base)[1::-1]))
        turns = sorted((np.radians(t) + bearing for t in p.turns_deg),
                       key=lambda t: abs(t - bearing))
        why: list[str] = []
        tries = 0
        R_grasp = object_frame(obj)[:3, :3]
        for turn in turns:
            T_place = place_tcp(held.T_tcp_obj, spot, turn, R_grasp)
            T_above = T_place.copy()
            T_above[:3, 3] += UP * p.above_m
            seeds = motion.ik_seeds(T_above, q0, self.ctx.rng)
            q_above = motion.solve_ik(T_above, seeds, allowed=TOUCH_OBJECT, margin=0.01)
            if q_above is None:
                why.append(f"{np.degrees(turn):.0f} deg: no collision-free posture above the "
                           f"spot")
                continue
            try:
                down = motion.cartesian_path(q_above, line_poses(T_above, T_place),
                                             kind="lower", allowed=SET_DOWN)
                back = self._retreat(motion, obj, held.T_tcp_obj, down[-1], p)
                tries += 1
                free, _ = motion.plan_free(q0, q_above, allowed=TOUCH_OBJECT)
            except MotionError as err:
                why.append(f"{np.degrees(turn):.0f} deg: {err}")
                if tries >= p.max_tries:
                    break
                continue
            carry = motion.timed(np.vstack([free.q[::5], free.q[-1:]]), kind="carry",
                                 allowed=TOUCH_OBJECT, speed=p.carry_speed)
            lower = motion.timed(down, kind="lower", allowed=SET_DOWN, end_pose=T_place)
            retreat = motion.timed(back, kind="retreat", allowed=TOUCH_OBJECT)
            res = SkillResult.success(
                f"place at {np.round(spot, 3).tolist()} turned {np.degrees(turn):.0f} deg: "
                f"{carry.duration:.1f} s there", traj=carry, lower=lower, retreat=retreat,
                end=ArmPose(motion.kin.fk(back[-1]), back[-1]))
            res.info = {"spot": np.round(spot, 4).tolist(), "turn_deg": round(
                float(np.degrees(turn)), 1)}
            return res
        return SkillResult.failure(
            f"the object cannot be put on the surface at {np.round(spot, 3).tolist()}: "
            + "; ".join(why[:3]) + (f" (and {len(why) - 3} more turns)" if len(why) > 3 else ""))

    @staticmethod
    def _retreat(motion: Any, obj: Any, T_tcp_obj: np.ndarray, q_place: np.ndarray,
                 p: PlaceParams) -> np.ndarray:
        """The retreat's joint path with the object left standing (the scene restored)."""
        T = motion.kin.fk(q_place)
        motion.scene.detach(HELD_NAME)
        add_object(motion, obj, T_world_obj=T @ T_tcp_obj)
        try:
            return motion.cartesian_path(q_place, line_poses(T, retreat_pose(T, p.retreat_m)),
                                         kind="retreat", allowed=TOUCH_OBJECT)
        finally:
            motion.scene.remove(OBJECT)
            attach_object(motion, obj, T_tcp_obj)
