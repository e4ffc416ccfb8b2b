"""How much food is left in the bowl, from one depth frame: the meal goes on while there is.

The food's depth points in the bowl (``food_in_bowl``: inside the wall prior, above the floor,
off the held spoon) are dropped onto the horizontal plane and rasterised at ``cell_m``; the
covered area over one piece's footprint is a count of the pieces in the top layer, so it is a
lower bound on a heap and about right on the thin layer a meal ends with.  The piece size is
what the robot is told of the food (``piece_radius_m``), not measured.  What lies under the
waiting spoon is not seen: a bowl is called empty only when the food seen covers less than
``empty_area_m2`` and at least ``min_seen`` of its opening shows its inside (not the arm).

``isFoodInBowl`` and ``isBowlEmpty`` are sensors: one frame from where the camera points, and
nothing moves.  A tree asks the first before a bite and the second when a bite failed, so an
emptied bowl ends the meal as done, with the estimate in the reason.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.feeding.bowl import BowlPrior, bowl_floor, bowl_wall_radius
from skills.perception.cloud import project
from skills.perception.food import capture, food_in_bowl, scoop_frame
from skills.perception.frame import Frame, depth_to_points


@dataclass(frozen=True)
class FoodLeftParams:
    """The food-left estimate (isFoodInBowl, isBowlEmpty)."""

    cell_m: float = 0.003            # raster for the covered area
    piece_radius_m: float = 0.0075   # the food as the robot is told it (diced, 15 mm)
    empty_area_m2: float = 3.0e-4    # less food seen than this (~1.7 15 mm pieces): empty
    min_seen: float = 0.4            # of the bowl's opening must show its inside to judge:
    #   the arm over the bowl (the spoon just grasped) hid all of a sparse bowl's food
    food_clear_m: float = 0.004      # food points this far above the floor prior
    bowl: BowlPrior = field(default_factory=BowlPrior)


@dataclass(frozen=True)
class FoodLeft:
    """Food seen in the bowl: covered area (m^2), its count in pieces, depth points."""

    area_m2: float
    pieces: float
    n_points: int

    def to_log(self) -> dict:
        return {"area_cm2": round(self.area_m2 * 1e4, 2), "pieces": round(self.pieces, 1),
                "n_points": self.n_points}


def covered_area(points: np.ndarray, cell_m: float) -> float:
    """The area (m^2) of the horizontal ``cell_m`` cells holding at least one point."""
    if len(points) == 0:
        return 0.0
    cells = np.unique(np.floor(points[:, :2] / cell_m).astype(np.int64), axis=0)
    return float(len(cells)) * cell_m * cell_m


def opening_seen(frame: Frame, centre: np.ndarray, radius: float) -> float:
    """The share of the bowl's opening (its rim circle at ``centre``, as the image shows it)
    whose pixels see the bowl's inside -- not something above it (the arm, the hand)."""
    import cv2

    a = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
    rim = np.column_stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a),
                           np.full_like(a, centre[2])])
    uv = project(rim, frame.K, frame.T_world_cam)
    mask = np.zeros((frame.height, frame.width), np.uint8)
    cv2.fillPoly(mask, [np.round(uv).astype(np.int32)], 1)
    inside = mask.ravel().astype(bool)
    if not inside.any():
        return 0.0
    pts = depth_to_points(frame).reshape(-1, 3)[inside]
    ok = np.isfinite(pts[:, 0])
    rho = np.linalg.norm(pts[:, :2] - centre[:2], axis=1)
    below = ok & (pts[:, 2] < centre[2] + 0.02) & (rho < radius + 0.01)
    return float(below.sum()) / float(inside.sum())


def food_left(points: np.ndarray, params: FoodLeftParams = FoodLeftParams()) -> FoodLeft:
    """The estimate from the food's depth points in the bowl (world, (N, 3), m)."""
    area = covered_area(points, params.cell_m)
    return FoodLeft(area, area / (np.pi * params.piece_radius_m ** 2), int(len(points)))


class IsFoodInBowl(Skill):
    """Sensor: is there food left in the bowl to scoop?  Succeeds while the food seen covers
    at least ``empty_area_m2``."""

    name = "isFoodInBowl"
    tuning: ClassVar[type] = FoodLeftParams
    description = "Estimate the food left in the bowl from one depth frame: food or empty."
    params = (Param("bowl", "BowlEstimate", "in", "the perceived bowl"),
              Param("held", "HeldObject", "in", "the spoon in the hand (its points are not food)"))
    reads: ClassVar[tuple[str, ...]] = ("table_z",)
    want_food: ClassVar[bool] = True

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        P = params_for(FoodLeftParams, self.ctx, self.name)
        bowl = inputs["bowl"]
        c = np.asarray(bowl.centre, float)
        R = float(bowl.radius)
        floor = bowl_floor(self.world.get("table_z"), bowl, P.bowl)
        frame = capture(self.ctx)
        seen = opening_seen(frame, c, R)
        if seen < P.min_seen:
            why = (f"the bowl is hidden from the camera ({100 * seen:.0f} % of its opening "
                   f"seen)")
            if self.want_food:       # no telling: the scoop finds out
                return SkillResult.success(f"{why}: the next scoop finds out")
            return SkillResult.failure(f"{why}: it cannot be called empty")
        pts = food_in_bowl(frame, c, R, floor,
                           lambda h: bowl_wall_radius(R, c[2] - floor, h, P.bowl),
                           scoop_frame(self.ctx, inputs["held"]), clear_m=P.food_clear_m)
        est = food_left(pts, P)
        empty = est.area_m2 < P.empty_area_m2
        seen_txt = (f"{est.area_m2 * 1e4:.1f} cm^2 of food seen in the bowl, about "
                    f"{est.pieces:.0f} pieces")
        if empty:
            msg = f"the bowl is empty: {seen_txt} (under {P.empty_area_m2 * 1e4:.1f} cm^2)"
        elif self.want_food:
            msg = f"food left: {seen_txt}"
        else:       # asked after a failed bite: the meal stops short
            msg = f"the bite failed with food left in the bowl: {seen_txt}"
        res = (SkillResult.success(msg) if empty != self.want_food
               else SkillResult.failure(msg))
        res.info = {"food_left": {**est.to_log(), "opening_seen": round(seen, 2)}}
        return res


class IsBowlEmpty(IsFoodInBowl):
    """Sensor: is the bowl empty (the same estimate, the other answer)?  Ends a meal as done."""

    name = "isBowlEmpty"
    description = "Estimate the food left in the bowl from one depth frame: empty or not."
    want_food: ClassVar[bool] = False
