"""Is there food on the held spoon?  Depth points inside the scoop, above its floor.

The scoop's frame comes from the hand: ``held.frame_at(tcp)`` (the spoon frame of
skills/spoon_model.py: origin on the scoop floor's centre, z its normal).  The frame's depth
points are expressed in that frame and counted inside a box: the scoop's inner footprint shrunk
by ``RIM_MARGIN`` from the rim walls (the walls themselves, and a few mm of hand-spoon pose
error, stay out), from ``FLOOR_CLEAR`` above the floor (the floor itself and its noise stay out)
to ``TOP`` above it (a 15 mm piece on the floor reaches ~15 mm, a heaped one more).

The threshold MIN_POINTS (measured with the helpers of tests/test_perception_feeding.py, seed
0, the spoon held level 6 cm over the bowl in the table view, ~0.9 m from the camera, with a
perfect hand-spoon estimate and with errors of 5, 9 and 12 mm along its axis, 5 mm across and
along the normal, and 4 degree tilts about both axes with 0 or 9 mm along the axis): an empty
scoop gives 0 points; one 15 mm piece 25-34, two 54-66, three 84-103.
The floor is located in the data (``floor_surface``: a plane through its visible low band,
within FLOOR_SEARCH of the estimate), so a 5 mm error along the normal or a few degrees of
tilt does not count the floor or a wall as food.  Counting only above the
rim matters because the spoon slides up to ~9 mm along the handle while the fingers close
(SPOON_AXIAL_UNCERTAINTY in skills/feeding.py): with the box 4.5 mm above the floor, that slid
the back rim's wall into it and an empty spoon read as ~140 points of food.
The box is also moved along and across the scoop to where the data puts it (``scoop_offset``:
the front tip and the side walls): with the estimate 9 mm off toward the tip, two pieces at the
back rim read as 8-13 points, under MIN_POINTS (seed 204's last bite; seed 232's six pieces, 6.5
mm along and 3.7 across with a 3.5 degree tilt, read as 0).  When the floor was seen, the check
also corrects the held estimate (``IsFoodOnSpoon._refine``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from skills.motion.values import HeldObject
from skills.perception.cloud import project
from skills.perception.types import FoodCheck
from skills.sim.camera import Frame, depth_to_points
from skills.spoon_model import NOMINAL_HANDLE_LENGTH, SCOOP_LEN, SCOOP_RIM, SCOOP_W, SCOOP_WALL
from skills.user import camera_views

RIM_MARGIN = 0.004   # m, the box is this far inside the rim walls (pose error + noise)
FLOOR_CLEAR = SCOOP_RIM + 0.002  # m above the scoop floor as seen: above the rim walls, so a
#   few mm of hand-spoon error that slides a wall into the box is not food (seen from above,
#   ~3/4 of a 15 mm piece's visible surface is higher than this)
FLOOR_SEARCH = 0.007  # m, the floor is looked for this far either side of the estimate
FLOOR_UNSEEN_MAX = 0.0  # m: with no floor seen the low band is food, so it is not taken
#   higher than this: one layer of pieces covering the scoop (seed 232: 9) has its low band on
#   the pieces' flanks 7 mm up, which put their tops (15 mm) under the rim-wall cut: 0 points
TOP = 0.025          # m above the scoop floor
MIN_POINTS = 15      # points in the box that mean food ...
MIN_FOOD_TOP = 0.0135  # m: ... reaching this high over the floor (95th percentile): a 15 mm
#                        piece's top reaches 14.3-15.4 mm; stray points just over the rim walls
#                        reached 12 mm (seed 203: 18 of them on an empty spoon)
MAX_FLOOR_TILT = np.radians(8.0)  # a floor plane tilted more than this in the estimate is food
MIN_SEEN = 0.3       # of the scoop's inside must be seen (floor or food) to judge it ...
MIN_SEEN_EMPTY = 0.55  # ... and this much to call it empty: food is food however little of
#   the scoop is seen, but the arm hiding two thirds of it hid 14 pieces (seed 204, 0.34 seen);
#   empty scoops in clear view showed 0.63-0.92 of it
BOWL_FOOD_CLEAR = 0.004  # m above the bowl's floor (prior): food, not floor
POINTS_PER_PIECE = 32.0  # a rough count of visible points per 15 mm piece (for est_pieces)
AXIAL_SEARCH = 0.015  # m: the scoop is found in the data this far either way along the handle
LATERAL_SEARCH = 0.006  # m: ... and this far across it
MIN_EDGE_POINTS = 20  # points on the front half / between the side walls to locate the scoop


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


def expected_footprint_points(frame: Frame, T_scoop: np.ndarray) -> float:
    """About how many depth pixels the unoccluded inside of the scoop (the counting box's
    footprint) covers in this frame: its area, foreshortened, over one pixel's footprint."""
    area = (SCOOP_LEN - 2 * RIM_MARGIN) * (SCOOP_W - 2 * RIM_MARGIN)
    ray = T_scoop[:3, 3] - frame.T_world_cam[:3, 3]
    d = float(np.linalg.norm(ray))
    cos = abs(float(T_scoop[:3, 2] @ ray)) / d
    return area * cos * (float(frame.K[1, 1]) / d) ** 2


def floor_surface(foot: np.ndarray) -> tuple[Callable[[np.ndarray, np.ndarray], np.ndarray],
                                             bool]:
    """The scoop's floor as seen, z(x, y) in the estimated scoop frame, from the footprint's
    points (N, 3): the hand-spoon estimate may be a few mm off along the normal and a few
    degrees tilted.  A plane through the low band (the floor between the food) when enough of
    it is seen and it is nearly level in the estimate (MAX_FLOOR_TILT); else a constant height
    at the band's 20th percentile, no higher than FLOOR_UNSEEN_MAX (that band is food); both
    within FLOOR_SEARCH of the estimate's floor.  The flag says whether the plane was fitted,
    i.e. the floor itself was seen (not only food tops)."""
    z = foot[:, 2]
    band = foot[(z > -FLOOR_SEARCH) & (z < TOP)]
    if len(band) < 10:
        return (lambda x, y: np.zeros_like(x)), False
    low = float(np.clip(np.percentile(band[:, 2], 20), -FLOOR_SEARCH, FLOOR_SEARCH))
    flat = band[band[:, 2] < low + 0.003]
    if len(flat) >= 40:
        A = np.column_stack([np.ones(len(flat)), flat[:, 0], flat[:, 1]])
        coef, *_ = np.linalg.lstsq(A, flat[:, 2], rcond=None)
        resid = flat[:, 2] - A @ coef
        if (np.hypot(coef[1], coef[2]) < np.tan(MAX_FLOOR_TILT) and float(np.std(resid)) < 0.002
                and abs(coef[0]) < FLOOR_SEARCH):
            return (lambda x, y: coef[0] + coef[1] * x + coef[2] * y), True
    low = min(low, FLOOR_UNSEEN_MAX)
    return (lambda x, y: np.full_like(x, low)), False


def scoop_offset(local: np.ndarray) -> tuple[float, float]:
    """Where the scoop really is in the estimated scoop frame, (dx, dy) in m, from the depth
    points around it (N, 3, in that frame): the hand-spoon estimate is off by up to ~9 mm
    along the handle (the spoon slides while the fingers close) and ~5 mm across.

    Along the handle: the front tip, the lowest 0.5% of x between the side walls on the
    front half (nothing but the spoon is there: the handle and the hand are 13 cm behind,
    the bowl 10 cm below, and the food slides back against the high back rim).  Across: the
    middle of the outermost points (the side walls' outsides) along the scoop.  Each within
    AXIAL_SEARCH / LATERAL_SEARCH, and 0 when too few points are seen to tell."""
    band = local[(np.abs(local[:, 2] - 0.005) < 0.02)
                 & (np.abs(local[:, 1]) < SCOOP_W / 2 + SCOOP_WALL + LATERAL_SEARCH)
                 & (np.abs(local[:, 0]) < SCOOP_LEN / 2 + SCOOP_WALL + AXIAL_SEARCH)]
    front = band[(np.abs(band[:, 1]) < SCOOP_W / 2 - RIM_MARGIN) & (band[:, 0] < 0.0)]
    dx = 0.0
    if len(front) >= MIN_EDGE_POINTS:
        tip = float(np.percentile(front[:, 0], 0.5))
        dx = float(np.clip(tip + SCOOP_LEN / 2 + SCOOP_WALL, -AXIAL_SEARCH, AXIAL_SEARCH))
    side = band[np.abs(band[:, 0] - dx) < SCOOP_LEN / 2 - RIM_MARGIN]
    dy = 0.0
    if len(side) >= MIN_EDGE_POINTS:
        mid = (np.percentile(side[:, 1], 99.5) + np.percentile(side[:, 1], 0.5)) / 2
        dy = float(np.clip(mid, -LATERAL_SEARCH, LATERAL_SEARCH))
    return dx, dy


def check_food(frame: Frame, T_scoop: np.ndarray) -> FoodCheck | str:
    """Count the depth points in the scoop's box; a reason string when the scoop is unseen.
    The box is first moved to where the data puts the scoop (``scoop_offset``)."""
    if not scoop_in_view(frame, T_scoop):
        return "the scoop is not in the camera's view"
    P = depth_to_points(frame).reshape(-1, 3)
    P = P[np.isfinite(P[:, 0])]
    # a cheap pre-cut: within 6 cm of the scoop's centre
    P = P[np.linalg.norm(P - T_scoop[:3, 3], axis=1) < 0.06]
    local = (P - T_scoop[:3, 3]) @ T_scoop[:3, :3]
    dx, dy = scoop_offset(local)
    T_scoop = T_scoop.copy()
    T_scoop[:3, 3] += T_scoop[:3, 0] * dx + T_scoop[:3, 1] * dy
    local -= np.array([dx, dy, 0.0])
    foot = ((np.abs(local[:, 0]) < SCOOP_LEN / 2 - RIM_MARGIN)
            & (np.abs(local[:, 1]) < SCOOP_W / 2 - RIM_MARGIN))
    # something between the camera and the scoop (the arm): too little of the footprint seen
    # -- floor or food -- to call it empty
    seen = int((foot & (local[:, 2] > -FLOOR_SEARCH) & (local[:, 2] < TOP + 0.01)).sum())
    expect = expected_footprint_points(frame, T_scoop)
    if seen < MIN_SEEN * expect:
        return (f"the scoop is hidden from this view ({seen} of ~{expect:.0f} points of its "
                "inside seen)")
    # the floor as seen: the low band of the footprint's points (the hand-spoon estimate may
    # be a few mm off along the normal), within FLOOR_SEARCH of where the estimate puts it
    floor, floor_seen = floor_surface(local[foot])
    local[:, 2] -= floor(local[:, 0], local[:, 1])
    inside = foot & (local[:, 2] > FLOOR_CLEAR) & (local[:, 2] < TOP)
    n = int(inside.sum())
    height = float(np.percentile(local[inside, 2], 95)) * 1000 if n else 0.0
    food = n >= MIN_POINTS and height >= MIN_FOOD_TOP * 1000
    if not food and seen < MIN_SEEN_EMPTY * expect:
        return (f"the scoop is partly hidden from this view ({seen} of ~{expect:.0f} points of "
                f"its inside seen, no food among them): too little to call it empty")
    return FoodCheck(has_food=food, n_points=n,
                     est_pieces=max(1, int(round(n / POINTS_PER_PIECE))) if food else 0,
                     height_mm=height, floor_seen=floor_seen, seen=seen / expect,
                     shift_mm=(1000 * dx, 1000 * dy,
                               1000 * float(floor(np.zeros(1), np.zeros(1))[0])))


def food_in_bowl(frame: Frame, centre: np.ndarray, radius: float, floor: float,
                 wall_radius: Callable[[float], float], T_spoon: np.ndarray | None = None,
                 handle_length: float = NOMINAL_HANDLE_LENGTH) -> np.ndarray:
    """Depth points (world, (N, 3)) on the food in the bowl: inside the rim circle, more than
    BOWL_FOOD_CLEAR above the floor, inside the wall (``wall_radius(h)`` is the wall's radius
    at height h above the floor: a prior lying inside the real wall, so the wall itself stays
    out), below the rim plus 1 cm, and off the held spoon (``T_spoon``: its tray and handle,
    1 cm around).  Where to scoop next is read from these."""
    P = depth_to_points(frame).reshape(-1, 3)
    P = P[np.isfinite(P[:, 0])]
    c = np.asarray(centre, float)
    rho = np.linalg.norm(P[:, :2] - c[:2], axis=1)
    h = P[:, 2] - floor
    keep = (rho < radius) & (h > BOWL_FOOD_CLEAR) & (P[:, 2] < c[2] + 0.01)
    P, rho, h = P[keep], rho[keep], h[keep]
    inside = rho < np.array([wall_radius(float(v)) for v in h]) - 0.003
    P = P[inside]
    if T_spoon is not None and len(P):
        local = (P - T_spoon[:3, 3]) @ T_spoon[:3, :3]
        on_spoon = ((local[:, 0] > -SCOOP_LEN / 2 - 0.01)
                    & (local[:, 0] < SCOOP_LEN / 2 + handle_length + 0.01)
                    & (np.abs(local[:, 1]) < SCOOP_W / 2 + 0.01)
                    & (local[:, 2] > -0.01) & (local[:, 2] < 0.03))
        P = P[~on_spoon]
    return P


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
        T_scoop = np.asarray(held.frame_at(backend.robot.tcp_pose()), float)
        out, view = self._look(T_scoop)
        if isinstance(out, str):
            return SkillResult.failure(out)
        refined = self._refine(held, out)
        if not out.has_food:
            res = SkillResult.failure(
                f"the spoon is empty ({out.n_points} points above the rim walls, reaching "
                f"{out.height_mm:.0f} mm over the scoop floor){refined}")
            res.info = {"check": out.to_log()}
            return res
        res = SkillResult.success(f"food on the spoon, seen from view {view!r}{refined}",
                                  check=out)
        res.info = {"check": out.to_log(), "view": view}
        return res

    def _refine(self, held: HeldObject, out: FoodCheck) -> str:
        """Correct the hand-spoon estimate by where the check found the scoop, when its floor
        was seen (so all three offsets were measured; on a heaped scoop only food tops are,
        and the offset across it is biased by food over the walls) and most of it was in view
        (a hidden front tip misplaces it along the handle).  The later scoops need
        it: DIP_EDGE puts the front edge 5 mm over the bowl's floor, so a spoon sitting 5 mm
        higher in the hand than estimated pushes a thin layer of food ahead of its lip.  The
        planning scene's spoon is re-attached at the corrected pose."""
        if not out.floor_seen or out.seen < MIN_SEEN_EMPTY:
            return ""
        held.correct(np.asarray(out.shift_mm, float) / 1000.0)
        motion = self.ctx.backend.services.get("motion")
        if motion is not None and motion.notes.get("held") is held:
            from skills.feeding import attach_spoon  # here: skills.feeding imports this module
            attach_spoon(motion, held)
        dx, dy, dz = out.shift_mm
        return (f"; the spoon located in the hand: the estimate moved {dx:+.1f}/{dy:+.1f}/"
                f"{dz:+.1f} mm along/across/normal")

    def _look(self, T_scoop: np.ndarray) -> tuple[FoodCheck | str, str]:
        """Check from where the camera points now; when the scoop is out of view or hidden
        there (the arm in between), from the world's other named views in turn, the camera
        pointed back afterwards.  The first view that sees the scoop's inside decides."""
        camera = self.ctx.backend.camera
        here = {"position": camera.position.tolist(), "look_at": camera.look_at.tolist()}
        views = [("current", here)] + [(n, v) for n, v in camera_views(self.ctx.config).items()
                                       if v and v.get("position") and v.get("look_at")]
        why: list[str] = []
        try:
            for name, v in views:
                if name != "current":
                    camera.set_pose(v["position"], v["look_at"])
                out = check_food(camera.capture(self.ctx.backend.time), T_scoop)
                if not isinstance(out, str):
                    return out, name
                why.append(f"{name}: {out}")
        finally:
            camera.set_pose(here["position"], here["look_at"])
        return "no view sees the scoop's inside (" + "; ".join(why) + ")", ""
