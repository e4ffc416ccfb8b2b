"""Kind ``articulated``: a body plus parts on prismatic or revolute joints, with limits,
damping, friction, springs and latches, and named handles (lever, bar or knob) -- enough for a
door, a drawer, a cabinet, a microwave, written in YAML alone.

Frames: the body's frame is the entity's ``base`` (position, yaw).  A part's frame is its joint
frame: ``origin`` in its parent's frame, no rotation.  By convention an object's front faces
-x (toward a robot standing at smaller x when yaw is 0): handles sit on a part's front face and
stick out along -x; a handle's ``at`` is its foot on that face, in the part's frame.
Angles in YAML are degrees, lengths m, forces N, torques N m.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, model_validator

from adl_exec.worlds.fields import (
    Ident,
    Problem,
    Section,
    drawn,
    drawn_vector,
    high,
    low,
    problems,
    vector,
)
from adl_exec.worlds.kinds import EntitySection, WorldKind
from adl_exec.worlds.sections import Placement
from skills.sim.kinds.shapes import ShapeSpec

BODY = "body"    # the parent name of parts mounted on the body


class Spring(Section):
    """A return spring toward ``rest``: torque (force) = -stiffness (q - rest) - damping qd -
    preload; the preload holds the part against its rest stop (beats gravity)."""

    stiffness: float = Field(ge=0.0, le=1e5)       # N m/rad (revolute) or N/m (prismatic)
    preload: float = Field(0.0, ge=0.0, le=1e4)    # N m or N
    damping: float = Field(0.0, ge=0.0, le=1e4)    # N m s/rad or N s/m
    rest: float = Field(0.0, ge=-360.0, le=360.0)  # deg or m


class Latch(Section):
    """Holds the part at its lower limit until the named handle of this object is turned
    ``release_deg``; catches it again once it is back below ``relatch_below`` (deg or m)
    with the handle released."""

    handle: Ident
    release_deg: drawn(gt=0.0, le=360.0)
    relatch_below: float = Field(1.0, ge=0.0, le=360.0)
    hold: float = Field(500.0, gt=0.0, le=1e5)     # N m or N the latch holds with


class HandleJoint(Section):
    """A handle's own revolute joint about the part's front-face normal (positive: the free
    end of a lever goes down)."""

    limits_deg: vector(2, ge=-360.0, le=360.0) = [0.0, 60.0]
    damping: float = Field(0.001, ge=0.0, le=1e3)  # N m s/rad (the joint's own)
    spring: Spring | None = None


HandleType = Literal["lever", "bar", "knob"]


class HandleTypes(Section):
    """A handle type drawn per seed: one of the listed, with equal chances."""

    one_of: list[HandleType] = Field(min_length=1, max_length=3)


class Either(Section):
    """A yes/no drawn per seed: one of the listed, with equal chances (``[false, true]``)."""

    one_of: list[bool] = Field(min_length=1, max_length=2)


class Handle(Section):
    """A named handle on a part: a ``lever`` (a bar from a pivot, free end toward
    ``direction`` along the part's y), a ``bar`` (a grab bar on two posts, along ``along``)
    or a ``knob`` (a ball on a stem); ``type`` may be drawn (``{one_of: [bar, knob]}``)."""

    name: Ident
    type: HandleType | HandleTypes
    at: drawn_vector(3)                                # m, foot on the part's front face
    direction: Literal[-1, 1] = 1                      # lever: free end toward +y or -y
    along: Literal["y", "z"] = "z"                     # bar: horizontal (y) or vertical (z)
    length: drawn(gt=0.0, le=1.0) = 0.12               # m, lever or bar length
    radius: drawn(gt=0.0, le=0.1) = 0.011              # m, bar or knob radius
    standoff: drawn(gt=0.0, le=0.5) = 0.06             # m, face to the bar's (knob's) centre
    friction: float = Field(1.0, ge=0.0, le=10.0)      # lateral friction of the handle
    colour: vector(4, ge=0.0, le=1.0) = [0.75, 0.75, 0.78, 1.0]
    joint: HandleJoint | None = None                   # none: fixed to the part


class Part(Section):
    """A moving part: a door leaf, a drawer, a lid, on a joint to the body or another part."""

    name: Ident
    parent: Ident = BODY
    joint: Literal["revolute", "prismatic"]
    origin: drawn_vector(3) = [0.0, 0.0, 0.0]          # m, joint in the parent's frame
    axis: vector(3, ge=-1.0, le=1.0)                   # joint axis in the parent's frame
    limits: vector(2, ge=-360.0, le=360.0)             # deg (revolute) or m (prismatic)
    initial: drawn(ge=-360.0, le=360.0) = 0.0          # deg or m: where the part starts
    damping: float = Field(0.0, ge=0.0, le=1e4)        # the joint's viscous damping
    friction: drawn(ge=0.0, le=1e4) = 0.0              # N m or N the joint resists with
    spring: Spring | None = None
    latch: Latch | None = None
    mass: float = Field(1.0, gt=0.0, le=1000.0)        # kg
    shapes: list[ShapeSpec] = Field(min_length=1, max_length=50)
    handles: list[Handle] = Field([], max_length=10)

    @model_validator(mode="after")
    def _limits(self) -> Part:
        found: list[Problem] = []
        if not self.limits[0] < self.limits[1]:
            found.append(Problem(("limits",), f"limits {self.limits}", "[lower, upper] with "
                                 "lower < upper"))
        if not self.limits[0] <= low(self.initial) <= high(self.initial) <= self.limits[1]:
            found.append(Problem(("initial",), f"initial {low(self.initial):g} to "
                                 f"{high(self.initial):g}", f"every draw within the limits "
                                 f"{self.limits}"))
        if sum(v * v for v in self.axis) < 1e-6:
            found.append(Problem(("axis",), "a zero axis", "a direction"))
        for i, h in enumerate(self.handles):
            if h.joint and not h.joint.limits_deg[0] < h.joint.limits_deg[1]:
                found.append(Problem(("handles", i, "joint", "limits_deg"),
                                     f"limits {h.joint.limits_deg}", "lower < upper"))
        if found:
            raise problems(found)
        return self


class ArticulatedSection(EntitySection):
    """An articulated object (see the module docstring)."""

    base: Placement
    fixed: bool = True                                 # the body is fixed to the world
    body_mass: float = Field(20.0, gt=0.0, le=1e4)     # kg
    scale: drawn(gt=0.2, le=5.0) = 1.0                 # every length but the handles' sizes
    mirror: bool | Either = False                      # mirrored left-right (y -> -y): the
    #                                                    other hinge side
    body: list[ShapeSpec] = Field(min_length=1, max_length=50)
    parts: list[Part] = Field([], max_length=20)

    @model_validator(mode="after")
    def _names(self) -> ArticulatedSection:
        found: list[Problem] = []
        known = {BODY}
        handles: dict[str, HandleJoint | None] = {}
        for i, part in enumerate(self.parts):
            if part.parent not in known:
                found.append(Problem(("parts", i, "parent"), f"parent {part.parent!r}",
                                     f"'{BODY}' or a part listed before {part.name}"))
            for j, h in enumerate(part.handles):
                if h.name in known or h.name in handles or h.name == part.name:
                    found.append(Problem(("parts", i, "handles", j, "name"),
                                         f"a second {h.name!r}", "a name of its own"))
                handles[h.name] = h.joint
            if part.name in known or part.name in handles:
                found.append(Problem(("parts", i, "name"), f"a second {part.name!r}",
                                     "a name of its own"))
            known.add(part.name)
        for i, part in enumerate(self.parts):
            latch = part.latch
            if latch is None:
                continue
            if latch.handle not in handles or handles[latch.handle] is None:
                found.append(Problem(("parts", i, "latch", "handle"), f"handle {latch.handle!r}",
                                     "a handle of this object on a joint of its own"))
                continue
            joint = handles[latch.handle]
            assert joint is not None
            top = joint.limits_deg[1]
            most = high(latch.release_deg)
            if not most < top:
                found.append(Problem(("parts", i, "latch", "release_deg"),
                                     f"release_deg {most:g} not below the handle's upper "
                                     f"limit {top:g}", "a latch the handle can release"))
        if found:
            raise problems(found)
        return self


def build(section: ArticulatedSection, ctx: Any) -> Any:
    from skills.sim.kinds.articulated_body import ArticulatedObject

    return ArticulatedObject(section, ctx)


KIND = WorldKind("articulated", ArticulatedSection, "skills.sim.kinds.articulated:build",
                 doc="a body with parts on revolute/prismatic joints, springs, latches, handles")
