"""``kinova_jaco2``: the Kinova JACO2, 6 DoF, spherical wrist, two-finger hand (j2s6s200), from
the ``example-robot-data`` package (``robots/kinova_description/robots/kinova.urdf``).

That URDF has its finger joints ``fixed`` and three ``continuous`` joints.  The derived
description (skills/robots/derive.py, ElementTree edits of the vendor file) actuates the two
proximal finger joints within their own limit tags (0 to 1.51 rad; the distal segments stay
fixed to them, as the real hand's underactuated fingers do when they close on a bar), bounds
the continuous joints by their limit tags (+-2 pi), and adds the tool frame ``adl_tool``
between the pads.  Actuating the real fingers rather than mounting a modelled parallel gripper
keeps the hand's true geometry, reach and finger sweep in planning and in the simulator; the
price is a finger opening that is a measured, non-linear function of the finger angle
(GripperDescription's width table).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

from skills.robots.derive import (
    actuate,
    add_tool_frame,
    bound_continuous,
    package_share,
    resolve_packages,
    strip_transmissions,
    write_cached,
)
from skills.robots.description import GripperDescription, RobotDescription, urdf_joints
from skills.robots.measure import always_touching, finger_table, pad_midpoint

PACKAGE = "example-robot-data"
MARKER = "example-robot-data/robots/kinova_description/robots/kinova.urdf"
P = "j2s6s200_"
ARM = tuple(f"{P}joint_{i}" for i in range(1, 7))
FINGERS = (f"{P}joint_finger_1", f"{P}joint_finger_2")
PADS = ((f"{P}link_finger_tip_1",), (f"{P}link_finger_tip_2",))
FINGER_LINKS = (f"{P}link_finger_1", f"{P}link_finger_tip_1", f"{P}link_finger_2",
                f"{P}link_finger_tip_2")
HAND = f"{P}link_6"
TOOL = "adl_tool"
TOOL_RPY = (0.0, math.pi, 0.0)   # tool z = -z of link 6 (out of the palm), y = the closing axis
TOOL_AT_WIDTH = 0.040            # m: the tool frame sits where the pads meet a 40 mm bar (mid-pad:
#                                  a thinner bar is wrapped, the tips closing behind it)
# Not in the URDF (Kinova publishes speeds, not accelerations): stated here, rad/s^2 and
# rad/s^3, for the big (1-3) and small (4-6) actuators.
ACC = (2.0, 2.0, 2.0, 2.5, 2.5, 2.5)
JERK = (40.0, 40.0, 40.0, 50.0, 50.0, 50.0)
MAX_OPENING = 0.08               # m: the fingers open this far, not the full 120 mm (fully open,
#                                  the tips flare 6 cm to each side of the palm)
PLANNING_OPENING = 0.04          # m: the opening the planning scene models (closed on a handle
#                                  or a spoon, with margin: as the Panda's 40 mm of 80)
PINCH_BELOW = 0.016              # m: thinner objects (a spoon's handle) are pinched at the tips
PINCH_AT_WIDTH = 0.011           # m: the opening the pinch point is measured at
FINGER_LEVER_M = 0.08            # m: finger joint axis to the pad contact
FINGER_EFFORT = 2.0              # N m: the finger joints' limit tag


def _seeds() -> tuple[np.ndarray, ...]:
    """IK seeds (IK solutions for the tool 0.5 m ahead of the base, 0.4 m up, approaching
    along +x, fingers closing vertically): both elbow-up shoulder families, the wrist flipped,
    an elbow-forward posture; each also with the hand rolled a quarter turn."""
    out = []
    for q in ((1.53, 2.99, 5.69, 3.10, 2.02, -4.69), (1.53, 2.99, 5.69, -0.04, 4.27, 4.73),
              (-1.51, 3.29, 0.60, -3.07, 4.27, -1.60), (4.78, 3.29, 0.60, 0.07, 2.02, -4.74),
              (1.53, 1.28, 0.60, 0.05, 0.89, -1.54)):
        for roll in (0.0, math.pi / 2):
            s = np.array(q)
            s[5] += roll if s[5] < 0 else -roll
            out.append(s)
    return tuple(out)


def describe() -> RobotDescription:
    share = package_share(PACKAGE, MARKER)
    root = ET.parse(share / "example-robot-data/robots/kinova_description/robots/kinova.urdf"
                    ).getroot()
    resolve_packages(root, share)
    bound_continuous(root)
    actuate(root, FINGERS)
    strip_transmissions(root)
    fingers_only = write_cached(root, "kinova_jaco2-fingers")
    widths, angles = finger_table(fingers_only, FINGERS, PADS, 0.0, 1.51)
    at = float(np.interp(TOOL_AT_WIDTH, widths, angles))
    tool_xyz = pad_midpoint(fingers_only, FINGERS, PADS, at, HAND)
    pinch_xyz = pad_midpoint(fingers_only, FINGERS, PADS,
                             float(np.interp(PINCH_AT_WIDTH, widths, angles)), HAND)
    pinch_depth = float(tool_xyz[2] - pinch_xyz[2])    # along -z of link 6: the approach
    add_tool_frame(root, TOOL, HAND, tool_xyz, TOOL_RPY)
    urdf = write_cached(root, "kinova_jaco2")
    joints = urdf_joints(urdf)
    arm = [joints[n] for n in ARM]
    lower, upper = np.array([j.lower for j in arm]), np.array([j.upper for j in arm])
    gripper = GripperDescription(
        kind="revolute", joints=FINGERS, pads=PADS, links=(HAND, TOOL, *FINGER_LINKS),
        hand=HAND, max_width=min(float(widths[-1]), MAX_OPENING),
        planning_width=PLANNING_OPENING,
        table_width=widths, table_angle=angles, lever_m=FINGER_LEVER_M,
        max_effort=FINGER_EFFORT, position_gain=0.2, friction=1.2,
        pinch_below_m=PINCH_BELOW, pinch_depth_m=max(pinch_depth, 0.0),
        fingers=((f"{P}link_finger_1", f"{P}link_finger_tip_1"),
                 (f"{P}link_finger_2", f"{P}link_finger_tip_2")))
    ignore = always_touching(urdf, ARM, lower, upper, FINGERS, (0.0, max(angles)))
    return RobotDescription(
        name="kinova_jaco2", urdf=urdf, arm_joints=ARM, tool_frame=TOOL, gripper=gripper,
        lower=lower, upper=upper, vel_limits=np.array([j.velocity for j in arm]),
        efforts=np.array([j.effort for j in arm]), acc_limits=np.array(ACC),
        jerk_limits=np.array(JERK), ignore_pairs=ignore,
        named_configs={"home": np.array([1.57, 3.6, 5.9, 3.14, 2.0, -4.71]),    # tucked
                       "ready": np.array([1.53, 2.99, 5.69, 3.10, 2.02, -4.69])},  # reaching
        seed_postures=_seeds(), yaw_joint=0,
        probe_frames=(f"{P}link_5", f"{P}link_3", HAND),
        notes=f"example-robot-data kinova_description (j2s6s200), derived: {urdf}")
