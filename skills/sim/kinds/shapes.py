"""Shapes in world files: ``{box: [x, y, z]}``, ``{cylinder: {radius, length}}`` or
``{sphere: r}``, placed with ``at`` (m, may be randomised) and ``rpy_deg`` in their frame."""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field, model_validator

from adl_exec.worlds.fields import Problem, Section, draw_all, drawn_vector, problems, vector

GREY = [0.8, 0.8, 0.8, 1.0]


class CylinderSize(Section):
    radius: float = Field(gt=0.0, le=10.0)     # m
    length: float = Field(gt=0.0, le=10.0)     # m, along the shape's z


class ShapeSpec(Section):
    """One primitive: exactly one of ``box``, ``cylinder``, ``sphere``."""

    box: vector(3, gt=0.0, le=10.0) | None = None          # m, full size x y z
    cylinder: CylinderSize | None = None
    sphere: float | None = Field(None, gt=0.0, le=10.0)    # m, radius
    at: drawn_vector(3) = [0.0, 0.0, 0.0]                  # m, centre in the frame
    rpy_deg: vector(3, ge=-360.0, le=360.0) = [0.0, 0.0, 0.0]
    colour: vector(4, ge=0.0, le=1.0) = GREY               # rgba
    collide: bool = True                                   # false: seen, not touched

    @model_validator(mode="after")
    def _one_geometry(self) -> ShapeSpec:
        given = [k for k in ("box", "cylinder", "sphere") if getattr(self, k) is not None]
        if len(given) != 1:
            found = "no geometry" if not given else " and ".join(given)
            raise problems([Problem((), f"a shape with {found}",
                                    "exactly one of box, cylinder, sphere{for}")])
        return self


def to_shape(spec: ShapeSpec, rng: np.random.Generator, rgba: list[float] | None = None):
    """The drawn ``skills.sim.urdf.Shape`` of a shape section."""
    from skills.sim.urdf import Shape

    if spec.box is not None:
        kind, dims = "box", tuple(spec.box)
    elif spec.cylinder is not None:
        kind, dims = "cylinder", (spec.cylinder.radius, spec.cylinder.length)
    else:
        kind, dims = "sphere", (float(spec.sphere or 0.0),)
    at = draw_all(list(spec.at), rng)
    rpy = tuple(math.radians(v) for v in spec.rpy_deg)
    return Shape(kind, dims, (at[0], at[1], at[2]), (rpy[0], rpy[1], rpy[2]),
                 tuple(rgba or spec.colour), collide=spec.collide)
