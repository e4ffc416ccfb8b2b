"""World sections every world has: ``physics``, ``robot`` and ``camera``.

Defaults are the ones the pybullet builders use when a key is absent (skills/sim/backend.py,
skills/sim/camera.py), so a world validated here is the world that gets built.
"""

from __future__ import annotations

import difflib
import math
from typing import Literal

from pydantic import Field, model_validator

from adl_exec.worlds.fields import (
    Ident,
    Name,
    Problem,
    Section,
    problems,
    unit_direction,
    vector,
)

# Joint position limits (rad) per robot model, from pybullet_data's franka_panda/panda.urdf
# (the model SimRobot loads); a named configuration must have one value per joint, inside them.
JOINT_LIMITS: dict[str, tuple[tuple[float, float], ...]] = {
    "franka_panda": ((-2.9671, 2.9671), (-1.8326, 1.8326), (-2.9671, 2.9671), (-3.1416, 0.0),
                     (-2.9671, 2.9671), (-0.0873, 3.8223), (-2.9671, 2.9671)),
}
LIMIT_SLACK = 1e-6   # rad: a value written with the limit's own digits is inside it
START_CONFIG = "home"  # skills/sim/backend.py starts the arm at this named configuration
MIN_UP_ANGLE = 1e-3  # |sin| of the angle between the view and the vertical (image up = world z)


class Physics(Section):
    """The physics engine: step rate, gravity along z, solver iterations."""

    rate_hz: float = Field(240.0, ge=10.0, le=10_000.0)          # physics steps per second
    gravity: float = Field(-9.81, ge=-100.0, le=100.0)           # m/s^2 along world z
    solver_iterations: int | None = Field(None, ge=1, le=1000)   # absent: bullet's own (50)


class Base(Section):
    """Where the robot's base stands in the world."""

    position: vector(3)                                  # m
    yaw_deg: float = Field(0.0, ge=-360.0, le=360.0)     # about world z


class Pedestal(Section):
    """A box under the base (absent or without ``size``: no pedestal)."""

    size: vector(3, gt=0.0, le=5.0) | None = None        # m, x y z


class Robot(Section):
    """The arm: its model, base, pedestal and named joint configurations (rad)."""

    model: Literal["franka_panda"]
    base: Base
    pedestal: Pedestal | None = None
    named_configs: dict[Ident, list[float]]      # rad, one value per joint

    @model_validator(mode="after")
    def _configs_fit_the_arm(self) -> Robot:
        limits = JOINT_LIMITS[self.model]
        found: list[Problem] = []
        if START_CONFIG not in self.named_configs:   # the backend starts the arm there
            close = difflib.get_close_matches(START_CONFIG, list(self.named_configs), 1, 0.6)
            at = ("named_configs", close[0]) if close else ("named_configs",)
            found.append(Problem(at, f"named configs without '{START_CONFIG}'",
                                 f"a '{START_CONFIG}' configuration: the arm starts there",
                                 f"did you mean '{START_CONFIG}'?" if close else ""))
        for name, q in self.named_configs.items():
            if len(q) != len(limits):
                found.append(Problem(("named_configs", name),
                                     f"a configuration of {len(q)} joint value(s)",
                                     f"{len(limits)} values, one per joint of {self.model}"))
                continue
            for j, (v, (lo, hi)) in enumerate(zip(q, limits, strict=True)):
                if not lo - LIMIT_SLACK <= v <= hi + LIMIT_SLACK:
                    found.append(Problem(("named_configs", name, j), f"{v:g} rad for joint {j + 1}",
                                         f"a value in [{lo:g}, {hi:g}] (the joint's limits)"))
        if found:
            raise problems(found)
        return self


class View(Section):
    """A camera pose: where it sits and the point it looks at (m, world frame)."""

    position: vector(3)
    look_at: vector(3)

    @model_validator(mode="after")
    def _can_look(self) -> View:
        problem = view_problem(self.position, self.look_at)
        if problem:
            raise problems([problem])
        return self


def view_problem(position: list[float], look_at: list[float]) -> Problem | None:
    """Why a camera at ``position`` cannot look at ``look_at`` (None when it can): the two
    coincide, or the view is vertical (the image's up is world z; skills/sim/camera.py)."""
    d = unit_direction(position, look_at)
    if d is None:
        return Problem(("look_at",), "look_at at the camera's position",
                       "a point at least 1 mm away from position")
    if math.hypot(d[0], d[1]) < MIN_UP_ANGLE:
        return Problem(("look_at",), "a view straight up or down",
                       "a look_at not vertically above or below position")
    return None


class Noise(Section):
    """The structured-light depth noise model (skills/sim/camera.py ``NOISE_DEFAULTS``).

    An empty section is an ideal sensor there; a non-empty one fills the keys it leaves out
    with these defaults."""

    depth_sigma_at_1m: float = Field(0.0015, ge=0.0, le=0.1)    # m, grows with z^2
    depth_quantum_at_1m: float = Field(0.001, ge=0.0, le=0.1)   # m, grows with z^2
    dropout_edge_px: int = Field(1, ge=0, le=50)
    baseline_m: float = Field(-0.075, ge=-0.5, le=0.5)          # projector along camera x
    grazing_start_deg: float = Field(70.0, ge=0.0, le=90.0)
    grazing_max_deg: float = Field(84.0, ge=0.0, le=90.0)

    @model_validator(mode="after")
    def _grazing_order(self) -> Noise:
        if self.grazing_start_deg > self.grazing_max_deg:
            raise problems([Problem(("grazing_start_deg",),
                                    f"grazing_start_deg {self.grazing_start_deg:g} beyond "
                                    f"grazing_max_deg {self.grazing_max_deg:g}",
                                    "grazing_start_deg <= grazing_max_deg")])
        return self


PIXELS = {"ge": 16, "le": 4096}


class Camera(Section):
    """The head RGB-D camera: image size, field of view, pose, depth range, views and noise."""

    name: Name = "camera"
    model: Literal["primesense"] = "primesense"
    width: int = Field(ge=PIXELS["ge"], le=PIXELS["le"])         # px
    height: int = Field(ge=PIXELS["ge"], le=PIXELS["le"])        # px
    vertical_fov_deg: float = Field(45.0, gt=0.0, lt=180.0)
    position: vector(3) = [0.0, 0.0, 1.0]
    look_at: vector(3) = [1.0, 0.0, 1.0]
    near: float = Field(0.3, gt=0.0, le=100.0)                   # m, depth range
    far: float = Field(4.0, gt=0.0, le=1000.0)
    views: dict[Ident, View] = {}                                # named poses for lookAt
    noise: Noise | None = None

    @model_validator(mode="after")
    def _consistent(self) -> Camera:
        found: list[Problem] = []
        if not self.near < self.far:
            found.append(Problem(("far",), f"far {self.far:g} not beyond near {self.near:g}",
                                 "near < far"))
        problem = view_problem(self.position, self.look_at)
        if problem:
            found.append(problem)
        if found:
            raise problems(found)
        return self


__all__ = ["JOINT_LIMITS", "Camera", "Noise", "Physics", "Robot", "View"]
