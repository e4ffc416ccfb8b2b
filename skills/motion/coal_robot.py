"""The robot's collision geometry for coal, built by pinocchio from the description's URDF.

The same URDF the pybullet planning scene loads (``skills/motion/scene.py``), its collision
meshes made convex as pybullet makes them: a URDF mesh in pybullet is the convex hull of its
vertices grown by a collision margin of ``PYBULLET_MESH_MARGIN_M`` (measured: coal's hull
distances exceed pybullet's by 1.0 mm per mesh in a pair).  The hull is scipy's (qhull) of
the mesh vertices pinocchio loaded: coal's ``buildConvexRepresentation`` kept 942 of
link6.obj's points and came out up to 16 mm smaller than pybullet's hull.  Link numbering,
gripper links, ignored self-collision pairs and the static links are taken from
``RobotIndices`` of a private pybullet client, so both checkers name links alike and skip the
same pairs.  Built once per description and process.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin
import pybullet as p
from scipy.spatial import ConvexHull

from skills.motion.scene import RobotIndices
from skills.robots import RobotDescription

PYBULLET_MESH_MARGIN_M = 0.001   # m: the margin pybullet's URDF importer gives mesh shapes
# Bullet reports a contact pair up to this factor x the smaller shape's "angular motion disc"
# (|centre| + radius of its bounding sphere) apart: 1-3 mm for the Panda's links (measured:
# link5-link7 reported at 2.36 mm, not at 2.54 mm; predicted 2.38 mm)
BULLET_BREAKING_FACTOR = 0.02


@dataclass(frozen=True)
class CoalRobot:
    """Full pinocchio model (arm and finger joints) and the robot's convex collision objects.

    ``geom_link[k]`` is the pybullet link index of geometry ``k`` (base link -1);
    ``self_pairs`` the geometry pairs pybullet checks for self-collision (not parent/child
    links, not the description's always-touching pairs)."""

    model: pin.Model
    geoms: tuple[pin.GeometryObject, ...]
    geom_link: tuple[int, ...]
    geom_margin: np.ndarray        # (n,) m: how much pybullet grows each geometry
    geom_disc: np.ndarray          # (n,) m: each link's bounding-sphere measure in pybullet
    self_pairs: tuple[tuple[int, int], ...]
    idx: RobotIndices
    arm_q: np.ndarray              # idx_q of each arm joint, description order
    finger_q: np.ndarray           # idx_q of each finger joint (-1: fixed in the URDF)
    q_neutral: np.ndarray          # (nq,) the other joints stay here
    tcp_frame: int                 # pinocchio frame of the tool frame


_CACHE: dict[tuple, CoalRobot] = {}


def coal_robot(desc: RobotDescription) -> CoalRobot:
    """The description's collision model (cached per URDF, arm joints and tool frame)."""
    key = (desc.urdf, desc.arm_joints, desc.tool_frame, desc.gripper.joints,
           tuple(sorted(tuple(sorted(pair)) for pair in desc.ignore_pairs)))
    if key not in _CACHE:
        _CACHE[key] = _build(desc)
    return _CACHE[key]


def _pybullet_view(desc: RobotDescription
                   ) -> tuple[RobotIndices, dict[int, int], dict[int, float]]:
    """RobotIndices, each link's parent link and angular motion disc (m), read from a private
    pybullet client loaded exactly as PlanningScene loads the robot."""
    client = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(desc.urdf, useFixedBase=True, flags=p.URDF_USE_SELF_COLLISION
                          | p.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT, physicsClientId=client)
        idx = RobotIndices.of(client, body, desc)
        parent = {j: int(p.getJointInfo(body, j, physicsClientId=client)[16])
                  for j in range(p.getNumJoints(body, physicsClientId=client))}
        disc = {}
        for link in [-1, *parent]:
            n, verts = p.getMeshData(body, link, physicsClientId=client)
            if n:
                v = np.asarray(verts, float)
                lo, hi = v.min(axis=0), v.max(axis=0)
                disc[link] = float(np.linalg.norm((lo + hi) / 2) + np.linalg.norm(hi - lo) / 2)
    finally:
        p.disconnect(client)
    return idx, parent, disc


def _build(desc: RobotDescription) -> CoalRobot:
    idx, parent, disc = _pybullet_view(desc)
    model, gmodel = pin.buildModelsFromUrdf(desc.urdf, package_dirs=[os.path.dirname(desc.urdf)],
                                            geometry_types=[pin.GeometryType.COLLISION])
    by_name = {n: i for i, n in idx.link_names.items()}
    geoms, links, grow = [], [], []
    for g in gmodel.geometryObjects:
        mesh = isinstance(g.geometry, coal.BVHModelBase)
        if mesh:
            g.geometry = convex_hull(np.asarray(g.geometry.vertices(), float))
        geoms.append(g)
        grow.append(PYBULLET_MESH_MARGIN_M if mesh else 0.0)
        links.append(by_name[model.frames[g.parentFrame].name])
    pairs = []
    for a in range(len(geoms)):
        for b in range(a + 1, len(geoms)):
            la, lb = links[a], links[b]
            if la == lb or parent.get(la) == lb or parent.get(lb) == la:
                continue        # one link, or a link and its parent (EXCLUDE_PARENT)
            if (min(la, lb), max(la, lb)) in idx.ignore_pairs:
                continue
            pairs.append((a, b))

    def q_index(name: str) -> int:
        return int(model.joints[model.getJointId(name)].idx_q)

    discs = np.array([disc.get(link, 0.05) for link in links])
    return CoalRobot(model, tuple(geoms), tuple(links), np.array(grow), discs, tuple(pairs), idx,
                     np.array([q_index(n) for n in desc.arm_joints]),
                     np.array([q_index(n) if model.existJointName(n) else -1
                               for n in desc.gripper.joints], dtype=int),
                     pin.neutral(model), model.getFrameId(desc.tool_frame))


def convex_hull(vertices: np.ndarray) -> coal.ConvexBase:
    """coal's convex shape on the hull (qhull, through scipy) of ``vertices`` (n, 3)."""
    points = coal.StdVec_Vec3s()
    for v in vertices[ConvexHull(vertices).vertices]:
        points.append(np.array(v, float))
    return coal.Convex.convexHull(points, False, None)
