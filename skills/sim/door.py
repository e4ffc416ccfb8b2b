"""The door asset of the door world: a framed door on a hinge with a spring-loaded lever handle.

Simulator side only.  ``Door.measure``, ``Door.true_handle_pose`` and ``Door.true_hinge`` are
ground truth for the evaluator, tests and benchmarks; skills never call them.

Door-local frame (before ``yaw``): origin on the floor at the lateral centre of the door's front
face, x pointing *into* the door (away from the robot), y to the robot's left, z up.  The door
opens towards the robot (it is pulled).  The body is one multibody loaded from a generated URDF:
base = the frame (two posts and a lintel, set 2 cm behind the door's front face), link 0 = the
door panel on a revolute hinge (positive = opening), link 1 = the lever handle on a revolute joint
about the door normal (positive = free end of the lever goes down).
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass

import numpy as np
import pybullet as p

FRAME_SETBACK = 0.02  # m, front face of the frame posts behind the door's front face
FRAME_SIZE = 0.05  # m, square section of the posts and the lintel
FRAME_GAP = 0.005  # m, clearance between the door panel and the frame
FLOOR_GAP = 0.01  # m, clearance under the door panel
ROSETTE_RADIUS = 0.028
ROSETTE_THICKNESS = 0.008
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
    """A scalar, or ``{nominal, range}`` -> uniform in [nominal - range, nominal + range]."""
    if isinstance(value, dict):
        nominal = float(value["nominal"])
        half = float(value.get("range", 0.0))
        v = nominal if half <= 0 else float(rng.uniform(nominal - half, nominal + half))
    else:
        v = float(value)
    return v * scale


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


def _box(xyz, size, rgba, name="") -> str:
    o = " ".join(f"{v:.6f}" for v in xyz)
    s = " ".join(f"{v:.6f}" for v in size)
    return (f'<visual name="{name}"><origin xyz="{o}"/><geometry><box size="{s}"/></geometry>'
            f'<material name="m{name}"><color rgba="{rgba}"/></material></visual>'
            f'<collision><origin xyz="{o}"/><geometry><box size="{s}"/></geometry></collision>')


def _cyl(xyz, rpy, radius, length, rgba, name="") -> str:
    o = " ".join(f"{v:.6f}" for v in xyz)
    r = " ".join(f"{v:.6f}" for v in rpy)
    g = f'<cylinder radius="{radius:.6f}" length="{length:.6f}"/>'
    return (f'<visual name="{name}"><origin xyz="{o}" rpy="{r}"/><geometry>{g}</geometry>'
            f'<material name="m{name}"><color rgba="{rgba}"/></material></visual>'
            f'<collision><origin xyz="{o}" rpy="{r}"/><geometry>{g}</geometry></collision>')


def _inertial(mass, xyz, ixx, iyy, izz) -> str:
    o = " ".join(f"{v:.6f}" for v in xyz)
    return (f'<inertial><origin xyz="{o}"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>'
            "</inertial>")


def door_urdf(spec: DoorSpec) -> str:
    """The URDF text of the door (in the door-local frame)."""
    w, h, t = spec.width, spec.height, spec.thickness
    s = spec.hinge_sign
    frame_rgba, door_rgba, metal_rgba = "0.92 0.92 0.88 1", "0.62 0.45 0.30 1", "0.75 0.75 0.78 1"
    # --- the frame (fixed base)
    fx = FRAME_SETBACK + FRAME_SIZE / 2
    post_h = h + FRAME_GAP + FRAME_SIZE
    post_y = w / 2 + FRAME_GAP + FRAME_SIZE / 2
    lintel_w = w + 2 * (FRAME_GAP + FRAME_SIZE)
    frame = (
        _box((fx, post_y, post_h / 2), (FRAME_SIZE, FRAME_SIZE, post_h), frame_rgba, "postL")
        + _box((fx, -post_y, post_h / 2), (FRAME_SIZE, FRAME_SIZE, post_h), frame_rgba, "postR")
        + _box((fx, 0.0, h + FRAME_GAP + FRAME_SIZE / 2), (FRAME_SIZE, lintel_w, FRAME_SIZE),
               frame_rgba, "lintel")
    )
    # --- the panel, in the hinge frame (origin on the hinge axis at the floor, front face plane)
    mass = 8.0
    pc = (t / 2, -s * w / 2, (FLOOR_GAP + h) / 2)
    ph = h - FLOOR_GAP
    panel = _box(pc, (t, w, ph), door_rgba, "panel") + _inertial(
        mass, pc, mass * (w * w + ph * ph) / 12, mass * (t * t + ph * ph) / 12,
        mass * (t * t + w * w) / 12)
    parts = [
        '<?xml version="1.0"?>',
        '<robot name="door">',
        f'<link name="frame">{frame}{_inertial(20.0, (fx, 0, post_h / 2), 1, 1, 1)}</link>',
        f'<link name="door">{panel}</link>',
        '<joint name="hinge" type="revolute"><parent link="frame"/><child link="door"/>'
        f'<origin xyz="0 {s * w / 2:.6f} 0"/><axis xyz="0 0 {-s:.1f}"/>'
        f'<limit lower="0" upper="{math.radians(100):.6f}" effort="1000" velocity="10"/>'
        '<dynamics damping="0.05" friction="0"/></joint>',
    ]
    if spec.with_handle:
        r, L, so = spec.handle_radius, spec.handle_length, spec.handle_standoff
        rs = max(0.012, r + 0.002)  # stem radius
        pivot_y = -s * (w / 2 - spec.handle_inset)  # in the door-local frame
        stem_len = so + r
        geom = (
            _cyl((-ROSETTE_THICKNESS / 2, 0, 0), (0, math.pi / 2, 0), ROSETTE_RADIUS,
                 ROSETTE_THICKNESS, metal_rgba, "rosette")
            + _cyl((-stem_len / 2, 0, 0), (0, math.pi / 2, 0), rs, stem_len, metal_rgba, "stem")
            + _cyl((-so, s * L / 2, 0), (math.pi / 2, 0, 0), r, L, metal_rgba, "bar")
            + _inertial(0.2, (-so, s * 0.35 * L, 0), 3e-4, 1e-4, 3e-4)
        )
        parts += [
            f'<link name="handle">{geom}'
            '<contact><lateral_friction value="1.0"/><rolling_friction value="0.001"/>'
            '<spinning_friction value="0.001"/></contact></link>',
            '<joint name="handle_joint" type="revolute"><parent link="door"/>'
            f'<child link="handle"/><origin xyz="0 {pivot_y - s * w / 2:.6f} '
            f'{spec.handle_height:.6f}"/><axis xyz="{-s:.1f} 0 0"/>'
            f'<limit lower="0" upper="{spec.max_angle:.6f}" effort="100" velocity="20"/>'
            '<dynamics damping="0.001" friction="0"/></joint>',
        ]
    parts.append("</robot>")
    return "\n".join(parts)


class Door:
    """The door built in a pybullet client; call ``update()`` once before every physics step."""

    def __init__(self, client: int, spec: DoorSpec) -> None:
        self.client = client
        self.spec = spec
        fd, path = tempfile.mkstemp(prefix="adl_door_", suffix=".urdf")
        try:
            with os.fdopen(fd, "w") as f:
                f.write(door_urdf(spec))
            quat = p.getQuaternionFromEuler((0.0, 0.0, spec.yaw))
            self.body = p.loadURDF(path, [spec.distance, spec.lateral, 0.0], quat,
                                   useFixedBase=True, physicsClientId=client)
        finally:
            os.unlink(path)
        self.hinge_joint = 0
        self.door_link = 0
        self.handle_joint = 1 if spec.with_handle else -1
        self.handle_link = 1 if spec.with_handle else -1
        self._R = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        self._origin = np.array([spec.distance, spec.lateral, 0.0])
        for j in range(p.getNumJoints(self.body, physicsClientId=client)):
            p.setJointMotorControl2(self.body, j, p.VELOCITY_CONTROL, force=0.0,
                                    physicsClientId=client)
        if spec.with_handle:
            p.changeDynamics(self.body, self.handle_link, lateralFriction=1.0,
                             physicsClientId=client)
        self.latched = True
        self.handle_max_angle = 0.0
        self.update()

    # ------------------------------------------------------------------ simulation
    def _joint(self, j: int) -> tuple[float, float]:
        pos, vel = p.getJointState(self.body, j, physicsClientId=self.client)[:2]
        return float(pos), float(vel)

    def handle_angle(self) -> float:
        return self._joint(self.handle_joint)[0] if self.spec.with_handle else 0.0

    def door_angle(self) -> float:
        return self._joint(self.hinge_joint)[0]

    def update(self) -> None:
        """Spring on the handle and latch on the hinge; call once per step before stepping."""
        c = self.client
        handle = 0.0
        if self.spec.with_handle:
            handle, hvel = self._joint(self.handle_joint)
            self.handle_max_angle = max(self.handle_max_angle, handle)
            tau = -self.spec.spring_stiffness * handle - HANDLE_DAMPING * hvel - HANDLE_PRELOAD
            p.setJointMotorControl2(self.body, self.handle_joint, p.TORQUE_CONTROL, force=tau,
                                    physicsClientId=c)
        door = self.door_angle()
        if self.latched and handle >= self.spec.latch_threshold:
            self.latched = False
        elif (not self.latched and door < math.radians(RELATCH_DOOR_DEG)
              and handle < self.spec.latch_threshold):
            self.latched = True
        if self.latched:
            p.setJointMotorControl2(self.body, self.hinge_joint, p.POSITION_CONTROL,
                                    targetPosition=0.0, targetVelocity=0.0, force=LATCH_TORQUE,
                                    physicsClientId=c)
        else:
            p.setJointMotorControl2(self.body, self.hinge_joint, p.VELOCITY_CONTROL,
                                    targetVelocity=0.0, force=self.spec.hinge_friction,
                                    physicsClientId=c)

    # ------------------------------------------------------------------ ground truth
    def measure(self) -> dict:
        """Ground truth for the evaluator only."""
        door = math.degrees(self.door_angle())
        return {
            "handle_angle_deg": math.degrees(self.handle_angle()),
            "handle_max_angle_deg": math.degrees(self.handle_max_angle),
            "door_angle_deg": door,
            "unlatched": bool((not self.latched) or door > RELATCH_DOOR_DEG),
        }

    def outward_normal(self) -> np.ndarray:
        """The door panel's front-face normal pointing toward the robot (world frame)."""
        orn = p.getLinkState(self.body, self.door_link, computeForwardKinematics=True,
                             physicsClientId=self.client)[5]
        R = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        return -R[:, 0]

    def true_handle_pose(self) -> dict:
        """Ground truth: pivot on the lever's rotation axis at the bar's centre line, axis =
        outward door normal (toward the robot), bar_dir from the pivot toward the tip."""
        if not self.spec.with_handle:
            raise ValueError("this door has no handle")
        pos, orn = p.getLinkState(self.body, self.handle_link, computeForwardKinematics=True,
                                  physicsClientId=self.client)[4:6]
        R = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        axis = -R[:, 0]
        return {
            "pivot": np.asarray(pos) + axis * self.spec.handle_standoff,
            "axis": axis,
            "bar_dir": R[:, 1] * self.spec.hinge_sign,
            "length": self.spec.handle_length,
            "radius": self.spec.handle_radius,
        }

    def true_hinge(self) -> dict:
        """Ground truth: a point on the hinge axis (front-face plane, at handle height), axis up."""
        local = np.array([0.0, self.spec.hinge_sign * self.spec.width / 2,
                          self.spec.handle_height])
        return {"point": self._origin + self._R @ local, "axis": np.array([0.0, 0.0, 1.0])}
