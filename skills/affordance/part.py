"""The articulated part an affordance points at, with the demonstration's joint.

The transferred contact picks the part: of every part the depth detector finds
(skills/perception/articulated.py: faces and the handles that protrude from them), the one
whose handle is nearest the contact -- a grasp near the 3D contact, as the seed takes the
grasp proposal nearest it.  The joint hypothesis is the demonstration's, not the detector's
rule of thumb (a handle off the face's middle hangs on a door):

* prismatic: along the lifted post-contact direction when it is within ``max_axis_deg`` of
  the face's normal (a drawer runs square to its front; a direction farther off is a bad
  lift, and the face's normal is taken, with the disagreement in the reason);
* revolute: the hinge on the face's vertical edge the demonstration's ``hinge`` names
  relative to the contact (``far`` / ``near``), signed so the handle swings toward the robot.

Either way the compliant motion re-estimates the joint from what the part does
(skills/manipulation/follow.py), so a wrong guess corrects itself.  No simulator truth.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from adl_exec.geometry import unit
from skills.affordance.affordance import Affordance
from skills.perception.articulated_types import PartEstimate

MAX_CONTACT_M = 0.10     # m, a handle farther than this from the contact is not the one meant
MAX_AXIS_DEG = 30.0      # deg, a drawer's axis this far off its face normal is a bad lift


def nearest_part(parts: list[PartEstimate], contact_world: np.ndarray,
                 max_m: float = MAX_CONTACT_M) -> PartEstimate | str:
    """The part whose handle is nearest the contact, or why none is near enough."""
    if not parts:
        return "no part with a handle in view"
    c = np.asarray(contact_world, float)
    dist = [float(np.linalg.norm(np.asarray(e.handle_now()[0]) - c)) for e in parts]
    i = int(np.argmin(dist))
    if dist[i] > max_m:
        return (f"no handle within {max_m * 100:.0f} cm of the transferred contact "
                f"{np.round(c, 3).tolist()}: the nearest of {len(parts)} is "
                f"{dist[i] * 100:.1f} cm away")
    return parts[i]


def with_affordance_joint(part: PartEstimate, aff: Affordance,
                          max_axis_deg: float = MAX_AXIS_DEG) -> tuple[PartEstimate, str]:
    """``part`` with the affordance's joint hypothesis; and a note of what was decided."""
    hypothesis = f"affordance {aff.demo_id}"
    n = unit(np.asarray(part.normal, float))
    if aff.joint == "prismatic":
        d = unit(np.asarray(aff.direction_world, float))
        if d @ n < 0:         # a push (close): the joint's positive sense still opens
            d = -d
        off = float(np.degrees(np.arccos(np.clip(d @ n, -1.0, 1.0))))
        note = f"prismatic along the lifted direction ({off:.1f} deg off the face normal)"
        if off > max_axis_deg:
            d, note = n, (f"prismatic along the face normal: the lifted direction is "
                          f"{off:.1f} deg off it (more than {max_axis_deg:g})")
        return replace(part, joint="prismatic", joint_point=np.asarray(part.handle_centre),
                       joint_axis=d, hypothesis=hypothesis), note
    if aff.joint != "revolute":
        raise ValueError(f"the demonstration {aff.demo_id} moves no joint ({aff.joint}): "
                         f"it is not an articulated part's")
    u = unit(np.asarray(part.u, float))
    v = unit(np.asarray(part.v, float))
    hc = np.asarray(part.handle_centre, float)
    a_contact = float((hc - np.asarray(part.point)) @ u)      # the handle's side of the face
    side = -np.sign(a_contact) if aff.hinge == "far" else np.sign(a_contact)
    if side == 0:
        side = -1.0
    a_hinge = side * 0.5 * part.width
    b_handle = float((hc - np.asarray(part.point)) @ v)
    point = np.asarray(part.point) + a_hinge * u + b_handle * v
    axis = v if np.cross(v, hc - point) @ n > 0 else -v
    note = (f"revolute, hinge on the face's edge {aff.hinge or 'near'} from the handle, as "
            f"demonstrated, at {np.round(point, 3).tolist()}")
    return replace(part, joint="revolute", joint_point=point, joint_axis=unit(axis),
                   hypothesis=hypothesis), note
