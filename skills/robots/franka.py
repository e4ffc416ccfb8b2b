"""``franka_panda``: the Franka Emika Panda (7 DoF) with its parallel hand, as pybullet_data's
``franka_panda/panda.urdf`` describes it (the file the simulator has always loaded)."""

from __future__ import annotations

import os

import numpy as np
import pybullet_data

from skills.robots.description import GripperDescription, RobotDescription, urdf_joints

URDF = os.path.join(pybullet_data.getDataPath(), "franka_panda", "panda.urdf")
ARM = tuple(f"panda_joint{i}" for i in range(1, 8))
# Not in the URDF: the Panda's data sheet (rad/s^2, rad/s^3).
ACC = (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0)
JERK = (7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0)
# Links whose meshes touch in every configuration (neighbours through fixed joints).
ALWAYS_TOUCHING = (("panda_link7", "panda_hand"), ("panda_link8", "panda_hand"),
                   ("panda_link7", "panda_link8"), ("panda_hand", "panda_leftfinger"),
                   ("panda_hand", "panda_rightfinger"), ("panda_leftfinger", "panda_rightfinger"),
                   ("panda_link8", "panda_leftfinger"), ("panda_link8", "panda_rightfinger"),
                   ("panda_link6", "panda_link8"))
# IK seeds facing +x of the base: (q2, q4, q6) elbow postures x three wrist angles q7.
SEEDS = tuple(np.array([0.0, q2, 0.0, q4, 0.0, q6, q7])
              for q2, q4, q6 in ((0.3, -1.8, 2.1), (0.0, -1.5, 1.5), (-0.3, -2.2, 1.9),
                                 (0.6, -1.2, 1.8))
              for q7 in (0.785, -0.785, 2.356))


def describe() -> RobotDescription:
    joints = urdf_joints(URDF)
    arm = [joints[n] for n in ARM]
    gripper = GripperDescription(
        kind="prismatic", joints=("panda_finger_joint1", "panda_finger_joint2"),
        pads=(("panda_leftfinger",), ("panda_rightfinger",)),
        links=("panda_hand", "panda_leftfinger", "panda_rightfinger", "panda_grasptarget"),
        hand="panda_hand", max_width=0.08, planning_width=0.04,
        max_effort=140.0)       # N: the Franka Hand's peak force (continuous 70 N)
    return RobotDescription(
        name="franka_panda", urdf=URDF, arm_joints=ARM, tool_frame="panda_grasptarget",
        gripper=gripper,
        lower=np.array([j.lower for j in arm]), upper=np.array([j.upper for j in arm]),
        vel_limits=np.array([j.velocity for j in arm]), efforts=np.array([j.effort for j in arm]),
        acc_limits=np.array(ACC), jerk_limits=np.array(JERK),
        ignore_pairs=frozenset(frozenset(pair) for pair in ALWAYS_TOUCHING),
        named_configs={"ready": np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])},
        seed_postures=SEEDS, yaw_joint=0,
        probe_frames=("panda_link7", "panda_link5", "panda_hand"),
        notes="pybullet_data franka_panda/panda.urdf")
