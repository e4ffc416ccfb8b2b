"""Sections shared by the generic world kinds: ``physics``, placements, camera views and the
depth-noise model.  The kinds' own schemas live with their builders (skills/sim/kinds/).
"""

from __future__ import annotations

import math

from pydantic import Field, model_validator

from adl_exec.worlds.fields import (
    Problem,
    Section,
    drawn,
    drawn_vector,
    problems,
    unit_direction,
    vector,
)

MIN_UP_ANGLE = 1e-3  # |sin| of the angle between the view and the vertical (image up = world z)


class Physics(Section):
    """The physics engine: step rate, gravity along z, solver iterations, settling."""

    rate_hz: float = Field(240.0, ge=10.0, le=10_000.0)          # physics steps per second
    gravity: float = Field(-9.81, ge=-100.0, le=100.0)           # m/s^2 along world z
    solver_iterations: int | None = Field(None, ge=1, le=1000)   # absent: bullet's own (50)
    settle_s: float = Field(0.0, ge=0.0, le=30.0)   # s stepped once every entity is built


class Limits(Section):
    """How long a task in this world may take before it safe-stops (a slow arm's meal takes
    longer than a fast one's); ``adl-exec run --sim-limit/--wall-limit`` override them."""

    sim_s: float = Field(300.0, gt=0.0, le=86_400.0)     # s of simulated time
    wall_s: float = Field(600.0, gt=0.0, le=86_400.0)    # s of wall-clock time


class Placement(Section):
    """Where an entity stands: position (m, world frame; each coordinate may be randomised)
    and rotation about world z (deg)."""

    position: drawn_vector(3)
    yaw_deg: drawn(ge=-360.0, le=360.0) = 0.0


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

__all__ = ["MIN_UP_ANGLE", "PIXELS", "Noise", "Physics", "Placement", "View", "view_problem"]
