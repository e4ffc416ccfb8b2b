"""What a robot is, for every part of the stack: the robot description.

A description names the URDF (meshes resolved to files), the arm's joints in order, the tool
(grasp) frame, the gripper, the limits (position, velocity and effort from the URDF;
acceleration and jerk, which a URDF does not carry, from the description), the self-collision
link pairs to ignore and named configurations.  Skills, the planner and the simulator read the
robot only through this, so no skill holds a joint count, a link index or a link name.

Tool-frame convention (all descriptions): z is the approach direction (out of the palm), y the
direction the fingers close along, the origin between the finger pads.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class UrdfJoint:
    """One joint of a URDF: type, parent and child links, limits (rad or m, rad/s, N m)."""

    name: str
    type: str
    parent: str
    child: str
    lower: float
    upper: float
    velocity: float
    effort: float


def urdf_joints(urdf: str) -> dict[str, UrdfJoint]:
    """The joints of the URDF file ``urdf`` by name (ElementTree: the file is not executed)."""
    out: dict[str, UrdfJoint] = {}
    for j in ET.parse(urdf).getroot().iter("joint"):
        if j.find("parent") is None:      # a transmission's <joint> reference
            continue
        lim = j.find("limit")
        vals = {k: float(lim.get(k, d)) if lim is not None else d
                for k, d in (("lower", -np.pi), ("upper", np.pi), ("velocity", 1.0),
                             ("effort", 0.0))}
        out[j.get("name", "")] = UrdfJoint(
            j.get("name", ""), j.get("type", "fixed"), j.find("parent").get("link", ""),
            j.find("child").get("link", ""), vals["lower"], vals["upper"], vals["velocity"],
            vals["effort"])
    return out


def urdf_links(urdf: str) -> tuple[str, ...]:
    return tuple(link.get("name", "") for link in ET.parse(urdf).getroot().iter("link"))


@dataclass(frozen=True)
class GripperDescription:
    """A two-finger gripper.  ``kind`` ``prismatic``: each finger joint sits at width / 2;
    ``revolute``: both finger joints at the angle the width table gives (the table maps the
    opening between the pads, m, to the finger joint angle, rad, measured on the geometry).
    ``pads`` are the links of each finger whose contacts the tactile sensing sums; ``links``
    every link of the hand (they may touch what a motion allows); ``hand`` the palm link a held
    object is tied to; ``lever_m`` converts a pad force (N) into a finger joint effort (N m or
    N for a prismatic finger, where it is 1)."""

    kind: str
    joints: tuple[str, str]
    pads: tuple[tuple[str, ...], tuple[str, ...]]
    links: tuple[str, ...]
    hand: str
    max_width: float
    planning_width: float                 # m: the opening the planning scene models
    table_width: tuple[float, ...] = ()   # m, increasing (revolute fingers only)
    table_angle: tuple[float, ...] = ()   # rad, the finger angle at each width
    lever_m: float = 1.0
    max_effort: float = 20.0              # N (prismatic) or N m (revolute), per finger
    position_gain: float = 0.05
    friction: float = 1.2
    fingers: tuple[tuple[str, ...], tuple[str, ...]] = ((), ())
    pinch_below_m: float = 0.0     # m: objects thinner than this are held at the fingertips...
    pinch_depth_m: float = 0.0     # m: ... this far beyond the tool frame along the approach

    def hold_depth(self, width: float | None) -> float:
        """How far beyond the tool frame, along the approach (m), an object ``width`` m thick
        is held: at the fingertips when it is too thin for the pads to squeeze mid-pad."""
        if width is not None and 0.0 < width < self.pinch_below_m:
            return self.pinch_depth_m
        return 0.0

    @property
    def sensing(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """The links of each finger whose contact forces the tactile sensing sums."""
        return self.fingers if self.fingers[0] else self.pads

    def joint_positions(self, width: float) -> tuple[float, float]:
        """Finger joint positions (m or rad) for an opening of ``width`` m."""
        w = float(np.clip(width, 0.0, self.max_width))
        if self.kind == "prismatic":
            return w / 2.0, w / 2.0
        a = float(np.interp(w, self.table_width, self.table_angle))
        return a, a

    def width_of(self, positions: tuple[float, float]) -> float:
        """The opening (m) the finger joint positions give."""
        if self.kind == "prismatic":
            return float(positions[0] + positions[1])
        a = float(np.mean(positions))
        # the table's angles decrease as the width grows: interpolate on the reversed table
        return float(np.interp(a, self.table_angle[::-1], self.table_width[::-1]))

    def effort(self, force_n: float) -> float:
        """Finger joint effort for a pad force of ``force_n`` N, capped at the joint's."""
        return float(min(force_n * self.lever_m, self.max_effort))


@dataclass(frozen=True)
class RobotDescription:
    """Everything robot-specific.  Arrays are per arm joint, in ``arm_joints`` order."""

    name: str
    urdf: str
    arm_joints: tuple[str, ...]
    tool_frame: str
    gripper: GripperDescription
    lower: np.ndarray                 # rad
    upper: np.ndarray                 # rad
    vel_limits: np.ndarray            # rad/s (URDF)
    efforts: np.ndarray               # N m (URDF)
    acc_limits: np.ndarray            # rad/s^2 (data sheet or stated)
    jerk_limits: np.ndarray           # rad/s^3
    ignore_pairs: frozenset[frozenset[str]]     # link-name pairs that always touch
    named_configs: dict[str, np.ndarray] = field(default_factory=dict)
    seed_postures: tuple[np.ndarray, ...] = ()  # IK seeds, facing +x of the base
    yaw_joint: int = 0                # the joint that turns the arm about the base's z
    yaw_sign: float = 1.0             # +1: positive q turns the arm counter-clockwise
    probe_frames: tuple[str, ...] = ()          # wrist, forearm, hand (fault injection)
    position_gain: float = 0.3        # pybullet position control gains
    velocity_gain: float = 1.0
    notes: str = ""

    @property
    def dof(self) -> int:
        return len(self.arm_joints)

    def summary(self, reach_m: float) -> dict[str, object]:
        """One line of ``adl-exec robots`` (``reach_m``: skills.robots.measure.reach)."""
        g = self.gripper
        return {"name": self.name, "dof": self.dof, "reach_m": round(reach_m, 3),
                "gripper": f"two-finger {g.kind}, {g.max_width * 1000:.0f} mm opening",
                "tool_frame": self.tool_frame, "urdf": self.urdf}
