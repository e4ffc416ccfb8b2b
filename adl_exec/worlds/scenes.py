"""The scene sections a world may build: ``door`` (skills/sim/door.py) or ``feeding``
(skills/sim/feeding.py).

Every key the builders read is here with the builder's own default (``cfg.get(key, default)``),
even where the shipped worlds set another value.  Numbers the builders draw per seed
(``_draw``) are ``drawn(...)``: a plain number or ``{nominal, range}``, bounded over the whole
interval; rules between keys hold for every draw (e.g. the latch releases before the lever's
stop whatever the seed).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from adl_exec.worlds.fields import Problem, Randomised, Section, drawn, high, low, problems, vector


def _fmt(value: float | Randomised) -> str:
    return f"{value:g}" if not isinstance(value, Randomised) else \
        f"{value.nominal:g} +- {value.range:g}"


# ---------------------------------------------------------------------------------- door
class Handle(Section):
    """The lever handle: bar size, pivot placement, return spring and latch."""

    type: Literal["lever"] = "lever"
    length: drawn(gt=0.0, le=0.5) = 0.12                 # m, bar length from the pivot
    radius: drawn(gt=0.0, le=0.05) = 0.011               # m, bar radius
    standoff: drawn(gt=0.0, le=0.3) = 0.06               # m, door face to the bar's centre
    inset: drawn(gt=0.0, le=1.0) = 0.08                  # m, pivot from the door's free edge
    spring_stiffness: drawn(ge=0.0, le=100.0) = 1.5      # N m / rad
    max_angle_deg: drawn(gt=0.0, le=90.0) = 60.0         # the lever's stop
    latch_threshold_deg: drawn(gt=0.0, le=90.0) = 25.0   # the latch releases from here

    @model_validator(mode="after")
    def _reachable_latch(self) -> Handle:
        found: list[Problem] = []
        if not high(self.latch_threshold_deg) < low(self.max_angle_deg):
            found.append(Problem(("latch_threshold_deg",),
                                 f"latch_threshold_deg {_fmt(self.latch_threshold_deg)} not "
                                 f"below max_angle_deg {_fmt(self.max_angle_deg)}",
                                 "a latch that releases before the lever's stop, for every draw"))
        if not high(self.radius) < low(self.standoff):
            found.append(Problem(("radius",), f"radius {_fmt(self.radius)} not below standoff "
                                 f"{_fmt(self.standoff)}", "a bar clear of the door's face"))
        if found:
            raise problems(found)
        return self


class Door(Section):
    """A hinged door in a frame, pulled open toward the robot (skills/sim/door.py DoorSpec)."""

    width: drawn(gt=0.0, le=3.0) = 0.80                  # m
    height: drawn(gt=0.0, le=4.0) = 2.00                 # m
    thickness: drawn(gt=0.0, le=0.3) = 0.04              # m
    hinge_side: Literal["left", "right"] = "left"        # as seen from the robot (left = +y)
    distance: drawn(gt=0.0, le=5.0) = 0.62               # m, base to the front face along x
    lateral: drawn(ge=-5.0, le=5.0) = 0.0                # m, door centre along y
    yaw_deg: drawn(ge=-90.0, le=90.0) = 0.0              # about the vertical
    handle_height: drawn(gt=0.0, le=4.0) = 1.00          # m above the floor
    handle: Handle = Handle()
    hinge_friction: drawn(ge=0.0, le=100.0) = 0.8        # N m once unlatched
    with_handle: bool = True                             # False: a door without its lever

    @model_validator(mode="after")
    def _handle_on_the_door(self) -> Door:
        found: list[Problem] = []
        if not high(self.handle_height) < low(self.height):
            found.append(Problem(("handle_height",), f"handle_height {_fmt(self.handle_height)}"
                                 f" not below the door's height {_fmt(self.height)}",
                                 "a handle on the door, for every draw"))
        reach = high(self.handle.inset) + high(self.handle.length)
        if self.with_handle and not reach < low(self.width):
            found.append(Problem(("handle", "inset"), f"handle inset + length up to {reach:g} m "
                                 f"on a door {_fmt(self.width)} m wide",
                                 "a lever that fits across the door, for every draw"))
        if found:
            raise problems(found)
        return self


# ---------------------------------------------------------------------------------- feeding
FOOD_SPREAD = 0.6     # skills/sim/feeding.py: food is poured in a column 0.6 of the rim wide
FOOD_PITCH = 2.05     # ... on a grid of 2.05 piece radii; one layer must hold a piece
MAX_FOOD = 1000       # pieces: each is a rigid body stepped by the simulator
MAX_DISTRACTORS = 20


class Table(Section):
    """A table top on four legs; the bowl stands on it."""

    centre: vector(2) = [0.65, 0.0]                      # m, x y
    size: vector(2, gt=0.15, le=5.0) = [0.8, 1.2]        # m; legs sit 5 cm in from the edges
    height: float = Field(0.72, gt=0.05, le=2.0)         # m, the top's surface


class Bowl(Section):
    """The bowl's base centre on the table and its size (drawn per seed)."""

    x: drawn(ge=-5.0, le=5.0)
    y: drawn(ge=-5.0, le=5.0)
    radius: drawn(ge=0.03, le=0.2) = 0.075               # m, rim radius
    height: drawn(ge=0.015, le=0.2) = 0.05               # m (the wall is 6 mm thick)


class Food(Section):
    """The food: ``count`` free rigid spheres poured into the bowl."""

    count: int = Field(90, ge=0, le=MAX_FOOD)
    radius: float = Field(0.006, ge=0.003, le=0.02)      # m
    mass: float = Field(0.0015, gt=0.0, le=0.1)          # kg per piece


class Spoon(Section):
    """The spoon leaning in the bowl; its handle points along ``azimuth_deg``."""

    azimuth_deg: drawn(ge=-360.0, le=360.0) = 200.0      # bowl centre -> handle end
    handle_length: drawn(ge=0.05, le=0.3) = 0.13         # m, more than the 3.5 cm neck
    handle_radius: drawn(gt=0.0, le=0.02) = 0.0055       # m


class Distractor(Section):
    """A pen or a marker lying on the table."""

    kind: Literal["pen", "marker"] = "pen"
    length: drawn(gt=0.0, le=0.5) = 0.14                 # m


class MouthRegion(Section):
    """The box in front of the lips where the spoon delivers the bite (m)."""

    depth: float = Field(0.06, gt=0.0, le=0.3)
    half_width: float = Field(0.03, gt=0.0, le=0.3)
    half_height: float = Field(0.025, gt=0.0, le=0.3)


class User(Section):
    """The seated user: head pose (drawn per seed), head size, mouth region and behaviour."""

    head_x: drawn(ge=-5.0, le=5.0)                       # m, head centre
    head_y: drawn(ge=-5.0, le=5.0)
    mouth_height: drawn(gt=0.0, le=3.0)                  # m above the floor
    mouth_below_centre: float = Field(0.035, ge=0.0, le=0.2)   # m, mouth below head centre
    face_yaw_deg: drawn(ge=-360.0, le=360.0) = -90.0     # the direction the face looks
    head_radius: float = Field(0.09, gt=0.035, le=0.3)   # m; the lips sit 3.5 cm below centre
    mouth_region: MouthRegion = MouthRegion()
    bite_delay_s: float = Field(0.8, ge=0.0, le=60.0)    # s the spoon rests before the bite
    done_delay_s: float = Field(1.0, ge=0.0, le=60.0)    # s from the bite to "done"
    says_done: bool = True


class Feeding(Section):
    """The feeding scene: table, bowl of food, spoon, distractors and the user."""

    table: Table = Table()
    bowl: Bowl
    food: Food = Food()
    spoon: Spoon = Spoon()
    distractors: list[Distractor] = Field([], max_length=MAX_DISTRACTORS)
    user: User

    @model_validator(mode="after")
    def _bowl_holds_food_on_the_table(self) -> Feeding:
        found: list[Problem] = []
        rim = high(self.bowl.radius)
        for axis, i, value in (("x", 0, self.bowl.x), ("y", 1, self.bowl.y)):
            edge_lo = self.table.centre[i] - self.table.size[i] / 2
            edge_hi = self.table.centre[i] + self.table.size[i] / 2
            if low(value) - rim < edge_lo or high(value) + rim > edge_hi:
                found.append(Problem(("bowl", axis), f"bowl {axis} {_fmt(value)} with a rim of "
                                     f"{rim:g} m", f"a bowl on the table top ({edge_lo:g} to "
                                     f"{edge_hi:g} m along {axis}), for every draw"))
        widest = FOOD_SPREAD * low(self.bowl.radius) / (1.0 + FOOD_PITCH)
        if self.food.count > 0 and self.food.radius > widest:
            found.append(Problem(("food", "radius"), f"food radius {self.food.radius:g} m",
                                 f"at most {widest:.4f} m, so a layer of food fits the "
                                 "smallest bowl drawn"))
        if found:
            raise problems(found)
        return self
