"""Where to look from: of the camera's named views, the one that sees a part's face most
squarely where it stands now (a door swung 60 degrees is edge-on to a camera on its hinge
side).  Pointing the head is a motion of the robot: bodies call it, sensors do not."""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.geometry import unit
from skills.perception.articulated_types import PartEstimate

BETTER_BY = 0.15     # a view must face the part this much more squarely to move the head


def facing(view: Any, centre: np.ndarray, normal: np.ndarray) -> float:
    """cos of the angle between the face's normal and the direction to the view's eye."""
    return float(unit(np.asarray(view.position, float) - centre) @ unit(normal))


def choose_view(camera: Any, part: PartEstimate, q: float) -> str:
    """Point the camera at its named view that faces the part's face (at opening ``q``) most
    squarely, when that is clearly better than where it looks from now; its name or ''."""
    views = camera.views()
    if not views:
        return ""
    c, n, _ = part.face_now(q)
    now = facing(camera.current_view(), c, n)
    name, best = max(((k, facing(v, c, n)) for k, v in views.items()), key=lambda kv: kv[1])
    if best > now + BETTER_BY:
        camera.point_at(views[name])
        return name
    return ""
