"""What the joint-space planner needs of a collision checker (``plan_joint_path``).

Two implement it: ``PlanningScene`` (pybullet, skills/motion/scene.py) and ``CoalScene``
(coal through pinocchio, skills/motion/coal_scene.py), with the same rules for margins,
allowed contacts, held objects and self-collision.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from skills.motion.margin import Margin
from skills.motion.scene import Collision


class CollisionChecker(Protocol):
    """Collision queries on joint configurations of one robot in one scene."""

    checks: int          # queries so far (a counter the planner reports differences of)

    def collisions(self, q: np.ndarray, allowed: frozenset[str] = ...,
                   margin: float = ..., exact_margin: bool = ...) -> list[Collision]:
        """Contacts at ``q`` closer than ``margin`` (m), the allowed ones left out."""
        ...

    def is_free(self, q: np.ndarray, allowed: frozenset[str] = ...,
                margin: float = ..., exact_margin: bool = ...) -> bool: ...

    def first_collision_on_path(self, path: np.ndarray, allowed: frozenset[str] = ...,
                                resolution: float = ..., margin: Margin = ...,
                                exact_margin: bool = ...) -> tuple[int, Collision] | None:
        """The first segment of ``path`` (and its hit) that collides, densely re-checked."""
        ...
