"""A rest configuration that something has moved into: the nearest free one instead.

The arm's home is a tucked posture chosen clear of the closed door; a door opened towards the
robot can swing its handle into it (door seed 126: the hand at home would be 43 mm inside the
handle bar of the door it just opened).  Planning home then fails at the goal, whatever the
path.  A person would stop the arm just beside home; so does ``displace_goal``: the nearest
configuration (max-norm joint distance, sampled in growing boxes) that keeps the free-motion
margin, within ``max_rad`` of the goal.  Self-collision or a goal beyond that is not displaced:
the request fails as before, with the collision named.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skills.motion.scene import Collision, PlanningScene

RADII_RAD = (0.05, 0.1, 0.2, 0.3, 0.45, 0.6)   # growing boxes; 0.6 rad is still "near home"
SAMPLES_PER_RADIUS = 48


@dataclass(frozen=True)
class DisplacedGoal:
    q: np.ndarray            # the free configuration
    blocked_by: Collision    # what occupies the requested one
    offset_rad: float        # max-norm joint distance from the requested configuration

    def __str__(self) -> str:
        return (f"the goal configuration is blocked ({self.blocked_by}); stopping "
                f"{self.offset_rad:.2f} rad from it instead")


def displace_goal(scene: PlanningScene, goal: np.ndarray, lower: np.ndarray,
                  upper: np.ndarray, margin_m: float, rng: np.random.Generator,
                  allowed: frozenset[str] = frozenset(),
                  max_rad: float = RADII_RAD[-1]) -> DisplacedGoal | None:
    """The nearest configuration to ``goal`` with ``margin_m`` (m) of clearance, or None when
    ``goal`` is not in contact with anything (a goal merely inside the margin is the planner's
    business, see ``skills.motion.margin``), is blocked by the robot itself, or has no free
    neighbour within ``max_rad``."""
    goal = np.asarray(goal, float)
    hits = scene.collisions(goal, allowed)
    if not hits or any(h.other == "robot" for h in hits):
        return None
    for radius in (r for r in RADII_RAD if r <= max_rad + 1e-9):
        box = rng.uniform(-radius, radius, size=(SAMPLES_PER_RADIUS, len(goal)))
        cands = np.clip(goal + box, lower, upper)
        order = np.argsort(np.max(np.abs(cands - goal), axis=1))
        for q in cands[order]:
            if scene.is_free(q, allowed, margin_m, True):
                return DisplacedGoal(q, hits[0], float(np.max(np.abs(q - goal))))
    return None
