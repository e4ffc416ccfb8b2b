"""URDF text for the bodies the world kinds generate (articulated objects, spoon, bowl), and
loading it into a pybullet client.

One writer for every generated body, on the standard library's ElementTree (it escapes and
formats the XML; yourdfpy or urchin would add trimesh and lxml only to serialise the same
elements).  URDF rather than ``p.createMultiBody`` with links: createMultiBody takes no joint
limits, damping or friction, which doors and drawers need.  Lengths in m, angles in rad,
masses in kg.
"""

from __future__ import annotations

import math
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field

import pybullet as p

Vec = Sequence[float]


def _v(values: Vec) -> str:
    return " ".join(f"{float(v):.6f}" for v in values)


@dataclass(frozen=True)
class Shape:
    """One primitive of a link: ``box`` (size x y z), ``cylinder`` (radius, length along its z)
    or ``sphere`` (radius); ``xyz``/``rpy`` place it in the link frame."""

    kind: str
    dims: tuple[float, ...]
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: tuple[float, ...] = (0.8, 0.8, 0.8, 1.0)
    collide: bool = True
    visual: bool = True
    mesh: str = ""          # a visual mesh file instead of the primitive (collision stays)

    def volume(self) -> float:
        if self.kind == "box":
            return self.dims[0] * self.dims[1] * self.dims[2]
        if self.kind == "cylinder":
            return math.pi * self.dims[0] ** 2 * self.dims[1]
        return 4.0 / 3.0 * math.pi * self.dims[0] ** 3

    def inertia(self, mass: float) -> tuple[float, float, float]:
        """Principal moments about its own centre (rotation ignored), kg m^2."""
        if self.kind == "box":
            x, y, z = self.dims
            return (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12,
                    mass * (x * x + y * y) / 12)
        if self.kind == "cylinder":
            r, h = self.dims
            side = mass * (3 * r * r + h * h) / 12
            return side, side, mass * r * r / 2
        i = 0.4 * mass * self.dims[0] ** 2
        return i, i, i


def _geometry(parent: ET.Element, shape: Shape, for_visual: bool) -> None:
    geom = ET.SubElement(parent, "geometry")
    if for_visual and shape.mesh:
        ET.SubElement(geom, "mesh", filename=shape.mesh)
    elif shape.kind == "box":
        ET.SubElement(geom, "box", size=_v(shape.dims))
    elif shape.kind == "cylinder":
        ET.SubElement(geom, "cylinder", radius=f"{shape.dims[0]:.6f}",
                      length=f"{shape.dims[1]:.6f}")
    else:
        ET.SubElement(geom, "sphere", radius=f"{shape.dims[0]:.6f}")


@dataclass
class Inertial:
    mass: float
    com: tuple[float, float, float]
    moments: tuple[float, float, float]


def inertial_of(shapes: Sequence[Shape], mass: float) -> Inertial:
    """Mass spread over the colliding shapes by volume: centre of mass and the principal
    moments about it (parallel axes; shape rotations ignored)."""
    solid = [s for s in shapes if s.collide] or list(shapes)
    vols = [max(s.volume(), 1e-12) for s in solid]
    total = sum(vols)
    masses = [mass * v / total for v in vols]
    com = tuple(sum(m * s.xyz[k] for m, s in zip(masses, solid, strict=True)) / mass
                for k in range(3)) if mass > 0 else (0.0, 0.0, 0.0)
    moments = [0.0, 0.0, 0.0]
    for m, s in zip(masses, solid, strict=True):
        own = s.inertia(m)
        d = [s.xyz[k] - com[k] for k in range(3)]
        for k in range(3):
            others = [d[j] for j in range(3) if j != k]
            moments[k] += own[k] + m * (others[0] ** 2 + others[1] ** 2)
    return Inertial(mass, (com[0], com[1], com[2]), (moments[0], moments[1], moments[2]))


@dataclass
class Link:
    name: str
    shapes: list[Shape]
    inertial: Inertial | None = None
    friction: float | None = None      # lateral friction written as a <contact> element


@dataclass
class Joint:
    name: str
    kind: str                         # revolute, prismatic, continuous or fixed
    parent: str
    child: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    effort: float = 1000.0
    velocity: float = 10.0
    damping: float = 0.0
    friction: float = 0.0


@dataclass
class Robot:
    """A URDF model: links (the first is the base) and the joints between them."""

    name: str
    links: list[Link] = field(default_factory=list)
    joints: list[Joint] = field(default_factory=list)

    def xml(self) -> str:
        root = ET.Element("robot", name=self.name)
        for link in self.links:
            el = ET.SubElement(root, "link", name=link.name)
            if link.inertial is not None:
                ine = ET.SubElement(el, "inertial")
                ET.SubElement(ine, "origin", xyz=_v(link.inertial.com))
                ET.SubElement(ine, "mass", value=f"{link.inertial.mass:.6g}")
                ixx, iyy, izz = link.inertial.moments
                ET.SubElement(ine, "inertia", ixx=f"{ixx:.6g}", ixy="0", ixz="0",
                              iyy=f"{iyy:.6g}", iyz="0", izz=f"{izz:.6g}")
            for k, s in enumerate(link.shapes):
                if s.visual:
                    vis = ET.SubElement(el, "visual", name=f"{link.name}{k}")
                    ET.SubElement(vis, "origin", xyz=_v(s.xyz), rpy=_v(s.rpy))
                    _geometry(vis, s, True)
                    mat = ET.SubElement(vis, "material", name=f"m{link.name}{k}")
                    ET.SubElement(mat, "color", rgba=_v(s.rgba))
                if s.collide:
                    col = ET.SubElement(el, "collision")
                    ET.SubElement(col, "origin", xyz=_v(s.xyz), rpy=_v(s.rpy))
                    _geometry(col, s, False)
            if link.friction is not None:
                con = ET.SubElement(el, "contact")
                ET.SubElement(con, "lateral_friction", value=f"{link.friction:g}")
                ET.SubElement(con, "rolling_friction", value="0.001")
                ET.SubElement(con, "spinning_friction", value="0.001")
        for j in self.joints:
            el = ET.SubElement(root, "joint", name=j.name, type=j.kind)
            ET.SubElement(el, "parent", link=j.parent)
            ET.SubElement(el, "child", link=j.child)
            ET.SubElement(el, "origin", xyz=_v(j.xyz))
            if j.kind != "fixed":
                ET.SubElement(el, "axis", xyz=_v(j.axis))
                ET.SubElement(el, "limit", lower=f"{j.lower:.6f}", upper=f"{j.upper:.6f}",
                              effort=f"{j.effort:g}", velocity=f"{j.velocity:g}")
                ET.SubElement(el, "dynamics", damping=f"{j.damping:g}",
                              friction=f"{j.friction:g}")
        ET.indent(root)   # one element per line: pybullet's reader failed on very long lines
        return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def load(client: int, robot: Robot, position: Vec, quat: Vec = (0, 0, 0, 1),
         fixed: bool = True) -> int:
    """Write ``robot`` to a temporary file, load it into ``client``, delete the file."""
    fd, path = tempfile.mkstemp(prefix=f"adl_{robot.name}_", suffix=".urdf")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(robot.xml())
        return int(p.loadURDF(path, list(position), list(quat), useFixedBase=fixed,
                              physicsClientId=client))
    finally:
        os.unlink(path)


def free_joints(client: int, body: int) -> None:
    """Switch off pybullet's default velocity motor on every joint (it locks the parts)."""
    for j in range(p.getNumJoints(body, physicsClientId=client)):
        p.setJointMotorControl2(body, j, p.VELOCITY_CONTROL, force=0.0, physicsClientId=client)


def static_shapes(client: int, shapes: Sequence[Shape], position: Vec,
                  quat: Vec = (0, 0, 0, 1), mass: float = 0.0) -> list[int]:
    """One multibody per shape (no URDF), placed in the frame position/quat."""
    bodies = []
    for s in shapes:
        wp, wq = p.multiplyTransforms(list(position), list(quat), list(s.xyz),
                                      p.getQuaternionFromEuler(list(s.rpy)))
        kw: dict = {}
        if s.kind == "box":
            kw = {"shapeType": p.GEOM_BOX, "halfExtents": [d / 2 for d in s.dims]}
        elif s.kind == "cylinder":
            kw = {"shapeType": p.GEOM_CYLINDER, "radius": s.dims[0]}
        else:
            kw = {"shapeType": p.GEOM_SPHERE, "radius": s.dims[0]}
        vis = -1
        if s.visual:
            vkw = dict(kw, length=s.dims[1]) if s.kind == "cylinder" else kw
            vis = p.createVisualShape(rgbaColor=list(s.rgba), physicsClientId=client, **vkw)
        col = -1
        if s.collide:
            ckw = dict(kw, height=s.dims[1]) if s.kind == "cylinder" else kw
            col = p.createCollisionShape(physicsClientId=client, **ckw)
        bodies.append(p.createMultiBody(mass, col, vis, wp, wq, physicsClientId=client))
    return bodies
