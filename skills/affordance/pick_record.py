"""A pick demonstration from a run whose successful action is ``pick`` (trees/pick_mug.yaml).

From the run's record (events.jsonl): the object the tree perceived for the pick
(detect_free_object's CylinderEstimate, the last one before the pick succeeded) and the lift
the pick executed (``execute`` of the trajectory of kind ``lift``: its logged first and last
joint configurations).  The contact is the TCP where the gripper closed -- the lift's first
configuration through the robot model's forward kinematics; the post-contact path is the
lift, the straight line isPickPossible planned, from there to the TCP at the lift's last
configuration.  The object's frame: origin its base centre, z up, x horizontal toward the
camera.  The record's motion is ``{"joint": "free", "amount": lift height m}`` with the
object's perceived ``height_m`` and ``radius_m``, the contact's ``grasp_share`` (its height
on the object over the object's height) and the grasp's kind (``side``, or ``rim`` with the
pinch's azimuth and depth below the rim: a bowl) -- what skills/affordance/pick.py transfers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from skills.affordance.demo import Demonstration, direction_of
from skills.affordance.image import ObjectImage, project
from skills.perception.frame import RGBDFrame, depth_to_points

PATH_POINTS = 8            # points on the recorded lift (the contact first)
MASK_MARGIN_M = 0.006      # a cylinder's mask: points this far outside its radius count
MASK_ABOVE_M = 0.004       # and this far above its support (not the support's own points)
RIM_SHARE = 0.5            # a contact this share of the radius off the axis, or more: a rim
#                            pinch (a side grasp's TCP sits on the axis)


@dataclass
class PickEvidence:
    """What the run's log says of one pick: the object (base (3,) m, radius m, height m) and
    the lift's first and last joint configurations (rad)."""

    base: np.ndarray
    radius: float
    height: float
    q_close: np.ndarray
    q_lifted: np.ndarray


def pick_evidence(events: list[dict[str, Any]]) -> PickEvidence | str:
    """The evidence of the first successful ``pick`` action in ``events``, or why none."""
    obj: dict | None = None
    lift: dict | None = None
    for e in events:
        kind = e.get("kind")
        if kind == "skill_call" and e.get("status") == "success":
            if e.get("skill") == "detect_free_object":
                obj, lift = (e.get("outputs") or {}).get("obj"), None
            traj = (e.get("inputs") or {}).get("traj") or {}
            if e.get("skill") == "execute" and traj.get("kind") == "lift":
                lift = traj
        elif kind == "action" and str(e.get("name", "")).startswith("pick("):
            if e.get("status") != "success":
                continue
            if obj is None:
                return "the pick succeeded before any detect_free_object"
            if lift is None or "start" not in lift or "end" not in lift:
                return "the pick succeeded without an executed lift of logged ends"
            return PickEvidence(np.asarray(obj["base"], float), float(obj["radius"]),
                                float(obj["height"]), np.asarray(lift["start"], float),
                                np.asarray(lift["end"], float))
    return "no successful pick in the run"


def cylinder_frame(base: np.ndarray, camera: np.ndarray) -> np.ndarray:
    """T_world_obj (4, 4): origin ``base``, z up, x the horizontal direction to ``camera``."""
    x = np.asarray(camera, float) - np.asarray(base, float)
    x[2] = 0.0
    n = float(np.linalg.norm(x))
    if n < 1e-9:
        raise ValueError(f"the camera {np.round(camera, 3).tolist()} is straight above the "
                         f"object at {np.round(base, 3).tolist()}")
    x /= n
    z = np.array([0.0, 0.0, 1.0])
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(z, x), z, base
    return T


def azimuth_from_robot(direction: np.ndarray, base: np.ndarray, robot: np.ndarray) -> float:
    """The horizontal angle (rad, counter-clockwise seen from above) from the direction
    ``base`` -> ``robot`` to ``direction`` (world; only x, y count)."""
    r = np.asarray(robot, float) - np.asarray(base, float)
    d = np.asarray(direction, float)
    return float(np.arctan2(r[0] * d[1] - r[1] * d[0], r[0] * d[0] + r[1] * d[1]))


def grasp_kind(contact_world: np.ndarray, ev: PickEvidence, robot: np.ndarray
               ) -> dict[str, Any]:
    """How the hand held the object, from the contact (world m): ``side`` when the TCP closed
    near the axis (a side grasp), else ``rim`` -- a pinch of an open container's wall --
    with where round the rim (``azimuth_deg``, from the side facing the robot's base
    ``robot`` (3,) world m, counter-clockwise) and how far below its top (``below_top_m``)."""
    c = np.asarray(contact_world, float) - np.asarray(ev.base, float)
    if float(np.hypot(c[0], c[1])) < RIM_SHARE * ev.radius:
        return {"grasp": "side"}
    az = azimuth_from_robot(c, ev.base, robot)
    return {"grasp": "rim", "azimuth_deg": round(float(np.degrees(az)), 2),
            "below_top_m": round(float(ev.height - c[2]), 4)}


def lift_path(model: Any, ev: PickEvidence, n: int = PATH_POINTS) -> np.ndarray:
    """(n, 3) world m: the TCP from where the gripper closed to the lift's end (a line)."""
    a = np.asarray(model.fk(ev.q_close), float)[:3, 3]
    b = np.asarray(model.fk(ev.q_lifted), float)[:3, 3]
    return a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)


def cylinder_mask(frame: RGBDFrame, base: np.ndarray, radius: float, height: float,
                  margin_m: float = MASK_MARGIN_M, above_m: float = MASK_ABOVE_M
                  ) -> np.ndarray:
    """(H, W) bool: the pixels whose depth point lies in the upright cylinder (``base`` its
    bottom centre, world m; ``radius``, ``height`` m) grown by ``margin_m``, above its support
    by ``above_m``.  ValueError when none does."""
    P = depth_to_points(frame)
    b = np.asarray(base, float)
    with np.errstate(invalid="ignore"):
        r = np.hypot(P[..., 0] - b[0], P[..., 1] - b[1])
        dz = P[..., 2] - b[2]
        mask = (r <= radius + margin_m) & (dz >= above_m) & (dz <= height + margin_m)
    if not mask.any():
        raise ValueError(f"no depth point of the frame lies in the cylinder at "
                         f"{np.round(b, 3).tolist()} (r {radius:.3f} m, h {height:.3f} m)")
    return mask


def pick_demonstration(task_text: str, category: str, demo_id: str, img: ObjectImage,
                       path_world: np.ndarray, ev: PickEvidence,
                       provenance: dict[str, Any], robot: np.ndarray) -> Demonstration:
    """The record of one successful pick from the first frame's crop of the object (holding
    the lift's path, with the object's mask), the object, the lift and where the robot's
    base stood (``robot`` (3,) world m: a rim pinch's azimuth is measured from it)."""
    base = np.asarray(ev.base, float)
    traj_px = project(img, path_world)
    assert img.T_world_cam is not None, "a recorded crop has its camera pose"
    T_world_obj = cylinder_frame(base, np.asarray(img.T_world_cam, float)[:3, 3])
    T_obj_world = np.linalg.inv(T_world_obj)
    traj_obj = path_world @ T_obj_world[:3, :3].T + T_obj_world[:3, 3]
    motion = {"joint": "free", "amount": round(float(traj_obj[-1, 2] - traj_obj[0, 2]), 4),
              "height_m": round(ev.height, 4), "radius_m": round(ev.radius, 4),
              "grasp_share": round(float(traj_obj[0, 2]) / ev.height, 4),
              **grasp_kind(path_world[0], ev, robot)}
    return Demonstration(id=demo_id, task=task_text, category=category, source="robot",
                         image=img, contact_px=traj_px[0], trajectory_px=traj_px,
                         direction_px=direction_of(traj_px), T_world_obj=T_world_obj,
                         contact_obj=traj_obj[0], trajectory_obj=traj_obj, motion=motion,
                         provenance={**provenance, "mask": "the perceived cylinder"})
