"""An articulated object built in pybullet from its ``articulated`` section: the URDF (one link
per part and per handle), joint motors off, and per step the springs, latches and friction.

Simulator side only: ``measures`` (joint travel, latch state) goes to the evaluator;
``handle_truth``/``part_axis`` are ground truth for tests and benchmarks, never for skills.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pybullet as p

from adl_exec.worlds.fields import draw, draw_all
from skills.sim.kinds.articulated import (
    BODY,
    ArticulatedSection,
    Either,
    Handle,
    HandleTypes,
    Part,
    Spring,
)
from skills.sim.kinds.base import Entity, draw_placement
from skills.sim.kinds.shapes import to_shape
from skills.sim.urdf import Inertial, Joint, Link, Robot, Shape, free_joints, inertial_of, load

ROSETTE_RADIUS = 0.028     # m, the plate under a lever or a knob
ROSETTE_THICKNESS = 0.008  # m
LEVER_MASS = 0.2           # kg, a handle link
DEG = math.pi / 180.0
REST_SPEED = {"prismatic": 0.005, "revolute": 0.01}   # m/s, rad/s: slower counts as still
REST_FOR_S = 0.5                                      # s still before a part is at rest


def pick(value: object, rng: np.random.Generator) -> object:
    """A value as written, or one of a ``one_of`` list drawn with equal chances."""
    if isinstance(value, HandleTypes | Either):
        options = list(value.one_of)
        return options[int(rng.integers(len(options)))] if len(options) > 1 else options[0]
    return value


class Placer:
    """Scales and mirrors (y -> -y) the object's lengths, shapes and joint axes."""

    def __init__(self, scale: float, mirror: bool) -> None:
        self.scale, self.mirror = scale, mirror

    def point(self, xyz: list[float], scaled: bool = True) -> tuple[float, float, float]:
        k = self.scale if scaled else 1.0
        return (xyz[0] * k, -xyz[1] * k if self.mirror else xyz[1] * k, xyz[2] * k)

    def shape(self, s: Shape) -> Shape:
        k = self.scale
        r, pitch, yaw = s.rpy
        return replace(s, dims=tuple(d * k for d in s.dims), xyz=self.point(list(s.xyz)),
                       rpy=(-r, pitch, -yaw) if self.mirror else s.rpy)

    def axis(self, a: np.ndarray, revolute: bool) -> np.ndarray:
        """A mirrored prismatic axis is a vector; a revolute one a rotation axis."""
        if not self.mirror:
            return a
        return np.array([-a[0], a[1], -a[2]]) if revolute else np.array([a[0], -a[1], a[2]])


@dataclass
class HandleGeom:
    """A drawn handle: its type and sizes (m), the free end's direction along the part's y."""

    name: str
    type: str
    length: float
    radius: float
    standoff: float
    direction: int
    along: str


def handle_shapes(h: HandleGeom, rgba: tuple[float, ...]) -> tuple[list[Shape], Inertial]:
    """The handle's shapes in its frame (origin on the face, x into the part) and inertia."""
    r, L, so = h.radius, h.length, h.standoff
    half_pi = math.pi / 2
    rosette = Shape("cylinder", (ROSETTE_RADIUS, ROSETTE_THICKNESS),
                    (-ROSETTE_THICKNESS / 2, 0, 0), (0, half_pi, 0), rgba)
    if h.type == "lever":
        stem_len = so + r
        shapes = [rosette,
                  Shape("cylinder", (max(0.012, r + 0.002), stem_len), (-stem_len / 2, 0, 0),
                        (0, half_pi, 0), rgba),
                  Shape("cylinder", (r, L), (-so, h.direction * L / 2, 0), (half_pi, 0, 0),
                        rgba)]
        return shapes, Inertial(LEVER_MASS, (-so, h.direction * 0.35 * L, 0),
                                (3e-4, 1e-4, 3e-4))
    if h.type == "knob":
        stem_len = so - 0.6 * r
        shapes = [rosette,
                  Shape("cylinder", (0.011, stem_len), (-stem_len / 2, 0, 0), (0, half_pi, 0),
                        rgba),
                  Shape("sphere", (r,), (-so, 0, 0), (0, 0, 0), rgba)]
        return shapes, inertial_of(shapes, LEVER_MASS)
    # a bar on two posts
    k = 1 if h.along == "y" else 2
    shapes = []
    for sign in (-1, 1):
        xyz = [-so / 2, 0.0, 0.0]
        xyz[k] = sign * L / 2
        shapes.append(Shape("cylinder", (0.6 * r, so), (xyz[0], xyz[1], xyz[2]),
                            (0, half_pi, 0), rgba))
    bar_rpy = (half_pi, 0, 0) if h.along == "y" else (0, 0, 0)
    shapes.append(Shape("cylinder", (r, L + 2 * r), (-so, 0, 0), bar_rpy, rgba))
    return shapes, inertial_of(shapes, LEVER_MASS)


class ArticulatedObject(Entity):
    """The built object; ``before_step`` applies springs, latches and friction."""

    kind = "articulated"

    def __init__(self, section: ArticulatedSection, ctx: Any) -> None:
        super().__init__(section.name)
        self.client = ctx.client
        self.section = section
        rng = ctx.rng
        self.pose = draw_placement(section.base, rng)      # x, y, z, then yaw
        self.scale = draw(section.scale, rng)
        self.mirrored = bool(pick(section.mirror, rng))
        place = self.place = Placer(self.scale, self.mirrored)
        body_shapes = [place.shape(to_shape(s, rng)) for s in section.body]
        robot = Robot(section.name, [Link(BODY, body_shapes,
                                          inertial_of(body_shapes, section.body_mass))])
        self.parts: dict[str, Part] = {}
        self.handles: dict[str, HandleGeom] = {}
        self.handle_part: dict[str, str] = {}
        self.friction: dict[str, float] = {}
        self.release: dict[str, float] = {}
        self.axis_local: dict[str, np.ndarray] = {}
        self.limits: dict[str, tuple[float, float]] = {}
        self.initial: dict[str, float] = {}
        for part in section.parts:                     # parts in order, each then its handles
            origin = place.point(draw_all(list(part.origin), rng))
            self.friction[part.name] = draw(part.friction, rng)
            shapes = [place.shape(to_shape(s, rng)) for s in part.shapes]
            revolute = part.joint == "revolute"
            unit = DEG if revolute else self.scale
            lo, hi = (v * unit for v in part.limits)
            self.limits[part.name] = (lo, hi)
            self.initial[part.name] = draw(part.initial, rng, unit)
            axis = place.axis(np.asarray(part.axis, float) / np.linalg.norm(part.axis), revolute)
            self.axis_local[part.name] = axis
            robot.links.append(Link(part.name, shapes, inertial_of(shapes, part.mass)))
            robot.joints.append(Joint(f"{part.name}_joint", part.joint, part.parent, part.name,
                                      (origin[0], origin[1], origin[2]),
                                      (axis[0], axis[1], axis[2]), lo, hi, damping=part.damping))
            if part.latch is not None:
                self.release[part.name] = draw(part.latch.release_deg, rng, DEG)
            self.parts[part.name] = part
            for h in part.handles:
                at = place.point(draw_all(list(h.at), rng))
                robot.links.append(self._handle_link(h, rng))
                g = self.handles[h.name]
                if h.joint is None:
                    robot.joints.append(Joint(f"{h.name}_joint", "fixed", part.name, h.name,
                                              (at[0], at[1], at[2])))
                else:
                    lo_h, hi_h = (v * DEG for v in h.joint.limits_deg)
                    robot.joints.append(Joint(f"{h.name}_joint", "revolute", part.name, h.name,
                                              (at[0], at[1], at[2]),
                                              (-float(g.direction), 0.0, 0.0), lo_h, hi_h,
                                              effort=100.0, velocity=20.0,
                                              damping=h.joint.damping))
                self.handle_part[h.name] = part.name
        self.body = load(self.client, robot, self.pose.position, self.pose.quat, section.fixed)
        self.index = {p.getJointInfo(self.body, j, physicsClientId=self.client)[12].decode(): j
                      for j in range(p.getNumJoints(self.body, physicsClientId=self.client))}
        free_joints(self.client, self.body)
        for name, q0 in self.initial.items():
            p.resetJointState(self.body, self.index[name], q0, 0.0, physicsClientId=self.client)
        self.still_since: dict[str, float] = {name: 0.0 for name in self.parts}
        self.t = 0.0
        for part in section.parts:
            for h in part.handles:
                p.changeDynamics(self.body, self.index[h.name], lateralFriction=h.friction,
                                 physicsClientId=self.client)
        self.latched = {name: True for name in self.release}
        self.max_q: dict[str, float] = {}
        self.before_step(0.0)
        self.handles_start = {h: self._start_truth(h) for h in self.handles}

    def _start_truth(self, name: str) -> dict[str, Any]:
        """A handle where the object was built: its grip centre and the direction it leaves
        in when its part opens (a drawer's axis, a door's swing at the handle), world frame;
        the benchmark's truth for a transferred contact and direction."""
        t = self.handle_truth(name)
        part = self.handle_part[name]
        ax = self.part_axis(part)
        if self.parts[part].joint == "revolute":
            lever = t["pivot"] - ax["point"]
            lever -= (lever @ ax["axis"]) * ax["axis"]
            leave = np.cross(ax["axis"], lever)
        else:
            leave = ax["axis"]
        leave = leave / max(float(np.linalg.norm(leave)), 1e-9)
        return {"part": part, "joint": self.parts[part].joint,
                "centre": [round(float(x), 4) for x in t["pivot"]],
                "open_dir": [round(float(x), 4) for x in leave]}

    def _handle_link(self, h: Handle, rng: np.random.Generator) -> Link:
        kind = str(pick(h.type, rng))
        direction = -h.direction if self.mirrored else h.direction
        g = HandleGeom(h.name, kind, draw(h.length, rng), draw(h.radius, rng),
                       draw(h.standoff, rng), direction, h.along)
        self.handles[h.name] = g
        shapes, inertial = handle_shapes(g, tuple(h.colour))
        return Link(h.name, shapes, inertial, friction=h.friction)

    # ------------------------------------------------------------------ simulation
    def joint(self, name: str) -> tuple[float, float]:
        """Position (rad or m) and velocity of the joint of part or handle ``name``."""
        pos, vel = p.getJointState(self.body, self.index[name], physicsClientId=self.client)[:2]
        return float(pos), float(vel)

    def _spring(self, name: str, spring: Spring, revolute: bool) -> None:
        q, qd = self.joint(name)
        rest = spring.rest * (DEG if revolute else 1.0)
        tau = -spring.stiffness * (q - rest) - spring.damping * qd - spring.preload
        p.setJointMotorControl2(self.body, self.index[name], p.TORQUE_CONTROL, force=tau,
                                physicsClientId=self.client)

    def before_step(self, t: float) -> None:
        """Springs on parts and handles, then latches and friction on the parts."""
        c = self.client
        for part in self.parts.values():
            for h in part.handles:
                if h.joint is None:
                    continue
                q = self.joint(h.name)[0]
                self.max_q[h.name] = max(self.max_q.get(h.name, q), q)
                if h.joint.spring is not None:
                    self._spring(h.name, h.joint.spring, True)
        self.t = t
        for name, part in self.parts.items():
            q, qd = self.joint(name)
            if abs(qd) > REST_SPEED[part.joint]:
                self.still_since[name] = t
            self.max_q[name] = max(self.max_q.get(name, q), q)
            if part.spring is not None:
                self._spring(name, part.spring, part.joint == "revolute")
                continue
            if part.latch is not None:
                self._latch(name, part, q)
            if part.latch is not None and self.latched[name]:
                lower = self.limits[name][0]
                p.setJointMotorControl2(self.body, self.index[name], p.POSITION_CONTROL,
                                        targetPosition=lower, targetVelocity=0.0,
                                        force=part.latch.hold, physicsClientId=c)
            else:
                p.setJointMotorControl2(self.body, self.index[name], p.VELOCITY_CONTROL,
                                        targetVelocity=0.0, force=self.friction[name],
                                        physicsClientId=c)

    def _relatch_at(self, part: Part) -> float:
        assert part.latch is not None
        return part.latch.relatch_below * (DEG if part.joint == "revolute" else self.scale)

    def _latch(self, name: str, part: Part, q: float) -> None:
        assert part.latch is not None
        handle = self.joint(part.latch.handle)[0]
        release = self.release[name]
        if self.latched[name] and handle >= release:
            self.latched[name] = False
        elif not self.latched[name] and q < self._relatch_at(part) and handle < release:
            self.latched[name] = True

    # ------------------------------------------------------------------ ground truth
    def measures(self) -> dict[str, Any]:
        """Per part and handle on a joint: angle (deg) or travel (m), its maximum, and
        whether a latched part is open (unlatched, or moved past where it re-latches); per
        part ``travel_fraction`` (0 at the lower limit, 1 at the upper) and ``at_rest`` (no
        faster than REST_SPEED for REST_FOR_S), also as ``travel_fraction: {part: f}`` and
        ``at_rest`` (every part)."""
        out: dict[str, Any] = {}
        fractions: dict[str, float] = {}
        for name in self.parts:
            lo, hi = self.limits[name]
            fractions[name] = round((self.joint(name)[0] - lo) / (hi - lo), 4)
            out[f"{name}_travel_fraction"] = fractions[name]
            out[f"{name}_at_rest"] = self.t - self.still_since[name] >= REST_FOR_S
        out["travel_fraction"] = fractions
        out["at_rest"] = all(out[f"{name}_at_rest"] for name in self.parts)
        out["handles_start"] = self.handles_start
        names = list(self.parts) + [h for h in self.handles if self._handle_moves(h)]
        for name in names:
            part = self.parts.get(name)
            revolute = part is None or part.joint == "revolute"
            q = self.joint(name)[0]
            if revolute:
                out[f"{name}_angle_deg"] = math.degrees(q)
                out[f"{name}_max_angle_deg"] = math.degrees(self.max_q.get(name, q))
            else:
                out[f"{name}_travel_m"] = q
                out[f"{name}_max_travel_m"] = self.max_q.get(name, q)
            if part is not None and part.latch is not None:
                out[f"{name}_unlatched"] = bool((not self.latched[name])
                                                or q > self._relatch_at(part))
        return out

    def _handle_moves(self, name: str) -> bool:
        part = self.parts[self.handle_part[name]]
        return any(h.name == name and h.joint is not None for h in part.handles)

    def link_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """World position and rotation matrix of the frame of part or handle ``name``."""
        pos, orn = p.getLinkState(self.body, self.index[name], computeForwardKinematics=True,
                                  physicsClientId=self.client)[4:6]
        return np.asarray(pos, float), np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)

    def handle_truth(self, name: str) -> dict[str, Any]:
        """Ground truth: ``pivot`` (the lever's axis at the bar's centre line, a knob's centre,
        a bar's middle), ``axis`` = outward normal of the face, ``bar_dir`` from the pivot
        toward a lever's tip (a bar's direction), ``length``, ``radius``, ``type``."""
        g = self.handles[name]
        pos, R = self.link_pose(name)
        axis = -R[:, 0]
        bar = R[:, 1] * g.direction if g.type != "bar" or g.along == "y" else R[:, 2]
        return {"pivot": pos + axis * g.standoff, "axis": axis, "bar_dir": bar,
                "length": g.length, "radius": g.radius, "type": g.type}

    def part_axis(self, name: str) -> dict[str, np.ndarray]:
        """Ground truth: the joint's origin and axis (world) of part ``name``."""
        pos, R = self.link_pose(name)
        return {"point": pos, "axis": R @ self.axis_local[name]}

    def touchable(self) -> frozenset[int]:
        return frozenset({self.body})
