"""Is there food on the held spoon?  Depth points inside the scoop, above its floor.

The scoop's frame comes from the hand: ``held.frame_at(tcp)`` (the spoon frame of
skills/spoon_model.py: origin on the scoop floor's centre, z its normal).  The frame's depth
points are expressed in that frame and counted inside a box: the scoop's inner footprint shrunk
by ``rim_margin_m`` from the rim walls (the walls themselves, and a few mm of hand-spoon pose
error, stay out), from ``floor_clear_m`` above the floor (the floor itself and its noise stay
out) to ``top_m`` above it (a 15 mm piece on the floor reaches ~15 mm, a heaped one more).

The threshold ``min_points`` (measured with the helpers of tests/test_perception_feeding.py,
seed 0, the spoon held level 6 cm over the bowl in the table view, ~0.9 m from the camera, with
a perfect hand-spoon estimate and with errors of 5, 9 and 12 mm along its axis, 5 mm across and
along the normal, and 4 degree tilts about both axes with 0 or 9 mm along the axis): an empty
scoop gives 0 points; one 15 mm piece 25-34, two 54-66, three 84-103.
The floor is located in the data (``floor_surface``: a plane through its visible low band,
within ``floor_search_m`` of the estimate), so a 5 mm error along the normal or a few degrees
of tilt does not count the floor or a wall as food.  Counting only above the rim matters
because the spoon slides up to ~9 mm along the handle while the fingers close: with the box
4.5 mm above the floor, that slid the back rim's wall into it and an empty spoon read as ~140
points of food.  The box is also moved along and across the scoop to where the data puts it
(``scoop_offset``: the front tip and the side walls): with the estimate 9 mm off toward the
tip, two pieces at the back rim read as 8-13 points, under ``min_points`` (seed 204's last
bite; seed 232's six pieces, 6.5 mm along and 3.7 across with a 3.5 degree tilt, read as 0).

``IsFoodOnSpoon`` is a sensor (the ``FoodOnSpoon`` predicate's, used in verify): it captures
one frame from where the camera points and judges it -- it moves nothing and changes no
estimate.  Locating the spoon in the hand from the same measurement is the feeding skill
``refineHeldSpoon`` (skills/feeding/held.py); pointing the camera at a view that sees the
scoop is ``lookAtScoop`` (skills/feeding/look.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.perception.cloud import project
from skills.perception.frame import Frame, depth_to_points
from skills.perception.types import FoodCheck
from skills.spoon_model import NOMINAL_HANDLE_LENGTH, SCOOP_LEN, SCOOP_RIM, SCOOP_W, SCOOP_WALL


@dataclass(frozen=True)
class FoodCheckParams:
    """How food on the scoop is told from its floor and walls (isFoodOnSpoon; lookAtScoop and
    refineHeldSpoon measure the scoop with the same numbers)."""

    rim_margin_m: float = 0.004     # the box is this far inside the rim walls (error + noise)
    floor_clear_m: float = SCOOP_RIM + 0.002  # above the scoop floor as seen: above the rim
    #   walls, so a few mm of hand-spoon error that slides a wall into the box is not food
    #   (seen from above, ~3/4 of a 15 mm piece's visible surface is higher than this)
    floor_search_m: float = 0.007   # the floor is looked for this far either side
    floor_unseen_max_m: float = 0.0  # with no floor seen the low band is food, so it is not
    #   taken higher than this: one layer of pieces covering the scoop (seed 232: 9) has its
    #   low band on the pieces' flanks 7 mm up, which put their tops under the rim-wall cut
    top_m: float = 0.025            # above the scoop floor
    min_points: int = 15            # points in the box that mean food ...
    min_food_top_m: float = 0.0135  # ... reaching this high over the floor (95th percentile):
    #   a 15 mm piece's top reaches 14.3-15.4 mm; stray points just over the rim walls reached
    #   12 mm (seed 203: 18 of them on an empty spoon)
    max_floor_tilt_deg: float = 8.0  # a floor plane tilted more than this in the estimate is food
    min_seen: float = 0.3           # of the scoop's inside must be seen (floor or food) ...
    min_seen_empty: float = 0.55    # ... and this much to call it empty: the arm hiding two
    #   thirds of it hid 14 pieces (seed 204, 0.34 seen); empty scoops in clear view showed
    #   0.63-0.92 of it
    points_per_piece: float = 32.0  # a rough count of visible points per 15 mm piece
    piece_m: float | None = None    # the food's size as the robot is told it (m); smaller
    #   than 15 mm, the counting box starts at 0.6 of it over the floor (under the rim walls'
    #   top) and food must reach 0.85 of it: 10 mm pieces never reach the rim-wall cut
    axial_search_m: float = 0.015   # the scoop is found in the data this far along the handle
    lateral_search_m: float = 0.006  # ... and this far across it
    min_edge_points: int = 20       # points on the front half / between the walls to locate it
    near_m: float = 0.06            # a cheap pre-cut: points this near the scoop's centre


FOOD_CHECK = FoodCheckParams()
MIN_POINTS = FOOD_CHECK.min_points


def scoop_in_view(frame: Frame, T_scoop: np.ndarray,
                  params: FoodCheckParams = FOOD_CHECK) -> bool:
    """The scoop's corners all project inside the image, in front of the camera."""
    hx, hy = SCOOP_LEN / 2, SCOOP_W / 2
    corners = np.array([[sx * hx, sy * hy, z] for sx in (-1, 1) for sy in (-1, 1)
                        for z in (0.0, params.top_m)])
    world = corners @ T_scoop[:3, :3].T + T_scoop[:3, 3]
    cam = (world - frame.T_world_cam[:3, 3]) @ frame.T_world_cam[:3, :3]
    if np.any(cam[:, 2] <= 0.05):
        return False
    uv = project(world, frame.K, frame.T_world_cam)
    return bool(np.all((uv[:, 0] >= 0) & (uv[:, 0] < frame.width)
                       & (uv[:, 1] >= 0) & (uv[:, 1] < frame.height)))


def expected_footprint_points(frame: Frame, T_scoop: np.ndarray,
                              params: FoodCheckParams = FOOD_CHECK) -> float:
    """About how many depth pixels the unoccluded inside of the scoop (the counting box's
    footprint) covers in this frame: its area, foreshortened, over one pixel's footprint."""
    m = params.rim_margin_m
    area = (SCOOP_LEN - 2 * m) * (SCOOP_W - 2 * m)
    ray = T_scoop[:3, 3] - frame.T_world_cam[:3, 3]
    d = float(np.linalg.norm(ray))
    cos = abs(float(T_scoop[:3, 2] @ ray)) / d
    return area * cos * (float(frame.K[1, 1]) / d) ** 2


def floor_surface(foot: np.ndarray, params: FoodCheckParams = FOOD_CHECK,
                  ) -> tuple[Callable[[np.ndarray, np.ndarray], np.ndarray], bool]:
    """The scoop's floor as seen, z(x, y) in the estimated scoop frame, from the footprint's
    points (N, 3): the hand-spoon estimate may be a few mm off along the normal and a few
    degrees tilted.  A plane through the low band (the floor between the food) when enough of
    it is seen and it is nearly level in the estimate; else a constant height at the band's
    20th percentile, no higher than ``floor_unseen_max_m`` (that band is food); both within
    ``floor_search_m`` of the estimate's floor.  The flag says whether the plane was fitted,
    i.e. the floor itself was seen (not only food tops)."""
    search = params.floor_search_m
    z = foot[:, 2]
    band = foot[(z > -search) & (z < params.top_m)]
    if len(band) < 10:
        return (lambda x, y: np.zeros_like(x)), False
    low = float(np.clip(np.percentile(band[:, 2], 20), -search, search))
    flat = band[band[:, 2] < low + 0.003]
    if len(flat) >= 40:
        A = np.column_stack([np.ones(len(flat)), flat[:, 0], flat[:, 1]])
        coef, *_ = np.linalg.lstsq(A, flat[:, 2], rcond=None)
        resid = flat[:, 2] - A @ coef
        if (np.hypot(coef[1], coef[2]) < np.tan(np.radians(params.max_floor_tilt_deg))
                and float(np.std(resid)) < 0.002 and abs(coef[0]) < search):
            return (lambda x, y: coef[0] + coef[1] * x + coef[2] * y), True
    low = min(low, params.floor_unseen_max_m)
    return (lambda x, y: np.full_like(x, low)), False


def scoop_offset(local: np.ndarray, params: FoodCheckParams = FOOD_CHECK) -> tuple[float, float]:
    """Where the scoop really is in the estimated scoop frame, (dx, dy) in m, from the depth
    points around it (N, 3, in that frame): the hand-spoon estimate is off by up to ~9 mm
    along the handle (the spoon slides while the fingers close) and ~5 mm across.

    Along the handle: the front tip, the lowest 0.5% of x between the side walls on the
    front half (nothing but the spoon is there: the handle and the hand are 13 cm behind,
    the bowl 10 cm below, and the food slides back against the high back rim).  Across: the
    middle of the outermost points (the side walls' outsides) along the scoop.  Each within
    the axial / lateral search, and 0 when too few points are seen to tell."""
    ax, lat, m = params.axial_search_m, params.lateral_search_m, params.rim_margin_m
    band = local[(np.abs(local[:, 2] - 0.005) < 0.02)
                 & (np.abs(local[:, 1]) < SCOOP_W / 2 + SCOOP_WALL + lat)
                 & (np.abs(local[:, 0]) < SCOOP_LEN / 2 + SCOOP_WALL + ax)]
    front = band[(np.abs(band[:, 1]) < SCOOP_W / 2 - m) & (band[:, 0] < 0.0)]
    dx = 0.0
    if len(front) >= params.min_edge_points:
        tip = float(np.percentile(front[:, 0], 0.5))
        dx = float(np.clip(tip + SCOOP_LEN / 2 + SCOOP_WALL, -ax, ax))
    side = band[np.abs(band[:, 0] - dx) < SCOOP_LEN / 2 - m]
    dy = 0.0
    if len(side) >= params.min_edge_points:
        mid = (np.percentile(side[:, 1], 99.5) + np.percentile(side[:, 1], 0.5)) / 2
        dy = float(np.clip(mid, -lat, lat))
    return dx, dy


def check_food(frame: Frame, T_scoop: np.ndarray,
               params: FoodCheckParams = FOOD_CHECK) -> FoodCheck | str:
    """Count the depth points in the scoop's box; a reason string when the scoop is unseen.
    The box is first moved to where the data puts the scoop (``scoop_offset``)."""
    P = params
    if not scoop_in_view(frame, T_scoop, P):
        return "the scoop is not in the camera's view"
    pts = depth_to_points(frame).reshape(-1, 3)
    pts = pts[np.isfinite(pts[:, 0])]
    pts = pts[np.linalg.norm(pts - T_scoop[:3, 3], axis=1) < P.near_m]
    local = (pts - T_scoop[:3, 3]) @ T_scoop[:3, :3]
    dx, dy = scoop_offset(local, P)
    T_scoop = T_scoop.copy()
    T_scoop[:3, 3] += T_scoop[:3, 0] * dx + T_scoop[:3, 1] * dy
    local -= np.array([dx, dy, 0.0])
    m = P.rim_margin_m
    foot = (np.abs(local[:, 0]) < SCOOP_LEN / 2 - m) & (np.abs(local[:, 1]) < SCOOP_W / 2 - m)
    # something between the camera and the scoop (the arm): too little of the footprint seen
    # -- floor or food -- to call it empty
    seen = int((foot & (local[:, 2] > -P.floor_search_m) & (local[:, 2] < P.top_m + 0.01)).sum())
    expect = expected_footprint_points(frame, T_scoop, P)
    if seen < P.min_seen * expect:
        return (f"the scoop is hidden from this view ({seen} of ~{expect:.0f} points of its "
                "inside seen)")
    # the floor as seen: the low band of the footprint's points (the hand-spoon estimate may
    # be a few mm off along the normal), within floor_search_m of where the estimate puts it
    floor, floor_seen = floor_surface(local[foot], P)
    local[:, 2] -= floor(local[:, 0], local[:, 1])
    clear_m, top_min_m = P.floor_clear_m, P.min_food_top_m
    if P.piece_m is not None:
        clear_m, top_min_m = min(clear_m, 0.6 * P.piece_m), min(top_min_m, 0.85 * P.piece_m)
    inside = foot & (local[:, 2] > clear_m) & (local[:, 2] < P.top_m)
    n = int(inside.sum())
    height = float(np.percentile(local[inside, 2], 95)) * 1000 if n else 0.0
    food = n >= P.min_points and height >= top_min_m * 1000
    if not food and seen < P.min_seen_empty * expect:
        return (f"the scoop is partly hidden from this view ({seen} of ~{expect:.0f} points of "
                f"its inside seen, no food among them): too little to call it empty")
    return FoodCheck(has_food=food, n_points=n,
                     est_pieces=max(1, int(round(n / P.points_per_piece))) if food else 0,
                     height_mm=height, floor_seen=floor_seen, seen=seen / expect,
                     shift_mm=(1000 * dx, 1000 * dy,
                               1000 * float(floor(np.zeros(1), np.zeros(1))[0])))


def food_in_bowl(frame: Frame, centre: np.ndarray, radius: float, floor: float,
                 wall_radius: Callable[[float], float], T_spoon: np.ndarray | None = None,
                 handle_length: float = NOMINAL_HANDLE_LENGTH,
                 clear_m: float = 0.004) -> np.ndarray:
    """Depth points (world, (N, 3)) on the food in the bowl: inside the rim circle, more than
    ``clear_m`` above the floor, inside the wall (``wall_radius(h)`` is the wall's radius at
    height h above the floor: a prior lying inside the real wall, so the wall itself stays
    out), below the rim plus 1 cm, and off the held spoon (``T_spoon``: its tray and handle,
    1 cm around).  Where to scoop next is read from these."""
    pts = depth_to_points(frame).reshape(-1, 3)
    pts = pts[np.isfinite(pts[:, 0])]
    c = np.asarray(centre, float)
    rho = np.linalg.norm(pts[:, :2] - c[:2], axis=1)
    h = pts[:, 2] - floor
    keep = (rho < radius) & (h > clear_m) & (pts[:, 2] < c[2] + 0.01)
    pts, rho, h = pts[keep], rho[keep], h[keep]
    inside = rho < np.array([wall_radius(float(v)) for v in h]) - 0.003
    pts = pts[inside]
    if T_spoon is not None and len(pts):
        local = (pts - T_spoon[:3, 3]) @ T_spoon[:3, :3]
        on_spoon = ((local[:, 0] > -SCOOP_LEN / 2 - 0.01)
                    & (local[:, 0] < SCOOP_LEN / 2 + handle_length + 0.01)
                    & (np.abs(local[:, 1]) < SCOOP_W / 2 + 0.01)
                    & (local[:, 2] > -0.01) & (local[:, 2] < 0.03))
        pts = pts[~on_spoon]
    return pts


class NoDevice(RuntimeError):
    """The skill context lacks a device the skill needs (a camera, an arm)."""


def capture(ctx: Any) -> Frame:
    """One frame from the context's camera as it points now."""
    if ctx.camera is None:
        raise NoDevice("the robot has no camera")
    frame: Frame = ctx.camera.capture()
    return frame


def scoop_frame(ctx: Any, held: Any) -> np.ndarray:
    """The held spoon's frame (world, 4x4) where the hand's encoders put it now."""
    if ctx.arm is None:
        raise NoDevice("the robot has no arm")
    return np.asarray(held.frame_at(ctx.arm.tcp_pose()), float)


class IsFoodOnSpoon(Skill):
    """Sensor: is there food in the held spoon's scoop?  One RGB-D frame from where the camera
    points now; nothing is moved and no estimate is changed."""

    name = "isFoodOnSpoon"
    tuning: ClassVar[type] = FoodCheckParams
    description = ("Count depth points above the held spoon's scoop floor in one frame from "
                   "the camera as it points: food or empty (moves nothing).")
    params = (
        Param("held", "HeldObject", "in", "the spoon in the hand (its frame in the TCP frame)"),
        Param("check", "FoodCheck", "out", "points above the floor, estimated pieces"),
    )

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        P = params_for(FoodCheckParams, self.ctx, self.name)
        out = check_food(capture(self.ctx), scoop_frame(self.ctx, inputs["held"]), P)
        if isinstance(out, str):
            return SkillResult.failure(out)
        if not out.has_food:
            res = SkillResult.failure(
                f"the spoon is empty ({out.n_points} points above the rim walls, reaching "
                f"{out.height_mm:.0f} mm over the scoop floor)")
            res.info = {"check": out.to_log()}
            return res
        res = SkillResult.success(f"food on the spoon ({out.n_points} points, ~{out.est_pieces} "
                                  f"pieces)", check=out)
        res.info = {"check": out.to_log()}
        return res
