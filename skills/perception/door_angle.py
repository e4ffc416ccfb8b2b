"""Where the door is now: its front-face plane from one depth frame, about the perceived hinge.

After the pull and after letting go the door may stand elsewhere than planned (it swings on
after release, a noisy first estimate, a slipped grasp).  This re-senses it from the depth
image only, given the door as first perceived (``detect_handle``'s plane, hinge and width):

1. the points around the hinge line, within the door's width of it and at door height;
2. a sweep of the door's angle about the hinge (-5 to 100 degrees, opening toward the robot):
   the angle whose panel rectangle holds the most points (the arm in front of the door and the
   handle stand off the face and do not count);
3. a least-squares plane through that angle's inliers (``refine_plane``, as for the closed
   door), whose normal gives the angle -- independent of small errors in the hinge point.

The result is the first estimate turned about the hinge by the sensed angle, with the handle
(at rest) turned along; the skill moves the planning scene's door slab and handle there.  The
first estimate is the one ``updatePlanningScene`` put in the scene.  No simulator truth is
read here.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from adl_exec.geometry import rotation_about, unit
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.perception.cloud import pixel_points, refine_plane, strided_pixels
from skills.perception.types import DoorEstimate, HandleEstimate


@dataclass(frozen=True)
class DoorSenseParams:
    """senseDoor's tuning (``skill_params: {senseDoor: {...}}`` in a world file)."""

    sweep_deg: tuple[float, float, float] = (-5.0, 100.0, 0.5)   # angles tried: start, stop, step
    face_tolerance_m: float = 0.02     # a point this close to the panel's face is on it
    min_inliers: int = 150             # points on the panel (stride-2 pixels) to trust an angle
    edge_margin_m: float = 0.04        # the hinge post and the free edge's outline are left out
    door_height_m: tuple[float, float] = (0.3, 1.9)   # above the floor: what the camera sees


DEFAULTS = DoorSenseParams()


@dataclass
class DoorSensing:
    """The door as sensed now: ``angle_deg`` about the hinge from the first estimate (positive
    = open toward the robot), the inliers that carried it and their RMS distance (m)."""

    angle_deg: float
    n_inliers: int
    rms_m: float
    door: DoorEstimate


def opening_axis(door: DoorEstimate) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(hinge point, axis, along): the hinge axis signed so that a positive rotation swings the
    free edge toward the robot (along +normal), and the unit vector hinge -> free edge."""
    n = unit(np.asarray(door.normal, float))
    up = unit(np.asarray(door.hinge_axis, float) - n * (n @ door.hinge_axis))
    hinge = np.asarray(door.hinge_point, float)
    along = unit(np.cross(n, up))
    if along @ (np.asarray(door.point, float) - hinge) < 0:
        along = -along
    axis = up if np.cross(up, along) @ n > 0 else -up
    return hinge, axis, along


def rotate_door(door: DoorEstimate, angle_rad: float) -> DoorEstimate:
    """The estimate turned about its hinge line by ``angle_rad`` (positive = opening)."""
    hinge, axis, _ = opening_axis(door)
    R = rotation_about(axis, angle_rad)
    return replace(door, normal=R @ np.asarray(door.normal, float),
                   point=hinge + R @ (np.asarray(door.point, float) - hinge))


def rotate_handle(handle: HandleEstimate, door: DoorEstimate, angle_rad: float
                  ) -> HandleEstimate:
    """The handle (as first perceived, at rest) swung with the door by ``angle_rad``."""
    hinge, axis, _ = opening_axis(door)
    R = rotation_about(axis, angle_rad)
    return replace(handle, pivot=hinge + R @ (np.asarray(handle.pivot, float) - hinge),
                   axis=R @ np.asarray(handle.axis, float),
                   bar_dir=R @ np.asarray(handle.bar_dir, float))


def _door_points(frame: Any, door: DoorEstimate, stride: int = 2,
                 heights: tuple[float, float] = DEFAULTS.door_height_m) -> np.ndarray:
    """Depth points near the door's swing: within its width of the hinge line, in front of
    the closed door's plane (it opens toward the robot), at door height."""
    P = pixel_points(frame, strided_pixels(frame, stride))
    hinge, axis, along = opening_axis(door)
    n = unit(np.asarray(door.normal, float))
    rel = P - hinge
    h = rel @ axis
    flat = rel - np.outer(h, axis)
    r = np.linalg.norm(flat, axis=1)
    keep = ((r < door.width + 0.05) & (rel @ n > -0.03)
            & (P[:, 2] > heights[0]) & (P[:, 2] < heights[1]))
    return P[keep]


def sense_door(frame: Any, door: DoorEstimate,
               params: DoorSenseParams = DEFAULTS) -> DoorSensing | str:
    """The door's current angle about the hinge of ``door`` (its first, closed estimate), from
    the depth image; or a reason string when the panel is not seen."""
    pts = _door_points(frame, door, heights=params.door_height_m)
    if len(pts) < params.min_inliers:
        return f"too few depth points around the door's swing ({len(pts)})"
    hinge, axis, along = opening_axis(door)
    n0 = unit(np.asarray(door.normal, float))
    rel = pts - hinge
    rel -= np.outer(rel @ axis, axis)
    best = (-1, 0.0)
    for deg in np.arange(*params.sweep_deg):
        R = rotation_about(axis, np.radians(deg))
        a, n = R @ along, R @ n0
        s, d = rel @ a, rel @ n
        count = int(np.count_nonzero((np.abs(d) < params.face_tolerance_m)
                                     & (s > params.edge_margin_m)
                                     & (s < door.width - params.edge_margin_m)))
        if count > best[0]:
            best = (count, float(deg))
    count, deg = best
    if count < params.min_inliers:
        return f"the door's panel is not in view ({count} points on any swing angle)"
    R = rotation_about(axis, np.radians(deg))
    a, n = R @ along, R @ n0
    s = rel @ a
    on = ((s > params.edge_margin_m) & (s < door.width - params.edge_margin_m)
          & (np.abs(rel @ n) < 2 * params.face_tolerance_m))
    p0, n_fit = refine_plane(pts[on], hinge + R @ (np.asarray(door.point) - hinge), n,
                             (1.5 * params.face_tolerance_m, params.face_tolerance_m))
    n_fit = unit(n_fit - axis * (axis @ n_fit))          # the door turns about a vertical
    angle = float(np.arctan2(axis @ np.cross(n0, n_fit), n0 @ n_fit))
    inl = np.abs((pts[on] - p0) @ n_fit) < params.face_tolerance_m
    rms = float(np.sqrt(np.mean(((pts[on][inl] - p0) @ n_fit) ** 2))) if inl.any() else 0.0
    now = rotate_door(door, angle)
    now = replace(now, n_inliers=int(inl.sum()))
    return DoorSensing(float(np.degrees(angle)), int(inl.sum()), rms, now)


class SenseDoor(Skill):
    """Skill plug-in: capture a depth frame, sense where the door stands now and move the
    planning scene's door and handle there."""

    name = "senseDoor"
    description = ("Re-sense the door's angle about its perceived hinge from the depth image "
                   "and move the planning scene's door and handle to where it stands.")
    params = (
        Param("door_now", "DoorEstimate", "out", "the door where it stands now"),
        Param("angle", "float", "out", "the door's angle now, degrees (positive = open)"),
    )
    reads_optional = ("perceived_door", "perceived_handle")
    tuning: ClassVar[type] = DoorSenseParams

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        # the planning scene is the motion stack's (a pybullet collision world): imported here
        # so that the perception package itself needs no physics engine
        from skills.motion.service import motion_service
        from skills.scene_update import place_door

        motion = motion_service(self.ctx)
        door, handle = self.world.get("perceived_door"), self.world.get("perceived_handle")
        if door is None or handle is None:
            return SkillResult.failure("no door has been perceived: nothing to re-sense")
        t0 = time.perf_counter()
        out = sense_door(self.ctx.camera.capture(), door,
                         params_for(DoorSenseParams, self.ctx, self.name))
        dt = round(time.perf_counter() - t0, 4)
        if isinstance(out, str):
            return SkillResult.failure(out, sense_s=dt)
        place_door(motion, out.door, rotate_handle(handle, door, np.radians(out.angle_deg)))
        res = SkillResult.success(f"door at {out.angle_deg:.1f} deg ({out.n_inliers} points, "
                                  f"rms {out.rms_m * 1000:.1f} mm); planning scene updated",
                                  door_now=out.door, angle=out.angle_deg)
        res.info = {"sense_s": dt, "angle_deg": round(out.angle_deg, 2),
                    "n_inliers": out.n_inliers, "rms_mm": round(out.rms_m * 1000, 2)}
        return res
