"""The mobile base on the floor, as the planner sees it: planar poses, the planning model's base
moved and restored, planar paths for a holonomic or a differential drive, and the footprint
check (the wheelchair's boxes and the arm on it against the planning scene, a door's swing
included).  Nothing here touches the simulator: the planning model is the skill context's
robot model and planning scene (skills/motion/service.py)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pybullet as p

from adl_exec.geometry import Pose, rotate_pose_about_line, unit
from adl_exec.interfaces import PlanarPose
from skills.motion.service import MotionService

FLOOR = "floor"            # the planning scene's floor: the wheels stand on it
PATH_STEP_M = 0.02         # m between two checked poses along a planar path
PATH_STEP_RAD = math.radians(3.0)   # rad between two checked headings
SWING_STEP_DEG = 15.0      # deg between two checked door angles


def planar_of(T_world_base: np.ndarray) -> PlanarPose:
    """The planar pose (x, y, yaw about world z) of a base pose (4x4)."""
    return PlanarPose(float(T_world_base[0, 3]), float(T_world_base[1, 3]),
                      float(math.atan2(T_world_base[1, 0], T_world_base[0, 0])))


def base_pose(planar: PlanarPose, height: float) -> Pose:
    """The arm base's pose standing at ``planar`` with its origin ``height`` m above the floor."""
    half = planar.yaw / 2
    return Pose(np.array([planar.x, planar.y, height]),
                np.array([0.0, 0.0, math.sin(half), math.cos(half)]))


def wrap(angle: float) -> float:
    """``angle`` (rad) in [-pi, pi)."""
    return float((angle + math.pi) % (2 * math.pi) - math.pi)


def place_base(motion: MotionService, planar: PlanarPose) -> None:
    """Move the planning model's base to ``planar``: the kinematics, the robot in the planning
    scene and the mounting's boxes there (the boxes keep their pose relative to the base)."""
    kin, scene = motion.kin, motion.scene
    height = float(kin.T_world_base[2, 3])
    old_inv = np.linalg.inv(kin.T_world_base)
    pose = base_pose(planar, height)
    move = pose.matrix() @ old_inv
    for box in kin.mount:
        if box.name in scene.obstacles:
            scene.move(box.name, Pose.from_matrix(move @ scene.pose_of(box.name).matrix()))
    kin.set_base(pose)
    scene.set_base(pose)


def planar_path(start: PlanarPose, goal: PlanarPose, model: str) -> list[PlanarPose]:
    """Waypoints from ``start`` to ``goal``: a holonomic base goes straight (turning as it
    goes); a differential one turns on the spot to face the way (forward or backward, whichever
    turns less), drives straight along its heading and turns to the goal's yaw."""
    if model == "holonomic":
        return [start, goal]
    if model != "differential":
        raise ValueError(f"unknown drive model {model!r} (holonomic or differential)")
    dx, dy = goal.x - start.x, goal.y - start.y
    if math.hypot(dx, dy) < 1e-4:
        return [start, goal]
    heading = math.atan2(dy, dx)
    if abs(wrap(heading - start.yaw)) > math.pi / 2:   # backing up turns less
        heading = wrap(heading + math.pi)
    heading = start.yaw + wrap(heading - start.yaw)
    path = [start]
    if abs(heading - start.yaw) > 1e-4:
        path.append(PlanarPose(start.x, start.y, heading))
    path.append(PlanarPose(goal.x, goal.y, heading))
    end_yaw = heading + wrap(goal.yaw - heading)
    if abs(end_yaw - heading) > 1e-4:
        path.append(PlanarPose(goal.x, goal.y, end_yaw))
    return path


def path_length(path: list[PlanarPose]) -> tuple[float, float]:
    """Planar distance (m) and total turning (rad) along ``path``."""
    dist = sum(a.distance(b) for a, b in zip(path, path[1:], strict=False))
    turn = sum(abs(b.yaw - a.yaw) for a, b in zip(path, path[1:], strict=False))
    return float(dist), float(turn)


def densify(path: list[PlanarPose]) -> list[PlanarPose]:
    """Poses along ``path`` at most ``PATH_STEP_M`` m and ``PATH_STEP_RAD`` rad apart."""
    out = [path[0]]
    for a, b in zip(path, path[1:], strict=False):
        n = max(1, math.ceil(max(a.distance(b) / PATH_STEP_M, abs(b.yaw - a.yaw) / PATH_STEP_RAD)))
        for k in range(1, n + 1):
            s = k / n
            out.append(PlanarPose(a.x + s * (b.x - a.x), a.y + s * (b.y - a.y),
                                  a.yaw + s * (b.yaw - a.yaw)))
    return out


def footprint_hits(motion: MotionService, q: np.ndarray, clearance: float,
                   door: Any | None = None, swing_deg: float = 0.0) -> list[str]:
    """What the base's mounting boxes, and the arm on it at ``q``, come closer than
    ``clearance`` m to in the planning scene (the floor and the mounting itself left out);
    with a perceived ``door`` also the door and its handle swung open up to ``swing_deg``
    about its hinge (the base must keep out of the way it opens).  Names, nearest first."""
    scene = motion.scene
    own = {b.name for b in motion.kin.mount if b.name in scene.obstacles}
    bodies = [scene.obstacles[n] for n in sorted(own)]
    scene.set_arm(q)
    others = {n: b for n, b in scene.obstacles.items() if n not in own and n != FLOOR}
    found: dict[str, float] = {}

    def check(names: dict[str, int], with_arm: bool) -> None:
        for name, other in names.items():
            for body in bodies + ([scene.robot] if with_arm else []):
                for c in p.getClosestPoints(body, other, clearance, physicsClientId=scene.client):
                    if c[8] < clearance:
                        found[name] = min(found.get(name, 1e9), float(c[8]))

    check(others, True)
    if door is not None and swing_deg > 0.0:
        swinging = {n: b for n, b in others.items() if n == "door" or n.startswith("handle")}
        rest = {n: scene.pose_of(n) for n in swinging}
        hinge, up = np.asarray(door.hinge_point, float), unit(door.hinge_axis)
        lever = np.asarray(door.point, float) - hinge
        axis = up if np.cross(up, lever) @ unit(door.normal) > 0 else -up
        try:
            for deg in np.arange(SWING_STEP_DEG, swing_deg + 1e-6, SWING_STEP_DEG):
                for name, pose in rest.items():
                    scene.move(name, rotate_pose_about_line(pose, hinge, axis,
                                                            math.radians(float(deg))))
                check(swinging, False)
        finally:
            for name, pose in rest.items():
                scene.move(name, pose)
    return [f"{n} ({d * 1000:.0f} mm)" for n, d in sorted(found.items(), key=lambda nd: nd[1])]


def sight_blocked(motion: MotionService, q: np.ndarray, eye: np.ndarray,
                  points: list[np.ndarray], short_m: float = 0.03) -> str | None:
    """Whether the robot (the arm at ``q``, its mounting's boxes) stands between the camera's
    ``eye`` and any of ``points`` (world, m; each ray stops ``short_m`` before its point, so
    the object itself does not count): what it hides, or None."""
    scene = motion.scene
    own = {scene.obstacles[b.name]: b.name for b in motion.kin.mount if b.name in scene.obstacles}
    scene.set_arm(q)
    starts, ends = [], []
    for pt in points:
        d = np.asarray(pt, float) - eye
        n = float(np.linalg.norm(d))
        if n <= short_m:
            continue
        starts.append(eye.tolist())
        ends.append((eye + d * (n - short_m) / n).tolist())
    if not starts:
        return None
    for hit in p.rayTestBatch(starts, ends, physicsClientId=scene.client):
        if hit[0] == scene.robot:
            return f"the arm (link {hit[1]})"
        if hit[0] in own:
            return own[hit[0]]
    return None
