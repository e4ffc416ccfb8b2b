"""The feeding world's evaluator: the ``bite_scorer`` kind scores each bite (food on the spoon,
delivered, spilled, tilt, head clearance) from the ``bowl``, ``spoon``, ``food`` and ``user``
entities (skills/sim/kinds/), segmented by the executive's actions.

Simulator side only.  The entity also offers the feeding scene's ground truth to tests and
benchmarks (``backend.feeding``: ``spoon_frame``, ``on_spoon``, ``in_bowl``, ``tilt_deg`` ...);
skills never read it.
"""

from __future__ import annotations

from collections.abc import Callable
from types import SimpleNamespace
from typing import Any

import numpy as np
import pybullet as p

from skills.sim.kinds.base import Entity
from skills.sim.kinds.scorer import ScorerSection
from skills.spoon_model import SCOOP_LEN, SCOOP_RIM, SCOOP_W, end_offset

spoon_end_offset = end_offset


def on_spoon(spoon: Any, food: Any, pts: np.ndarray | None = None) -> np.ndarray:
    """Mask of food pieces resting in the scoop: the centre inside the rim's inner walls (a
    piece perched on a rim or the low front lip, its centre over the wall, falls off on the
    way and is not counted), on or above the floor, not eaten."""
    pts = food.positions() if pts is None else pts
    T = spoon.frame()
    local = (pts - T[:3, 3]) @ T[:3, :3]
    r = food.radius
    inside = ((np.abs(local[:, 0]) < SCOOP_LEN / 2) & (np.abs(local[:, 1]) < SCOOP_W / 2)
              & (local[:, 2] > 0.0) & (local[:, 2] < SCOOP_RIM + 2.5 * r))
    return inside & food.not_eaten()


class FeedingScene(Entity):
    """The feeding scene's truth over its entities, and the bite scorer."""

    kind = "bite_scorer"

    def __init__(self, section: ScorerSection, ctx: Any) -> None:
        super().__init__(section.name)
        self.client = ctx.client
        self.bowl_entity = ctx.the(section.bowl)
        self.spoon_entity = ctx.the(section.spoon)
        self.food_entity = ctx.the(section.food)
        self.user_entity = ctx.the(section.user)
        b, s, u = self.bowl_entity, self.spoon_entity, self.user_entity
        self.bowl = {"body": b.body, "parts": [b.body], "centre": b.centre.copy(),
                     "radius": b.radius, "height": b.height}
        self.spoon = {"body": s.body, "tip_link": s.tip_link, "handle_link": s.handle_link}
        self.user = {"bodies": u.bodies, "head": u.head, "mouth": u.mouth,
                     "face_dir": u.face_dir, "region": u.region, "torso_top": u.torso_top}
        self.food = self.food_entity.bodies
        self.eaten = self.food_entity.eaten
        self.distractors = [{"kind": d.rod, "centre": d.centre, "axis": d.axis,
                             "length": d.length, "radius": d.radius, "colour": d.colour,
                             "bodies": d.bodies} for d in ctx.of_kind("distractor")]
        self.spec = SimpleNamespace(
            bowl_centre=b.centre.copy(), bowl_radius=b.radius, bowl_height=b.height,
            bowl_colour=b.colour, food_count=self.food_entity.count,
            food_radius=self.food_entity.radius, spoon_azimuth=s.azimuth,
            spoon_handle_length=s.handle_length, spoon_handle_radius=s.handle_radius,
            spoon_colour=s.colour, head_centre=u.head_centre.copy(), face_yaw=u.face_yaw,
            head_radius=u.head_radius, distractors=self.distractors)
        self.grip = s.grip
        robots = ctx.of_kind("robot")
        self.time = 0.0
        self._bites_seen = 0
        self.scorer = BiteScorer(self)
        self.scorer.robot = robots[0].robot.body if robots else -1

    # --- ground truth (evaluator, tests, benchmarks) ---------------------------------------
    def spoon_frame(self) -> np.ndarray:
        return self.spoon_entity.frame()

    def food_positions(self) -> np.ndarray:
        return self.food_entity.positions()

    def on_spoon(self, pts: np.ndarray | None = None) -> np.ndarray:
        return on_spoon(self.spoon_entity, self.food_entity, pts)

    def in_bowl(self, pts: np.ndarray) -> np.ndarray:
        return self.bowl_entity.contains(pts)

    def in_mouth(self, pts: np.ndarray) -> np.ndarray:
        return self.user_entity.in_mouth(pts)

    def spoon_over_bowl(self) -> bool:
        """The scoop's centre is inside the rim's circle seen from above: whatever falls off
        it falls back into the bowl."""
        o = self.spoon_frame()[:3, 3]
        return bool(np.linalg.norm((o - self.bowl["centre"])[:2]) < self.bowl["radius"])

    def tilt_deg(self) -> float:
        z = self.spoon_frame()[:3, 2]
        return float(np.degrees(np.arccos(np.clip(z[2], -1.0, 1.0))))

    def head_clearance(self, robot: int, limit: float = 0.25) -> float:
        """Closest approach (m) of the robot or the spoon's handle to the user's body."""
        best = limit
        for b in self.user["bodies"]:
            for c in p.getClosestPoints(robot, b, limit, physicsClientId=self.client):
                best = min(best, float(c[8]))
            for c in p.getClosestPoints(self.spoon["body"], b, limit, linkIndexA=0,
                                        physicsClientId=self.client):
                best = min(best, float(c[8]))
        return best

    # --- the evaluator's hooks --------------------------------------------------------------
    def after_step(self, t: float) -> None:
        self.time = t
        bites = self.user_entity.bites
        for n in bites[self._bites_seen:]:
            self.scorer.delivered(n)
        self._bites_seen = len(bites)
        self.scorer.step(t, self.food_positions)   # read only on the steps it samples

    def note_action(self, name: str, status: str, t: float, sim_s: float | None) -> None:
        self.scorer.note_action(name, status, t, sim_s)

    def measures(self) -> dict[str, Any]:
        return self.scorer.summary()


def build(section: ScorerSection, ctx: Any) -> FeedingScene:
    return FeedingScene(section, ctx)


class BiteScorer:
    """Per-bite evaluation, segmented by the executive's actions (evaluator side only).

    A bite opens at the first ``grabFood`` after the previous bite's ``feedUser`` (or after the
    grasp) and closes when ``traceBack`` ends or the run ends.  ``food_on_spoon`` is counted
    when the last scoop of the bite ends; pieces that were in the bowl or on the spoon when the
    bite opened and end it neither there nor eaten are ``spilled`` (dropped on the way, or
    pushed over the bowl's rim by the scoop).  Tilt is tracked while the spoon
    carries food during ``feedUser`` (the transport); the run's ``carry_max_tilt_deg`` also
    whenever food is carried outside the rim's circle (not over the bowl, where the scoop tilts
    on purpose and what falls falls back in); head clearance over the whole bite.
    """

    def __init__(self, scene: FeedingScene) -> None:
        self.scene = scene
        self.bites: list[dict[str, Any]] = []
        self.current: dict[str, Any] | None = None
        self.phase = ""
        self.in_play: set[int] = set()
        self.robot = -1
        self.food_on_user = 0
        self.carry_tilt_max = 0.0
        self.carry_tilt_at: dict[str, Any] = {}
        self._k = 0
        self.food_start = int(scene.in_bowl(scene.food_positions()).sum())   # the meal

    def note_action(self, name: str, status: str, t: float, sim_s: float | None) -> None:
        if status == "start":
            if name == "grabFood" and (self.current is None or self.current["_fed"]):
                self._close(t)
                self.current = {"bite": len(self.bites) + 1, "food_on_spoon": 0,
                                "delivered": 0, "spilled": 0, "scoops": 0, "scoop_log": [],
                                "max_tilt_deg": 0.0, "min_head_clearance_m": None,
                                "actions": {}, "t_start": round(t, 3), "_fed": False}
                pts = self.scene.food_positions()
                self.in_play = self._in_play(pts)
                self.current["in_bowl"] = int(self.scene.in_bowl(pts).sum())  # at its start
            self.phase = name
            if self.current is not None and name == "feedUser":
                self.current["_fed"] = True
            return
        self.phase = ""
        if self.current is None:
            return
        self.current["actions"].setdefault(name, []).append(
            {"status": status, "sim_s": round(float(sim_s or 0.0), 3)})
        if name == "grabFood":
            pts = self.scene.food_positions()
            mask = self.scene.on_spoon(pts)
            self.current["scoops"] += 1
            self.current["food_on_spoon"] = int(mask.sum())
            # per scoop: the true count and the action's result (its verify is the camera's
            # FoodOnSpoon), so a benchmark can score the food check itself
            self.current["scoop_log"].append({"on_spoon": int(mask.sum()), "status": status})
        if name == "traceBack" and status != "start":
            self._close(t)

    def delivered(self, n: int) -> None:
        if self.current is not None:
            self.current["delivered"] += n

    def step(self, t: float, positions: Callable[[], np.ndarray]) -> None:
        """Every 4th physics step of an open bite: tilt while carrying, head clearance.
        ``positions`` gives the food's positions (90 simulator queries: only when sampled)."""
        self._k += 1
        if self.current is None or self._k % 4:
            return
        pts = positions()
        carrying = bool(self.scene.on_spoon(pts).any())
        if carrying:
            tilt = self.scene.tilt_deg()
            # the scoop tilts on purpose over the bowl; the transport is counted everywhere
            if self.phase == "feedUser" or not self.scene.spoon_over_bowl():
                if tilt > self.carry_tilt_max:
                    self.carry_tilt_max = tilt
                    self.carry_tilt_at = {"t": round(t, 2), "action": self.phase or "-"}
            if self.phase == "feedUser":
                self.current["max_tilt_deg"] = max(self.current["max_tilt_deg"], tilt)
        if self.robot >= 0:
            d = self.scene.head_clearance(self.robot)
            old = self.current["min_head_clearance_m"]
            self.current["min_head_clearance_m"] = d if old is None else min(old, d)

    def _close(self, t: float) -> None:
        if self.current is None:
            return
        spilled = {b for b in self.in_play - self._in_play() if b not in self.scene.eaten}
        self.current["spilled"] = len(spilled)
        self.current["t_end"] = round(t, 3)
        self.current.pop("_fed", None)
        self.current["max_tilt_deg"] = round(self.current["max_tilt_deg"], 2)
        mc = self.current["min_head_clearance_m"]
        self.current["min_head_clearance_m"] = None if mc is None else round(mc, 4)
        self.bites.append(self.current)
        self.current = None

    def _in_play(self, pts: np.ndarray | None = None) -> set[int]:
        """Pieces in the bowl or on the spoon, not eaten (``pts``: the food's positions now)."""
        pts = self.scene.food_positions() if pts is None else pts
        keep = self.scene.on_spoon(pts) | self.scene.in_bowl(pts)
        return {b for b, k in zip(self.scene.food, keep, strict=True)
                if k and b not in self.scene.eaten}

    def _on_user(self) -> int:
        n = 0
        for b in self.scene.food:
            if b in self.scene.eaten:
                continue
            for u in self.scene.user["bodies"]:
                if p.getContactPoints(b, u, physicsClientId=self.scene.client):
                    n += 1
                    break
        return n

    def summary(self) -> dict[str, Any]:
        self._close(self.scene.time)
        left = int(self.scene.in_bowl(self.scene.food_positions()).sum())
        return {"bites": [dict(b) for b in self.bites],
                "delivered_total": int(sum(b["delivered"] for b in self.bites)),
                "food_on_user": self._on_user(),
                "carry_max_tilt_deg": round(self.carry_tilt_max, 2),
                "carry_max_tilt_at": self.carry_tilt_at,
                "food_start": self.food_start,      # pieces in the bowl when the task began
                "food_left": left,                  # ... and when it ended
                "food_left_in_bowl": left,
                "food_spilled": len(self.scene.food) - len(self.scene.eaten)
                - len(self._in_play()),
                # the state the run leaves the spoon in (e.g. after a stop): level, still
                # carrying its food, still in the hand
                "spoon_tilt_at_end_deg": round(self.scene.tilt_deg(), 2),
                "food_on_spoon_at_end": int(self.scene.on_spoon().sum()),
                "spoon_held_at_end": bool(self.scene.grip is not None
                                          and self.scene.grip.holding)}
