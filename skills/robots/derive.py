"""Derived URDFs: a vendor URDF edited element by element (the standard library's ElementTree,
as skills/sim/urdf.py; no string templates), written once to a cache folder.

Edits: ``package://`` mesh paths resolved to files; ``continuous`` joints made ``revolute``
within their own limit tags (pinocchio models a continuous joint with two coordinates, cos
and sin, and a planner needs bounds); chosen fixed joints actuated (the JACO2's fingers); a
tool frame added as a fixed child link.  The output file is named by a hash of its text, so
parallel runs share it and a changed edit never reads a stale file.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

CACHE_ENV = "ADL_EXEC_ROBOT_CACHE"


class DescriptionError(Exception):
    """A robot description that cannot be built, with what is missing."""


def package_share(distribution_name: str, marker: str) -> Path:
    """The installed ``share`` folder of a (cmeel) wheel: the folder that holds ``marker``'s
    first path part, found through the wheel's file list (no guessing of install paths)."""
    try:
        dist = distribution(distribution_name)
    except PackageNotFoundError as exc:
        raise DescriptionError(f"the '{distribution_name}' package is not installed "
                               f"(pip install {distribution_name})") from exc
    for f in dist.files or ():
        if str(f).replace("\\", "/").endswith(marker):
            full = Path(str(dist.locate_file(f)))
            depth = len(Path(marker).parts)
            return full.parents[depth - 1]
    raise DescriptionError(f"'{marker}' is not in the '{distribution_name}' package")


def resolve_packages(root: ET.Element, share: Path) -> None:
    """``package://NAME/rest`` -> ``share/NAME/rest`` on every mesh (the file must exist)."""
    for mesh in root.iter("mesh"):
        name = mesh.get("filename", "")
        if name.startswith("package://"):
            path = share / name[len("package://"):]
            if not path.is_file():
                raise DescriptionError(f"mesh {name} resolves to {path}, which does not exist")
            mesh.set("filename", str(path))


def bound_continuous(root: ET.Element) -> list[str]:
    """Make every continuous joint revolute within its limit tag; the names changed."""
    changed = []
    for joint in root.iter("joint"):
        if joint.get("type") == "continuous" and joint.find("parent") is not None:
            lim = joint.find("limit")
            if lim is None or lim.get("lower") is None or lim.get("upper") is None:
                raise DescriptionError(f"continuous joint {joint.get('name')} has no limit "
                                       "tag with lower/upper to bound it by")
            joint.set("type", "revolute")
            changed.append(joint.get("name", ""))
    return changed


def actuate(root: ET.Element, names: Iterable[str]) -> None:
    """Turn the fixed joints ``names`` into revolute joints within their limit tags."""
    joints = {j.get("name"): j for j in root.iter("joint") if j.find("parent") is not None}
    for name in names:
        joint = joints.get(name)
        if joint is None:
            raise DescriptionError(f"no joint {name} to actuate (joints: {sorted(joints)})")
        lim = joint.find("limit")
        if lim is None:
            raise DescriptionError(f"joint {name} has no limit tag to actuate it within")
        joint.set("type", "revolute")


def add_tool_frame(root: ET.Element, name: str, parent: str, xyz: Iterable[float],
                   rpy: Iterable[float]) -> None:
    """A massless link ``name`` fixed to ``parent`` at (xyz m, rpy rad)."""
    if any(link.get("name") == name for link in root.iter("link")):
        raise DescriptionError(f"the URDF already has a link named {name}")
    link = ET.SubElement(root, "link", name=name)
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "mass", value="0.0")
    ET.SubElement(inertial, "inertia", ixx="0", ixy="0", ixz="0", iyy="0", iyz="0", izz="0")
    joint = ET.SubElement(root, "joint", name=f"{name}_joint", type="fixed")
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=name)
    ET.SubElement(joint, "origin", xyz=" ".join(f"{float(v):.6f}" for v in xyz),
                  rpy=" ".join(f"{float(v):.6f}" for v in rpy))


def strip_transmissions(root: ET.Element) -> None:
    """Drop ROS transmission blocks (pinocchio and pybullet ignore them; smaller file)."""
    for t in list(root.findall("transmission")):
        root.remove(t)


def cache_dir() -> Path:
    folder = Path(os.environ.get(CACHE_ENV) or Path(tempfile.gettempdir()) / "adl_exec_robots")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def write_cached(root: ET.Element, stem: str) -> str:
    """Write the URDF once per distinct text (atomic rename); its path."""
    ET.indent(root)
    text = ET.tostring(root, encoding="unicode")
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    path = cache_dir() / f"{stem}-{digest}.urdf"
    if not path.is_file():
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".urdf")
        with os.fdopen(fd, "w") as fh:
            fh.write('<?xml version="1.0"?>\n' + text + "\n")
        os.replace(tmp, path)
    return str(path)
