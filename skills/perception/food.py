"""Is there food on the held spoon?  Depth points inside the scoop, above its floor.

The scoop's frame comes from the hand: ``held.frame_at(tcp)`` (the spoon frame of
skills/spoon_model.py: origin on the scoop floor's centre, z its normal).  The frame's depth
points are expressed in that frame and counted inside a box: the scoop's inner footprint shrunk
by ``RIM_MARGIN`` from the rim walls (the walls themselves, and a few mm of hand-spoon pose
error, stay out), from ``FLOOR_CLEAR`` above the floor (the floor itself and its noise stay out)
to ``TOP`` above it (a 15 mm piece on the floor reaches ~15 mm, a heaped one more).

The threshold MIN_POINTS (measured with the helpers of tests/test_perception_feeding.py, seeds
0-2, the spoon held level 6 cm over the bowl in the table view, ~0.9 m from the camera, with a
perfect hand-spoon estimate and with a 5 mm error along each of its axes): an empty scoop gives
0-5 points (rim-wall points under an error across it); one 15 mm piece gives 51-61 points, two
108-118, three 120-176.  The floor is located in the data (its visible low band) within
FLOOR_SEARCH of the estimate, so a 5 mm error along the normal does not count the floor as food.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from skills.perception.cloud import project
from skills.perception.types import FoodCheck
from skills.sim.camera import Frame, depth_to_points
from skills.spoon_model import SCOOP_LEN, SCOOP_W

RIM_MARGIN = 0.0065  # m, the box is this far inside the rim walls (5 mm pose error + noise)
FLOOR_CLEAR = 0.0045  # m above the scoop floor as seen (depth noise ~2 mm at 1.3 m)
FLOOR_SEARCH = 0.007  # m, the floor is looked for this far either side of the estimate
TOP = 0.025          # m above the scoop floor
MIN_POINTS = 15      # points in the box that mean food
POINTS_PER_PIECE = 55.0  # a rough count of visible points per 15 mm piece (for est_pieces)


def scoop_in_view(frame: Frame, T_scoop: np.ndarray) -> bool:
    """The scoop's corners all project inside the image, in front of the camera."""
    hx, hy = SCOOP_LEN / 2, SCOOP_W / 2
    corners = np.array([[sx * hx, sy * hy, z] for sx in (-1, 1) for sy in (-1, 1)
                        for z in (0.0, TOP)])
    world = corners @ T_scoop[:3, :3].T + T_scoop[:3, 3]
    cam = (world - frame.T_world_cam[:3, 3]) @ frame.T_world_cam[:3, :3]
    if np.any(cam[:, 2] <= 0.05):
        return False
    uv = project(world, frame.K, frame.T_world_cam)
    return bool(np.all((uv[:, 0] >= 0) & (uv[:, 0] < frame.width)
                       & (uv[:, 1] >= 0) & (uv[:, 1] < frame.height)))


def check_food(frame: Frame, T_scoop: np.ndarray) -> FoodCheck | str:
    """Count the depth points in the scoop's box; a reason string when the scoop is unseen."""
    if not scoop_in_view(frame, T_scoop):
        return "the scoop is not in the camera's view"
    P = depth_to_points(frame).reshape(-1, 3)
    P = P[np.isfinite(P[:, 0])]
    # a cheap pre-cut: within 6 cm of the scoop's centre
    P = P[np.linalg.norm(P - T_scoop[:3, 3], axis=1) < 0.06]
    local = (P - T_scoop[:3, 3]) @ T_scoop[:3, :3]
    foot = ((np.abs(local[:, 0]) < SCOOP_LEN / 2 - RIM_MARGIN)
            & (np.abs(local[:, 1]) < SCOOP_W / 2 - RIM_MARGIN))
    # the floor as seen: the low band of the footprint's points (the hand-spoon estimate may
    # be a few mm off along the normal), within FLOOR_SEARCH of where the estimate puts it
    z = local[foot, 2]
    band = z[(z > -FLOOR_SEARCH) & (z < TOP)]
    floor = float(np.clip(np.percentile(band, 20), -FLOOR_SEARCH, FLOOR_SEARCH)) \
        if len(band) >= 10 else 0.0
    inside = foot & (local[:, 2] > floor + FLOOR_CLEAR) & (local[:, 2] < floor + TOP)
    local[:, 2] -= floor
    n = int(inside.sum())
    height = float(np.percentile(local[inside, 2], 95)) * 1000 if n else 0.0
    return FoodCheck(has_food=n >= MIN_POINTS, n_points=n,
                     est_pieces=int(round(n / POINTS_PER_PIECE)) if n >= MIN_POINTS else 0,
                     height_mm=height)


class IsFoodOnSpoon(Skill):
    """Condition plug-in: is there food in the held spoon's scoop (one RGB-D frame)?"""

    name = "isFoodOnSpoon"
    description = "Count depth points above the held spoon's scoop floor: food or empty."
    params = (
        Param("held", "HeldObject", "in", "the spoon in the hand (its frame in the TCP frame)"),
        Param("check", "FoodCheck", "out", "points above the floor, estimated pieces"),
    )

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        backend = self.ctx.backend
        held = inputs["held"]
        T_scoop = held.frame_at(backend.robot.tcp_pose())
        frame = backend.camera.capture(backend.time)
        out = check_food(frame, np.asarray(T_scoop, float))
        if isinstance(out, str):
            return SkillResult.failure(out)
        if not out.has_food:
            res = SkillResult.failure(
                f"the spoon is empty ({out.n_points} points above the scoop floor)")
            res.info = {"check": out.to_log()}
            return res
        res = SkillResult.success(check=out)
        res.info = {"check": out.to_log()}
        return res
