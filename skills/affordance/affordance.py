"""A transferred affordance: where to take hold of an object and which way to move it, lifted
to the world frame from a retrieved demonstration (world frame, metres, degrees).

Registered as the value type ``Affordance`` (entry-point group ``adl_exec.value_types``).
The motion model comes from the demonstration's own post-contact path, in its object's frame:
``joint`` prismatic (a straight pull or push), revolute (an arc about a hinge; ``hinge`` says
on which side of the face the hinge was *relative to the contact*: ``far`` = the face's edge
farther from the contact, as on every cabinet door held by its handle, ``near`` the other one,
so that it transfers to a mirrored object), or free (a pick: no joint); ``amount`` how far the
demonstration moved it (m or deg).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

VALUE_TYPES: dict[str, str] = {
    "Affordance": "a transferred affordance: contact point, post-contact direction and the "
                  "demonstration's motion model (skills.affordance.affordance.Affordance)",
}


def _r(v: np.ndarray, nd: int = 4) -> list[float]:
    return [round(float(x), nd) for x in np.asarray(v, float).ravel()]


@dataclass
class Affordance:
    """``contact_world`` (3,) m, ``direction_world`` (3,) unit, ``normal_world`` (3,) unit (the
    contact surface's, toward the camera), the 2D versions in the observation's crop
    (``contact_px``, ``direction_px``), the demonstration it came from (``demo_id``, ``task``,
    ``category``) and its motion model (``joint``, ``hinge``, ``amount``); ``scores`` are the
    retrieval's and transfer's figures (for the log and the benchmark)."""

    contact_world: np.ndarray
    direction_world: np.ndarray
    normal_world: np.ndarray
    contact_px: np.ndarray
    direction_px: np.ndarray
    demo_id: str
    task: str
    category: str
    joint: str = "prismatic"
    hinge: str = ""
    amount: float = 0.0
    scores: dict = field(default_factory=dict)

    def to_log(self) -> dict:
        return {"contact_world": _r(self.contact_world), "direction_world":
                _r(self.direction_world), "normal_world": _r(self.normal_world),
                "contact_px": _r(self.contact_px, 1), "direction_px": _r(self.direction_px),
                "demo_id": self.demo_id, "task": self.task, "category": self.category,
                "joint": self.joint, "hinge": self.hinge, "amount": round(self.amount, 4),
                "scores": self.scores}
