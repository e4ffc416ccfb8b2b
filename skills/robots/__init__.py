"""The robot-description registry: ``franka_panda``, ``kinova_jaco2``, or a path to a URDF.

``load(name)`` builds a description once per process (a derived URDF is written once per
machine, see derive.py); a world's robot entity may override the arm joints and the tool
frame.  A URDF given by path: its arm joints are the movable joints on the chain from the root
to the tool frame (default: the deepest link), its gripper the first two prismatic joints not
in the arm; acceleration and jerk limits, which a URDF does not carry, default to
``DEFAULT_ACC_PER_VEL`` x the velocity limit and ``DEFAULT_JERK_PER_ACC`` x that.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

import numpy as np

from skills.robots.derive import DescriptionError, bound_continuous, write_cached
from skills.robots.description import (
    GripperDescription,
    RobotDescription,
    urdf_joints,
    urdf_links,
)
from skills.robots.measure import always_touching

__all__ = ["DescriptionError", "GripperDescription", "RobotDescription", "builtin_names",
           "load"]

DEFAULT_ACC_PER_VEL = 4.0     # 1/s
DEFAULT_JERK_PER_ACC = 50.0   # 1/s


def _builtins() -> dict[str, Callable[[], RobotDescription]]:
    from skills.robots import franka, kinova

    return {"franka_panda": franka.describe, "kinova_jaco2": kinova.describe}


def builtin_names() -> list[str]:
    return sorted(_builtins())


def is_urdf_path(name: str) -> bool:
    return name.endswith(".urdf") or "/" in name


@lru_cache(maxsize=16)
def load(name: str, arm_joints: tuple[str, ...] | None = None,
         tool_frame: str | None = None) -> RobotDescription:
    """The description ``name`` (a built-in name or a URDF path), with the arm joints and
    tool frame overridden when given."""
    builders = _builtins()
    if name in builders:
        desc = builders[name]()
    elif is_urdf_path(name):
        desc = _from_urdf(Path(name), tool_frame)
    else:
        raise DescriptionError(f"unknown robot description '{name}' (known: "
                               f"{', '.join(sorted(builders))}, or a path to a .urdf)")
    if arm_joints is None and (tool_frame is None or tool_frame == desc.tool_frame):
        return desc
    return _override(desc, arm_joints or desc.arm_joints, tool_frame or desc.tool_frame)


def _override(desc: RobotDescription, arm: tuple[str, ...], tool: str) -> RobotDescription:
    joints = urdf_joints(desc.urdf)
    missing = [n for n in arm if n not in joints or joints[n].type == "fixed"]
    if missing:
        raise DescriptionError(f"{desc.name}: no movable joint(s) {missing} (movable: "
                               f"{[n for n, j in joints.items() if j.type != 'fixed']})")
    if tool not in urdf_links(desc.urdf):
        raise DescriptionError(f"{desc.name}: no link '{tool}' for the tool frame")
    if arm == desc.arm_joints:
        return dataclasses.replace(desc, tool_frame=tool)
    js = [joints[n] for n in arm]
    vel = np.array([j.velocity for j in js])
    acc = DEFAULT_ACC_PER_VEL * vel
    return dataclasses.replace(
        desc, arm_joints=arm, tool_frame=tool, lower=np.array([j.lower for j in js]),
        upper=np.array([j.upper for j in js]), vel_limits=vel,
        efforts=np.array([j.effort for j in js]), acc_limits=acc,
        jerk_limits=DEFAULT_JERK_PER_ACC * acc, named_configs={}, seed_postures=())


def _chain(joints: dict, tool: str) -> list[str]:
    """Joint names from the root down to the link ``tool``."""
    by_child = {j.child: j for j in joints.values()}
    out, link = [], tool
    while link in by_child:
        out.append(by_child[link].name)
        link = by_child[link].parent
    return out[::-1]


def _from_urdf(path: Path, tool_frame: str | None) -> RobotDescription:
    if not path.is_file():
        raise DescriptionError(f"robot description: no URDF file at {path}")
    root = ET.parse(path).getroot()
    for mesh in root.iter("mesh"):       # package://NAME/rest: NAME is a folder above the file
        name = mesh.get("filename", "")
        if name.startswith("package://"):
            pkg, _, rest = name[len("package://"):].partition("/")
            base = next((d for d in path.resolve().parents if d.name == pkg), None)
            if base is None:
                raise DescriptionError(f"{path}: cannot resolve {name} (no folder '{pkg}' "
                                       "above the URDF)")
            mesh.set("filename", str(base / rest))
        elif name and not Path(name).is_absolute():
            mesh.set("filename", str(path.resolve().parent / name))
    bound_continuous(root)
    urdf = write_cached(root, path.stem)
    joints = urdf_joints(urdf)
    links = urdf_links(urdf)
    if tool_frame is None:
        tool_frame = max(links, key=lambda n: len(_chain(joints, n)))
    arm = tuple(n for n in _chain(joints, tool_frame) if joints[n].type in ("revolute",
                                                                              "prismatic"))
    prismatic = [j for j in joints.values() if j.type == "prismatic" and j.name not in arm]
    if len(arm) < 3 or len(prismatic) < 2:
        raise DescriptionError(f"{path}: needs an arm of 3+ joints to '{tool_frame}' and two "
                               f"prismatic finger joints (arm {list(arm)}, fingers "
                               f"{[j.name for j in prismatic]})")
    f1, f2 = prismatic[:2]
    parent = joints[_chain(joints, f1.child)[-1]].parent
    gripper = GripperDescription(
        kind="prismatic", joints=(f1.name, f2.name), pads=((f1.child,), (f2.child,)),
        links=(parent, f1.child, f2.child, tool_frame), hand=parent,
        max_width=f1.upper + f2.upper, planning_width=f1.upper + f2.upper,
        max_effort=max(f1.effort, 1.0))
    js = [joints[n] for n in arm]
    lower, upper = np.array([j.lower for j in js]), np.array([j.upper for j in js])
    vel = np.array([j.velocity for j in js])
    ignore = always_touching(urdf, arm, lower, upper, gripper.joints, (0.0, f1.upper))
    return RobotDescription(
        name=str(path), urdf=urdf, arm_joints=arm, tool_frame=tool_frame, gripper=gripper,
        lower=lower, upper=upper, vel_limits=vel, efforts=np.array([j.effort for j in js]),
        acc_limits=DEFAULT_ACC_PER_VEL * vel,
        jerk_limits=DEFAULT_JERK_PER_ACC * DEFAULT_ACC_PER_VEL * vel, ignore_pairs=ignore,
        notes=f"from {path}; acceleration and jerk limits assumed ({DEFAULT_ACC_PER_VEL:g} x "
              f"velocity, {DEFAULT_JERK_PER_ACC:g} x acceleration)")
