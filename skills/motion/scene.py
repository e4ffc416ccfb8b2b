"""The planning scene: a private pybullet client holding the robot and what perception reported.

Collision checks for planning run here, never in the simulated world, so planning cannot read
or disturb the simulator's ground truth.  Obstacles are named; a check may allow contacts with
named obstacles for the gripper links only (the handle being grasped), never as a global switch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from adl_exec.geometry import Pose
from skills.motion.dense import dense_configurations
from skills.motion.margin import Margin, margin_at
from skills.robots import RobotDescription, load
from skills.robots.measure import joint_indices, link_indices, place_base

# The Panda's indices in pybullet_data's panda.urdf (kept for callers that know they hold a
# Panda); a scene reads its own robot's from the description (PlanningScene.arm_joints, ...).
ARM_JOINT_INDICES = tuple(range(7))
FINGER_JOINT_INDICES = (9, 10)
GRIPPER_LINKS = frozenset({8, 9, 10, 11})   # panda_hand, fingers, grasp target
TCP_LINK = 11                                # panda_grasptarget: the TCP frame
# m: how near a held part may come to an obstacle before it counts as touching it (the reach
# of the contact pass for robot links; free motions keep their whole margin on robot links)
HELD_REPORT_M = 0.001


@dataclass(frozen=True)
class RobotIndices:
    """A description's joints and links as pybullet indices of one loaded body."""

    arm_joints: tuple[int, ...]
    finger_joints: tuple[int, ...]
    gripper_links: frozenset[int]
    pad_links: tuple[tuple[int, ...], tuple[int, ...]]    # each finger's sensing links
    hand_link: int
    tcp_link: int
    ignore_pairs: frozenset[tuple[int, int]]    # (low, high) link indices
    link_names: dict[int, str]
    # links no arm joint moves (the base, a fixed mounting plate): their distance to the
    # fixed scene is the same in every configuration, so no margin can be asked of them
    static_links: frozenset[int] = frozenset({-1})

    @classmethod
    def of(cls, client: int, body: int, desc: RobotDescription) -> RobotIndices:
        links, joints = link_indices(client, body), joint_indices(client, body)
        g = desc.gripper
        pairs = set()
        for pair in desc.ignore_pairs:
            a, b = sorted(links[n] for n in pair)
            pairs.add((a, b))
        return cls(tuple(joints[n] for n in desc.arm_joints),
                   tuple(joints[n] for n in g.joints),
                   frozenset(links[n] for n in g.links),
                   (tuple(links[n] for n in g.sensing[0]),
                    tuple(links[n] for n in g.sensing[1])),
                   links[g.hand], links[desc.tool_frame], frozenset(pairs),
                   {i: n for n, i in links.items()},
                   _static_links(client, body, {joints[n] for n in desc.arm_joints}))


def _static_links(client: int, body: int, arm_joints: set[int]) -> frozenset[int]:
    """The base and every link attached to it through joints that are not arm joints."""
    static = {-1}
    for j in range(p.getNumJoints(body, physicsClientId=client)):   # parents come first
        if j not in arm_joints and p.getJointInfo(body, j, physicsClientId=client)[16] in static:
            static.add(j)
    return frozenset(static)


def _part_may_touch(part: str, name: str, allowed: frozenset[str]) -> bool:
    """Whether the held ``part`` (``spoon:tip``) may touch obstacle ``name``: an allowed pair
    names the part or its object, and the obstacle or its base name (``bowl:rim`` -> ``bowl``)."""
    obj, base = part.split(":", 1)[0], name.split(":", 1)[0]
    return bool({f"{part}~{name}", f"{obj}~{name}", f"{part}~{base}", f"{obj}~{base}"}
                & allowed)


def _is_allowed(name: str, allowed: frozenset[str]) -> bool:
    """``handle`` allows the obstacles ``handle`` and ``handle:bar``, ``handle:stem``, ..."""
    return name in allowed or name.split(":", 1)[0] in allowed


@dataclass
class Collision:
    link: int
    other: str
    other_link: int
    distance: float

    def __str__(self) -> str:
        return f"robot link {self.link} vs {self.other} (distance {self.distance * 1000:.1f} mm)"


@dataclass
class PlanningScene:
    """Robot + named obstacles in a DIRECT pybullet client used only for collision queries.
    The robot is the description's (the Panda when none is given)."""

    base: Pose
    description: RobotDescription | None = None
    client: int = -1
    robot: int = -1
    obstacles: dict[str, int] = field(default_factory=dict)
    checks: int = 0
    _shapes: dict[str, tuple[int, list[float], Pose]] = field(default_factory=dict)
    _compounds: dict[frozenset[str], int] = field(default_factory=dict)
    # objects held in the hand: part name -> (body, T_tcp_part); they move with the TCP
    attached: dict[str, tuple[int, np.ndarray]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.description is None:
            self.description = load("franka_panda")
        desc = self.description
        self.client = p.connect(p.DIRECT)
        self.robot = p.loadURDF(desc.urdf, self.base.position.tolist(), self.base.quat.tolist(),
                                useFixedBase=True, flags=p.URDF_USE_SELF_COLLISION
                                | p.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT,
                                physicsClientId=self.client)
        self.idx = RobotIndices.of(self.client, self.robot, desc)
        # link pairs whose meshes touch in every configuration: their contacts are no collisions
        for a, b in self.idx.ignore_pairs:
            p.setCollisionFilterPair(self.robot, self.robot, a, b, 0, physicsClientId=self.client)
        self.set_fingers(desc.gripper.planning_width)

    def set_base(self, base: Pose) -> None:
        """The robot's base now stands at ``base`` (its mounting's obstacles are the caller's
        to move)."""
        self.base = base
        place_base(self.client, self.robot, base.position.tolist(), base.quat.tolist())

    @property
    def link_names(self) -> dict[int, str]:
        """The robot's link names by pybullet link index."""
        return self.idx.link_names

    def close(self) -> None:
        if self.client >= 0:
            p.disconnect(self.client)
            self.client = -1

    # --- obstacles -------------------------------------------------------------------------
    def add_box(self, name: str, pose: Pose, half_extents: np.ndarray) -> None:
        self.remove(name)
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[float(v) for v in half_extents],
                                       physicsClientId=self.client)
        self.obstacles[name] = p.createMultiBody(0, shape, -1, pose.position.tolist(),
                                                 pose.quat.tolist(), physicsClientId=self.client)
        self._shapes[name] = (p.GEOM_BOX, [float(v) for v in half_extents], pose)
        self._stale()

    def add_cylinder(self, name: str, pose: Pose, radius: float, length: float) -> None:
        """A cylinder whose axis is the z axis of ``pose``."""
        self.remove(name)
        shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=float(radius), height=float(length),
                                       physicsClientId=self.client)
        self.obstacles[name] = p.createMultiBody(0, shape, -1, pose.position.tolist(),
                                                 pose.quat.tolist(), physicsClientId=self.client)
        self._shapes[name] = (p.GEOM_CYLINDER, [float(radius), float(length)], pose)
        self._stale()

    def add_sphere(self, name: str, centre: np.ndarray, radius: float) -> None:
        self.remove(name)
        shape = p.createCollisionShape(p.GEOM_SPHERE, radius=float(radius),
                                       physicsClientId=self.client)
        pose = Pose(np.asarray(centre, float), np.array([0, 0, 0, 1.0]))
        self.obstacles[name] = p.createMultiBody(0, shape, -1, pose.position.tolist(),
                                                 physicsClientId=self.client)
        self._shapes[name] = (p.GEOM_SPHERE, [float(radius), 0.0], pose)
        self._stale()

    # --- objects in the hand -----------------------------------------------------------------
    def attach(self, name: str, kind: int, dims: list[float], T_tcp_part: np.ndarray) -> None:
        """A part of a held object (``spoon:tip``): a box (half extents) or a cylinder
        (radius, length along the part's z) fixed in the TCP frame.  It is checked against
        every obstacle it is not allowed to touch, never against the robot holding it."""
        self.detach(name)
        if kind == p.GEOM_BOX:
            shape = p.createCollisionShape(kind, halfExtents=dims, physicsClientId=self.client)
        else:
            shape = p.createCollisionShape(kind, radius=dims[0], height=dims[1],
                                           physicsClientId=self.client)
        body = p.createMultiBody(0, shape, -1, [0, 0, -5], physicsClientId=self.client)
        for link in range(-1, p.getNumJoints(self.robot, physicsClientId=self.client)):
            p.setCollisionFilterPair(body, self.robot, -1, link, 0, physicsClientId=self.client)
        for other, _ in self.attached.values():
            p.setCollisionFilterPair(body, other, -1, -1, 0, physicsClientId=self.client)
        self.attached[name] = (body, np.asarray(T_tcp_part, float))

    def detach(self, prefix: str = "") -> None:
        """Let go of the held parts whose names start with ``prefix`` (all by default)."""
        for name in [n for n in self.attached if n.startswith(prefix)]:
            body, _ = self.attached.pop(name)
            p.removeBody(body, physicsClientId=self.client)

    def _place_attached(self) -> None:
        if not self.attached:
            return
        pos, quat = p.getLinkState(self.robot, self.idx.tcp_link, computeForwardKinematics=True,
                                   physicsClientId=self.client)[4:6]
        T = Pose(np.array(pos), np.array(quat)).matrix()
        for body, T_part in self.attached.values():
            W = Pose.from_matrix(T @ T_part)
            p.resetBasePositionAndOrientation(body, W.position.tolist(), W.quat.tolist(),
                                              physicsClientId=self.client)

    def _attached_hits(self, allowed: frozenset[str], margin: float) -> list[Collision]:
        """Obstacles a held part is nearer than ``margin`` (m, at most 1 mm: the contact
        pass's reach, as for robot links) to, unless allowed.  A distance query: the parts and
        the obstacles are both static bodies, whose pairs pybullet's contact pass skips."""
        found = []
        reach = min(margin, HELD_REPORT_M)
        for part, (body, _) in self.attached.items():
            blocked = frozenset(n for n in self.obstacles
                                if not _part_may_touch(part, n, allowed))
            compound = self._compound(blocked)
            if compound is None or not p.getClosestPoints(body, compound, reach,
                                                          physicsClientId=self.client):
                continue
            for name in sorted(blocked):     # a hit: name the obstacles it is with
                for c in p.getClosestPoints(body, self.obstacles[name], reach,
                                            physicsClientId=self.client):
                    if c[8] <= reach:
                        found.append(Collision(-1, f"{name} (touched by the held {part})", -1,
                                               float(c[8])))
                        break
        return found

    def move(self, name: str, pose: Pose) -> None:
        p.resetBasePositionAndOrientation(self.obstacles[name], pose.position.tolist(),
                                          pose.quat.tolist(), physicsClientId=self.client)
        kind, dims, _ = self._shapes[name]
        self._shapes[name] = (kind, dims, pose)
        self._stale()

    def pose_of(self, name: str) -> Pose:
        pos, quat = p.getBasePositionAndOrientation(self.obstacles[name],
                                                    physicsClientId=self.client)
        return Pose(np.array(pos), np.array(quat))

    def remove(self, name: str) -> None:
        body = self.obstacles.pop(name, None)
        if body is not None:
            p.removeBody(body, physicsClientId=self.client)
            self._shapes.pop(name, None)
            self._stale()

    def _stale(self) -> None:
        for body in self._compounds.values():
            p.removeBody(body, physicsClientId=self.client)
        self._compounds.clear()

    def _compound(self, names: frozenset[str]) -> int | None:
        """One static body holding the shapes of ``names`` (distance queries cost one call per
        body, so a shelf of 15 boards and boxes becomes one query instead of 15)."""
        if not names:
            return None
        if names not in self._compounds:
            kinds, halves, radii, lengths, pos, orn = [], [], [], [], [], []
            for name in sorted(names):
                kind, dims, pose = self._shapes[name]
                kinds.append(kind)
                halves.append(dims if kind == p.GEOM_BOX else [0.0, 0.0, 0.0])
                radii.append(dims[0] if kind in (p.GEOM_CYLINDER, p.GEOM_SPHERE) else 0.0)
                lengths.append(dims[1] if kind == p.GEOM_CYLINDER else 0.0)
                pos.append(pose.position.tolist())
                orn.append(pose.quat.tolist())
            shape = p.createCollisionShapeArray(kinds, radii=radii, halfExtents=halves,
                                                lengths=lengths, collisionFramePositions=pos,
                                                collisionFrameOrientations=orn,
                                                physicsClientId=self.client)
            body = p.createMultiBody(0, shape, -1, [0, 0, 0], physicsClientId=self.client)
            # the compound is for distance queries only: never part of contact checks
            p.setCollisionFilterGroupMask(body, -1, 0, 0, physicsClientId=self.client)
            self._compounds[names] = body
        return self._compounds[names]

    # --- queries ---------------------------------------------------------------------------
    def set_fingers(self, width: float) -> None:
        """The fingers at an opening of ``width`` m."""
        assert self.description is not None
        positions = self.description.gripper.joint_positions(width)
        for j, v in zip(self.idx.finger_joints, positions, strict=True):
            p.resetJointState(self.robot, j, float(v), physicsClientId=self.client)

    def set_arm(self, q: np.ndarray) -> None:
        p.resetJointStatesMultiDof(self.robot, list(self.idx.arm_joints),
                                   [[float(v)] for v in q], physicsClientId=self.client)

    def collisions(self, q: np.ndarray, allowed: frozenset[str] = frozenset(),
                   margin: float = 0.0, exact_margin: bool = False) -> list[Collision]:
        """Contacts of the robot at ``q`` closer than ``margin`` (m), minus the allowed ones.

        pybullet's contact pass reports pairs only up to ~1 mm apart, so ``margin`` alone is
        nearly a contact test; ``exact_margin`` adds a distance query that keeps the whole
        margin from every obstacle the robot may not touch (free motions use it)."""
        self.checks += 1
        self.set_arm(q)
        self._place_attached()
        p.performCollisionDetection(physicsClientId=self.client)
        names = {body: name for name, body in self.obstacles.items()}
        found: list[Collision] = self._attached_hits(allowed, margin)
        for c in p.getContactPoints(bodyA=self.robot, physicsClientId=self.client):
            body_b, link_a, link_b, dist = c[2], c[3], c[4], c[8]
            if dist > margin:
                continue
            if body_b == self.robot:
                if (min(link_a, link_b), max(link_a, link_b)) in self.idx.ignore_pairs:
                    continue
                found.append(Collision(link_a, "robot", link_b, dist))
                continue
            name = names.get(body_b, f"body{body_b}")
            if link_a in self.idx.gripper_links and _is_allowed(name, allowed):
                continue
            found.append(Collision(link_a, name, link_b, dist))
        if exact_margin and margin > 0.0 and not found:
            found = self._within_margin(allowed, margin)
        return found

    def _within_margin(self, allowed: frozenset[str], margin: float) -> list[Collision]:
        """Robot links nearer than ``margin`` (m) to an obstacle they may not touch: one
        distance query against the compound of those obstacles."""
        compound = self._compound(frozenset(n for n in self.obstacles
                                            if not _is_allowed(n, allowed)))
        if compound is None:
            return []
        return [Collision(c[3], "the planning scene (inside the margin)", c[4], float(c[8]))
                for c in p.getClosestPoints(self.robot, compound, margin,
                                            physicsClientId=self.client)
                if c[8] < margin and c[3] not in self.idx.static_links]

    def closest(self, q: np.ndarray, allowed: frozenset[str] = frozenset(),
                distance: float = 0.05) -> list[tuple[int, float, np.ndarray, np.ndarray]]:
        """(robot link, signed distance, normal towards the robot, point on the robot) of every
        robot-obstacle pair closer than ``distance`` (allowed gripper contacts left out).
        Held parts are not among them: a spoon that starts at the mouth or in the bowl, inside
        the optimiser's clearance target, made the target unreachable (JACO2 feeding seed 207
        lost its level return and spilled 6 pieces); their collisions are checked densely."""
        self.set_arm(q)
        free = frozenset(n for n in self.obstacles if not _is_allowed(n, allowed))
        queries = [(b, False) for b in [self._compound(free)] if b is not None]
        queries += [(self.obstacles[n], True) for n in self.obstacles if n not in free]
        out = []
        for body, gripper_may_touch in queries:
            for c in p.getClosestPoints(self.robot, body, distance, physicsClientId=self.client):
                link = c[3]
                if (gripper_may_touch and link in self.idx.gripper_links) \
                        or link in self.idx.static_links:
                    continue
                out.append((link, float(c[8]), np.asarray(c[7], float), np.asarray(c[5], float)))
        return out

    def shoulder_radius(self, q: np.ndarray) -> float:
        """How far (m, horizontally) from the base's vertical axis the robot's fixed links and
        the first arm link reach at ``q`` (their bounding boxes): the column the shoulder turns
        in, where nothing else can be (the user's torso prior is clipped to it)."""
        self.set_arm(q)
        links = set(self.idx.static_links) | {self.idx.arm_joints[0]}
        axis = self.base.position[:2]
        reach = 0.0
        for link in links:
            lo, hi = (np.array(v) for v in p.getAABB(self.robot, link,
                                                      physicsClientId=self.client))
            for x in (lo[0], hi[0]):
                for y in (lo[1], hi[1]):
                    reach = max(reach, float(np.hypot(x - axis[0], y - axis[1])))
        return reach

    def is_free(self, q: np.ndarray, allowed: frozenset[str] = frozenset(),
                margin: float = 0.0, exact_margin: bool = False) -> bool:
        return not self.collisions(q, allowed, margin, exact_margin)

    def first_collision_on_path(self, path: np.ndarray, allowed: frozenset[str] = frozenset(),
                                resolution: float = 0.01, margin: Margin = 0.0,
                                exact_margin: bool = False) -> tuple[int, Collision] | None:
        """Densely re-check a joint path (max joint step ``resolution`` rad between checks)
        against ``margin`` (m, or a field of it, see ``skills.motion.margin``)."""
        for i, q in dense_configurations(path, resolution):
            hits = self.collisions(q, allowed, margin_at(margin, q), exact_margin)
            if hits:
                return i, hits[0]
        return None
