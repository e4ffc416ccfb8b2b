"""A planning scene checked with coal through pinocchio: PlanningScene's collision queries,
about an order of magnitude cheaper per configuration (benchmarks/mbm.py --checker coal).

Same robot (the description's URDF, meshes as convex hulls like pybullet's), same named
obstacles (box, cylinder, sphere, poses in the world), same objects held in the hand, same
rules as ``PlanningScene.collisions``:

* gripper links may touch the ``allowed`` obstacles (``handle`` allows ``handle:bar``);
* a held part is checked against every obstacle it is not allowed to touch (``part~other``),
  never against the robot;
* self-collision between links that are not parent and child and not an ignored pair;
* ``margin`` without ``exact_margin`` is nearly a contact test, as pybullet's contact pass
  reports a pair only up to 1-3 mm apart (self pairs: ``BULLET_BREAKING_FACTOR`` x the
  smaller shape's size, Bullet's rule, within ~0.3 mm; robot-obstacle pairs
  ``OBSTACLE_REPORT_M``); ``exact_margin`` keeps the whole margin
  between every moving link (not ``idx.static_links``) and every obstacle it may not touch.

One broad-phase query (AABB tests inflated by each pair's security margin, then coal's GJK)
answers ``is_free``; ``collisions`` then runs every pair to list the hits (slow: ~1 ms).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import coal
import numpy as np
import pinocchio as pin
import pybullet as p

from adl_exec.geometry import Pose
from skills.motion.coal_robot import BULLET_BREAKING_FACTOR, CoalRobot, coal_robot
from skills.motion.dense import dense_configurations
from skills.motion.margin import Margin, margin_at
from skills.motion.scene import Collision, _is_allowed
from skills.robots import RobotDescription, load

# m: the most pybullet's contact pass reports a robot-obstacle pair at (measured 0.9-1.0 mm
# for boxes against link4 and the fingers, though 2.5 mm against link7; the Panda's base 4.0 mm
# from a pedestal is not reported, which the disc rule would)
OBSTACLE_REPORT_M = 0.001
ShapeSpec = tuple[int, list[float], Pose]   # pybullet geometry kind, dims, world pose


def coal_shape(kind: int, dims: list[float]) -> coal.ShapeBase:
    """A coal shape from PlanningScene's dims: box half extents, cylinder (radius, length
    along z), sphere (radius, ...)."""
    if kind == p.GEOM_BOX:
        return coal.Box(*(2.0 * float(v) for v in dims[:3]))
    if kind == p.GEOM_CYLINDER:
        return coal.Cylinder(float(dims[0]), float(dims[1]))
    if kind == p.GEOM_SPHERE:
        return coal.Sphere(float(dims[0]))
    raise ValueError(f"coal scene: unsupported geometry kind {kind} with dims {dims}")


def shape_disc(kind: int, dims: list[float]) -> float:
    """Bullet's angular motion disc (m) of a centred primitive: its bounding-sphere radius."""
    if kind == p.GEOM_BOX:
        return float(np.linalg.norm(dims[:3]))
    if kind == p.GEOM_CYLINDER:
        return float(np.hypot(np.sqrt(2.0) * dims[0], dims[1] / 2.0))
    return float(dims[0])


def _se3(T: np.ndarray) -> pin.SE3:
    return pin.SE3(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


@dataclass
class CoalScene:
    """Robot + named obstacles as a pinocchio GeometryModel checked by coal.  The robot is
    the description's (the Panda when none is given), mounted at ``base`` (world)."""

    base: Pose
    description: RobotDescription | None = None
    checks: int = 0
    obstacles: dict[str, ShapeSpec] = field(default_factory=dict)
    # parts held in the hand: name -> (pybullet kind, dims, T_tcp_part)
    attached: dict[str, tuple[int, list[float], np.ndarray]] = field(default_factory=dict)
    # the PlanningScene shape records this scene last mirrored (skills/motion/coal_sync.py)
    mirrored: dict[str, ShapeSpec] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.description is None:
            self.description = load("franka_panda")
        self.robot: CoalRobot = coal_robot(self.description)
        self.idx = self.robot.idx
        self.data = self.robot.model.createData()
        self.T_base_world = np.linalg.inv(self.base.matrix())
        self._q = self.robot.q_neutral.copy()
        self._dirty = True
        self._setting: tuple[frozenset[str], float, bool] | None = None
        self._by_allowed: dict[frozenset[str], tuple[np.ndarray, np.ndarray]] = {}
        self.set_fingers(self.description.gripper.planning_width)

    @property
    def link_names(self) -> dict[int, str]:
        return self.idx.link_names

    def close(self) -> None:
        """Nothing to release (no client); kept for PlanningScene's interface."""

    # --- obstacles -------------------------------------------------------------------------
    def add_box(self, name: str, pose: Pose, half_extents: np.ndarray) -> None:
        self._add(name, (p.GEOM_BOX, [float(v) for v in half_extents], pose))

    def add_cylinder(self, name: str, pose: Pose, radius: float, length: float) -> None:
        """A cylinder whose axis is the z axis of ``pose``."""
        self._add(name, (p.GEOM_CYLINDER, [float(radius), float(length)], pose))

    def add_sphere(self, name: str, centre: np.ndarray, radius: float) -> None:
        pose = Pose(np.asarray(centre, float), np.array([0, 0, 0, 1.0]))
        self._add(name, (p.GEOM_SPHERE, [float(radius), 0.0], pose))

    def _add(self, name: str, spec: ShapeSpec) -> None:
        coal_shape(spec[0], spec[1])           # fail here, not at the next query
        self.obstacles[name] = spec
        self._dirty = True

    def move(self, name: str, pose: Pose) -> None:
        kind, dims, _ = self.obstacles[name]
        self.obstacles[name] = (kind, dims, pose)
        if not self._dirty:
            self.gmodel.geometryObjects[self._gid[name]].placement = \
                _se3(self.T_base_world @ pose.matrix())

    def pose_of(self, name: str) -> Pose:
        return self.obstacles[name][2]

    def remove(self, name: str) -> None:
        if self.obstacles.pop(name, None) is not None:
            self._dirty = True

    def attach(self, name: str, kind: int, dims: list[float], T_tcp_part: np.ndarray) -> None:
        """A part of a held object fixed in the TCP frame (PlanningScene.attach)."""
        coal_shape(kind, dims)
        self.attached[name] = (kind, [float(v) for v in dims], np.asarray(T_tcp_part, float))
        self._dirty = True

    def detach(self, prefix: str = "") -> None:
        for name in [n for n in self.attached if n.startswith(prefix)]:
            del self.attached[name]
            self._dirty = True

    def set_fingers(self, width: float) -> None:
        """The fingers at an opening of ``width`` m."""
        assert self.description is not None
        for iq, v in zip(self.robot.finger_q, self.description.gripper.joint_positions(width),
                         strict=True):
            if iq >= 0:
                self._q[iq] = float(v)

    def set_base(self, base: Pose) -> None:
        """The robot's base now stands at ``base`` (world; obstacles stay where they are)."""
        self.base = base
        self.T_base_world = np.linalg.inv(base.matrix())
        self._dirty = True

    def set_finger_joint(self, iq: int, value: float) -> None:
        """One finger joint (pinocchio q index ``iq``) at ``value`` (m or rad)."""
        self._q[iq] = float(value)

    def _rebuild(self) -> None:
        """The GeometryModel: robot, obstacles (universe-fixed), held parts (on the TCP), the
        pairs to check, and a broad-phase manager over them."""
        rob = self.robot
        gm = pin.GeometryModel()
        for g in rob.geoms:
            gm.addGeometryObject(g)
        kinds: list[str] = ["self"] * len(rob.self_pairs)     # what each pair is
        owners: list[tuple[int, str]] = []                    # (robot geom | -1, other name)
        for a, b in rob.self_pairs:
            gm.addCollisionPair(pin.CollisionPair(a, b))
            owners.append((a, ""))
        self._gid = {}
        disc = list(rob.geom_disc)
        for name, (kind, dims, pose) in sorted(self.obstacles.items()):
            disc.append(shape_disc(kind, dims))
            obj = pin.GeometryObject(name, 0, 0, _se3(self.T_base_world @ pose.matrix()),
                                     coal_shape(kind, dims))
            gid = self._gid[name] = gm.addGeometryObject(obj)
            for r in range(len(rob.geoms)):
                gm.addCollisionPair(pin.CollisionPair(r, gid))
                kinds.append("robot")
                owners.append((r, name))
        frame = rob.model.frames[rob.tcp_frame]
        for part, (kind, dims, T_part) in sorted(self.attached.items()):
            disc.append(shape_disc(kind, dims))
            obj = pin.GeometryObject(f"held:{part}", frame.parentJoint, rob.tcp_frame,
                                     frame.placement * _se3(T_part), coal_shape(kind, dims))
            gid = gm.addGeometryObject(obj)
            for name in sorted(self.obstacles):
                gm.addCollisionPair(pin.CollisionPair(gid, self._gid[name]))
                kinds.append("held")
                owners.append((-1, f"{part}\n{name}"))
        self.gmodel, self.gdata = gm, pin.GeometryData(gm)
        self._kinds, self._owners = kinds, owners
        ends = np.array([(cp.first, cp.second) for cp in gm.collisionPairs], int).reshape(-1, 2)
        self._pair_ends = (ends[:, 0], ends[:, 1])
        grow = np.zeros(gm.ngeoms)
        grow[:len(rob.geoms)] = rob.geom_margin
        self._pair_grow = grow[ends[:, 0]] + grow[ends[:, 1]]   # m: pybullet's mesh margins
        d = np.array(disc)
        self._pair_report = BULLET_BREAKING_FACTOR * np.minimum(d[ends[:, 0]], d[ends[:, 1]])
        self._pair_report[len(rob.self_pairs):] = np.minimum(
            self._pair_report[len(rob.self_pairs):], OBSTACLE_REPORT_M)
        self._pair_margin = np.zeros(len(ends))       # m: each pair's margin right now
        # all-pairs AABB tests: faster here than the AABB trees, whose update dominated (a
        # Panda check with 15 obstacles: 38 us naive, 63 us dynamic tree, 46 us SSaP)
        self._broad = pin.BroadPhaseManager_NaiveCollisionManager(rob.model, gm, self.gdata)
        self._by_allowed.clear()
        self._setting = None
        self._dirty = False

    def _pair_rules(self, allowed: frozenset[str]) -> tuple[np.ndarray, np.ndarray]:
        """Per pair: checked at all, and checked with the whole (exact) margin."""
        if allowed not in self._by_allowed:
            idx, links = self.idx, self.robot.geom_link
            active, exact = [], []
            for kind, (r, other) in zip(self._kinds, self._owners, strict=True):
                if kind == "self":
                    active.append(True)
                    exact.append(False)
                elif kind == "robot":
                    link, ok = links[r], _is_allowed(other, allowed)
                    active.append(not (ok and link in idx.gripper_links))
                    exact.append(not ok and link not in idx.static_links)
                else:
                    part, name = other.split("\n")
                    obj, base = part.split(":", 1)[0], name.split(":", 1)[0]
                    active.append(not {f"{part}~{name}", f"{obj}~{name}", f"{part}~{base}",
                                       f"{obj}~{base}"} & allowed)
                    exact.append(False)
            self._by_allowed[allowed] = (np.array(active, bool), np.array(exact, bool))
        return self._by_allowed[allowed]

    def _configure(self, allowed: frozenset[str], margin: float, exact: bool) -> None:
        """Active pairs and per-pair security margins for this query (cached)."""
        if self._dirty:
            self._rebuild()
        setting = (allowed, float(margin), bool(exact and margin > 0.0))
        if setting == self._setting:
            return
        active, exact_pairs = self._pair_rules(allowed)
        n, (a, b) = self.gmodel.ngeoms, self._pair_ends
        if self._setting is None or self._setting[0] != allowed:
            on = np.zeros((n, n), bool)
            on[a, b] = on[b, a] = active
            self.gdata.setActiveCollisionPairs(self.gmodel, on)
        contact = np.minimum(margin, self._pair_report)
        self._pair_margin = np.where(exact_pairs, margin, contact) if setting[2] else contact
        margins = np.zeros((n, n))
        margins[a, b] = margins[b, a] = self._pair_margin + self._pair_grow
        self.gdata.setSecurityMargins(self.gmodel, margins)
        self._setting = setting

    def _full_q(self, q: np.ndarray) -> np.ndarray:
        self._q[self.robot.arm_q] = q
        return self._q

    # --- queries ---------------------------------------------------------------------------
    def is_free(self, q: np.ndarray, allowed: frozenset[str] = frozenset(),
                margin: float = 0.0, exact_margin: bool = False) -> bool:
        """No contact closer than ``margin`` (m) at ``q`` but the allowed ones (see the module
        docstring for the rules): one broad-phase query that stops at the first hit."""
        self.checks += 1
        self._configure(allowed, margin, exact_margin)
        return not pin.computeCollisions(self.robot.model, self.data, self._broad,
                                         self._full_q(q), True)

    def collisions(self, q: np.ndarray, allowed: frozenset[str] = frozenset(),
                   margin: float = 0.0, exact_margin: bool = False) -> list[Collision]:
        """Every contact of the robot (and held parts) at ``q`` closer than ``margin`` (m),
        minus the allowed ones, as PlanningScene.collisions reports them."""
        self.checks += 1
        self._configure(allowed, margin, exact_margin)
        model, q_full = self.robot.model, self._full_q(q)
        if not pin.computeCollisions(model, self.data, self._broad, q_full, True):
            return []
        pin.computeCollisions(model, self.data, self.gmodel, self.gdata, q_full, False)
        links = self.robot.geom_link
        found = []
        for k, cp in enumerate(self.gmodel.collisionPairs):
            res = self.gdata.collisionResults[k]
            if not self.gdata.activeCollisionPairs[k] or not res.isCollision():
                continue
            dist = float(res.getContact(0).penetration_depth) if res.numContacts() else 0.0
            dist -= self._pair_grow[k]
            kind, (r, other) = self._kinds[k], self._owners[k]
            if kind == "self":
                found.append(Collision(links[cp.first], "robot", links[cp.second], dist))
            elif kind == "robot":
                inside = dist > min(float(self._pair_report[k]), margin)
                label = f"{other} (inside the margin)" if inside else other
                found.append(Collision(links[r], label, -1, dist))
            else:
                part, name = other.split("\n")
                found.append(Collision(-1, f"{name} (touched by the held {part})", -1, dist))
        return found

    def first_collision_on_path(self, path: np.ndarray, allowed: frozenset[str] = frozenset(),
                                resolution: float = 0.01, margin: Margin = 0.0,
                                exact_margin: bool = False) -> tuple[int, Collision] | None:
        """Densely re-check a joint path (max joint step ``resolution`` rad between checks)
        against ``margin`` (m, or a field of it, see ``skills.motion.margin``)."""
        for i, q in dense_configurations(path, resolution):
            m = margin_at(margin, q)
            if not self.is_free(q, allowed, m, exact_margin):
                hits = self.collisions(q, allowed, m, exact_margin)
                return i, hits[0] if hits else Collision(-2, "(broad phase only)", -1, 0.0)
        return None
