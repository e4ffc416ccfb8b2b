"""Where the arm was hit: short-lived obstacles in the planning scene.

A contact the planner did not know of (a hand in the way, a door that swung further than
believed) stops the arm; the retreat that follows must not plan straight back through the
same place.  So the contact reflex's hit becomes a sphere obstacle just beyond the contact
point (away from the robot, along the contact normal) for a few seconds of sim time: long
enough to plan the way out around it, short enough that a person who moved their hand does
not block the task for good.
"""

from __future__ import annotations

from typing import Any

import numpy as np

MARK_RADIUS = 0.04        # m: about the size of a hand or a forearm's cross-section
MARK_LIFETIME_S = 2.5     # s of sim time a mark stays in the planning scene (the retreat
#   plans within it; a re-grasp after the retreat home, seconds later, no longer sees it)
PREFIX = "contact:"
CLEARANCE = 0.015         # m: the arm where it stopped stays this clear of its mark
MAX_SHIFT = 0.06          # m: how far out a mark may be pushed to keep that clearance


def mark_contact(motion: Any, point: np.ndarray, normal: np.ndarray, now: float,
                 q_now: np.ndarray | None = None) -> str:
    """Add a sphere touching ``point`` on the far side of the contact (``normal`` points from
    what was hit toward the robot); returns the obstacle's name.  With ``q_now`` the sphere is
    pushed further out along the normal until the arm as it stands is ``CLEARANCE`` m clear
    of it (the retreat must be able to start), up to ``MAX_SHIFT``; else it is dropped."""
    marks: dict[str, float] = motion.contact_marks
    motion.contact_mark_count += 1
    count = motion.contact_mark_count
    name = f"{PREFIX}{count}"
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n) if np.linalg.norm(n) > 1e-9 else np.zeros(3)
    centre = np.asarray(point, float) - n * MARK_RADIUS
    for shift in np.arange(0.0, MAX_SHIFT + 1e-9, 0.005):
        motion.scene.add_sphere(name, centre - n * shift, MARK_RADIUS)
        if q_now is None or not any(c.other == name for c in motion.scene.collisions(
                q_now, margin=CLEARANCE)):
            marks[name] = now + MARK_LIFETIME_S
            return name
    motion.scene.remove(name)
    return ""


def forget_stale_marks(motion: Any, now: float) -> list[str]:
    """Remove the marks whose lifetime is over; returns their names."""
    marks: dict[str, float] = motion.contact_marks
    stale = [name for name, until in marks.items() if now >= until]
    for name in stale:
        motion.scene.remove(name)
        marks.pop(name)
    return stale
