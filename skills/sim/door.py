"""The door of the door world, in door terms: ``DoorSpec`` (one drawn door), ``door_entity``
(its ``articulated`` entity section, what worlds/door.yaml writes out), ``door_params`` (the
door's parameters read back from such a section, for tests and benchmarks that vary a door) and
``Door`` (a door built from a spec by the articulated kind, with its ground truth).

Simulator side only.  ``Door.measure``, ``Door.true_handle_pose`` and ``Door.true_hinge`` are
ground truth for the evaluator, tests and benchmarks; skills never call them.

Door-local frame (before ``yaw``): origin on the floor at the lateral centre of the door's front
face, x pointing *into* the door (away from the robot), y to the robot's left, z up.  The door
opens towards the robot (it is pulled).  Body = the frame (two posts and a lintel, set 2 cm
behind the door's front face), part ``door`` = the panel on a revolute hinge (positive =
opening), handle ``handle`` = the lever on a revolute joint about the door normal (positive =
free end of the lever goes down).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

from adl_exec.worlds.fields import Randomised, draw

FRAME_SETBACK = 0.02  # m, front face of the frame posts behind the door's front face
FRAME_SIZE = 0.05  # m, square section of the posts and the lintel
FRAME_GAP = 0.005  # m, clearance between the door panel and the frame
FLOOR_GAP = 0.01  # m, clearance under the door panel
HANDLE_DAMPING = 0.03  # N m s / rad
HANDLE_PRELOAD = 0.15  # N m: the return spring is preloaded against the rest stop (beats gravity)
LATCH_TORQUE = 500.0  # N m, how hard the latch holds the door closed
RELATCH_DOOR_DEG = 1.0


@dataclass
class DoorSpec:
    """One sampled door.  All lengths in metres, angles in radians."""

    width: float = 0.80
    height: float = 2.00
    thickness: float = 0.04
    hinge_side: str = "left"  # "left" = +y side as seen from the robot, or "right"
    distance: float = 0.62  # x of the door's front face (at its lateral centre)
    lateral: float = 0.0  # y of the door's centre
    yaw: float = 0.0  # rotation of door + frame about the vertical through (distance, lateral)
    handle_height: float = 1.00
    handle_type: str = "lever"
    handle_length: float = 0.12
    handle_radius: float = 0.011
    handle_standoff: float = 0.06
    handle_inset: float = 0.08
    spring_stiffness: float = 1.5
    max_angle: float = math.radians(60.0)
    latch_threshold: float = math.radians(25.0)
    hinge_friction: float = 0.8
    with_handle: bool = True  # False builds the door without a handle (perception tests)

    @property
    def hinge_sign(self) -> float:
        """+1 when the hinge is on the robot's left (+y), -1 on its right."""
        return 1.0 if self.hinge_side == "left" else -1.0


def _draw(value, rng: np.random.Generator, scale: float = 1.0) -> float:
    """A scalar, or ``{nominal, range}``, drawn as every world kind draws (fields.draw)."""
    if isinstance(value, dict):
        value = Randomised(nominal=float(value["nominal"]), range=float(value.get("range", 0)))
    return draw(value, rng, scale)


def sample_door_spec(cfg: dict, rng: np.random.Generator) -> DoorSpec:
    """Draw one door from the world's ``door:`` section (angles in degrees there)."""
    deg = math.pi / 180.0
    handle = cfg.get("handle", {}) or {}
    hinge_side = str(cfg.get("hinge_side", "left"))
    if hinge_side not in ("left", "right"):
        raise ValueError(f"door.hinge_side must be 'left' or 'right', not {hinge_side!r}")
    handle_type = str(handle.get("type", "lever"))
    if handle_type != "lever":
        raise ValueError(f"door.handle.type {handle_type!r} is not supported (only 'lever')")
    # Draw in a fixed order so a seed always gives the same door.
    return DoorSpec(
        width=_draw(cfg.get("width", 0.80), rng),
        height=_draw(cfg.get("height", 2.00), rng),
        thickness=_draw(cfg.get("thickness", 0.04), rng),
        hinge_side=hinge_side,
        distance=_draw(cfg.get("distance", 0.62), rng),
        lateral=_draw(cfg.get("lateral", 0.0), rng),
        yaw=_draw(cfg.get("yaw_deg", 0.0), rng, deg),
        handle_height=_draw(cfg.get("handle_height", 1.0), rng),
        handle_type=handle_type,
        handle_length=_draw(handle.get("length", 0.12), rng),
        handle_radius=_draw(handle.get("radius", 0.011), rng),
        handle_standoff=_draw(handle.get("standoff", 0.06), rng),
        handle_inset=_draw(handle.get("inset", 0.08), rng),
        spring_stiffness=_draw(handle.get("spring_stiffness", 1.5), rng),
        max_angle=_draw(handle.get("max_angle_deg", 60.0), rng, deg),
        latch_threshold=_draw(handle.get("latch_threshold_deg", 25.0), rng, deg),
        hinge_friction=_draw(cfg.get("hinge_friction", 0.8), rng),
        with_handle=bool(cfg.get("with_handle", True)),
    )


def door_entity(spec: DoorSpec, name: str = "door") -> dict:
    """The ``articulated`` entity section of one drawn door (what worlds/door.yaml writes out):
    the frame as the body, the panel ``door`` on a revolute hinge with friction and a latch,
    the lever ``handle`` on its own spring-loaded revolute joint."""
    w, h, t, s = spec.width, spec.height, spec.thickness, spec.hinge_sign
    fx = FRAME_SETBACK + FRAME_SIZE / 2
    post_h = h + FRAME_GAP + FRAME_SIZE
    post_y = w / 2 + FRAME_GAP + FRAME_SIZE / 2
    frame = [0.92, 0.92, 0.88, 1.0]
    part: dict = {
        "name": "door", "joint": "revolute", "origin": [0.0, s * w / 2, 0.0],
        "axis": [0.0, 0.0, -s], "limits": [0.0, 100.0], "damping": 0.05,
        "friction": spec.hinge_friction, "mass": 8.0,
        "shapes": [{"box": [t, w, h - FLOOR_GAP], "at": [t / 2, -s * w / 2, (FLOOR_GAP + h) / 2],
                    "colour": [0.62, 0.45, 0.30, 1.0]}],
    }
    if spec.with_handle:
        part["latch"] = {"handle": "handle", "release_deg": math.degrees(spec.latch_threshold),
                         "relatch_below": RELATCH_DOOR_DEG, "hold": LATCH_TORQUE}
        part["handles"] = [{
            "name": "handle", "type": spec.handle_type,
            "at": [0.0, -s * (w - spec.handle_inset), spec.handle_height],
            "direction": int(s), "length": spec.handle_length, "radius": spec.handle_radius,
            "standoff": spec.handle_standoff,
            "joint": {"limits_deg": [0.0, math.degrees(spec.max_angle)], "damping": 0.001,
                      "spring": {"stiffness": spec.spring_stiffness, "preload": HANDLE_PRELOAD,
                                 "damping": HANDLE_DAMPING}}}]
    return {
        "kind": "articulated", "name": name,
        "base": {"position": [spec.distance, spec.lateral, 0.0],
                 "yaw_deg": math.degrees(spec.yaw)},
        "body": [{"box": [FRAME_SIZE, FRAME_SIZE, post_h], "at": [fx, post_y, post_h / 2],
                  "colour": frame},
                 {"box": [FRAME_SIZE, FRAME_SIZE, post_h], "at": [fx, -post_y, post_h / 2],
                  "colour": frame},
                 {"box": [FRAME_SIZE, w + 2 * (FRAME_GAP + FRAME_SIZE), FRAME_SIZE],
                  "at": [fx, 0.0, h + FRAME_GAP + FRAME_SIZE / 2], "colour": frame}],
        "parts": [part],
    }


def door_params(section: dict) -> dict:
    """The door parameters (the keys of ``sample_door_spec``, ranges kept) read back from a
    door's ``articulated`` section as ``door_entity`` writes it: for tests and benchmarks that
    vary a door (hinge side, distance) or build it without a world."""
    part = section["parts"][0]
    panel = part["shapes"][0]["box"]
    out = {"distance": section["base"]["position"][0],
           "lateral": section["base"]["position"][1],
           "yaw_deg": section["base"].get("yaw_deg", 0.0),
           "width": panel[1], "thickness": panel[0], "height": panel[2] + FLOOR_GAP,
           "hinge_side": "left" if part["axis"][2] < 0 else "right",
           "hinge_friction": part.get("friction", 0.0),
           "with_handle": bool(part.get("handles"))}
    if part.get("handles"):
        h = part["handles"][0]
        joint = h["joint"]
        out["handle_height"] = h["at"][2]
        out["handle"] = {"type": h["type"], "length": h["length"], "radius": h["radius"],
                         "standoff": h["standoff"], "inset": panel[1] - abs(h["at"][1]),
                         "spring_stiffness": joint["spring"]["stiffness"],
                         "max_angle_deg": joint["limits_deg"][1],
                         "latch_threshold_deg": part["latch"]["release_deg"]}
    return out


class Door:
    """A door built from ``door_entity(spec)`` by the ``articulated`` kind, with its ground
    truth in the door's terms; call ``update()`` once before every physics step."""

    def __init__(self, client: int, spec: DoorSpec) -> None:
        from skills.sim.kinds.articulated import ArticulatedSection
        from skills.sim.kinds.articulated_body import ArticulatedObject
        from skills.sim.kinds.base import BuildContext

        self.client = client
        self.spec = spec
        section = ArticulatedSection.model_validate(door_entity(spec))
        self.object = ArticulatedObject(section, BuildContext(client, np.random.default_rng(0),
                                                              1.0 / 240.0))
        self.body = self.object.body
        self.hinge_joint = self.door_link = self.object.index["door"]
        self.handle_joint = self.handle_link = self.object.index.get("handle", -1)
        quat = p.getQuaternionFromEuler((0.0, 0.0, spec.yaw))
        self._R = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        self._origin = np.array([spec.distance, spec.lateral, 0.0])

    @property
    def latched(self) -> bool:
        return self.object.latched.get("door", True)

    def handle_angle(self) -> float:
        return self.object.joint("handle")[0] if self.spec.with_handle else 0.0

    def door_angle(self) -> float:
        return self.object.joint("door")[0]

    def update(self) -> None:
        """Spring on the handle, latch and friction on the hinge (before each step)."""
        self.object.before_step(0.0)

    def measure(self) -> dict:
        """Ground truth for the evaluator only (the articulated kind's measures)."""
        out = {"handle_angle_deg": 0.0, "handle_max_angle_deg": 0.0, **self.object.measures()}
        out.setdefault("door_unlatched", False)
        return out

    def outward_normal(self) -> np.ndarray:
        """The door panel's front-face normal pointing toward the robot (world frame)."""
        return -self.object.link_pose("door")[1][:, 0]

    def true_handle_pose(self) -> dict:
        """Ground truth: pivot on the lever's rotation axis at the bar's centre line, axis =
        outward door normal (toward the robot), bar_dir from the pivot toward the tip."""
        if not self.spec.with_handle:
            raise ValueError("this door has no handle")
        truth = self.object.handle_truth("handle")
        return {k: truth[k] for k in ("pivot", "axis", "bar_dir", "length", "radius")}

    def true_hinge(self) -> dict:
        """Ground truth: a point on the hinge axis (front-face plane, at handle height), axis up."""
        return door_hinge(self.spec, self._origin, self._R)


def door_hinge(spec: DoorSpec, origin: np.ndarray, R: np.ndarray) -> dict:
    """A point on the hinge axis (front-face plane, at handle height) and the axis (up)."""
    local = np.array([0.0, spec.hinge_sign * spec.width / 2, spec.handle_height])
    return {"point": origin + R @ local, "axis": np.array([0.0, 0.0, 1.0])}
