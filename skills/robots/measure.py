"""Measurements on a robot's own geometry, in a private pybullet client: the finger opening as
a function of the finger angle, where the pads meet, which link pairs always touch (the
sampling test of MoveIt's setup assistant: pairs in contact in nearly every random
configuration are not collisions), and the stretched reach.  Seeded: a description measures
the same every time."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pybullet as p

ALWAYS_SHARE = 0.95      # in contact in this share of the samples: always touching


def link_indices(client: int, body: int) -> dict[str, int]:
    """pybullet link index by link name (the base link is -1)."""
    out = {p.getBodyInfo(body, physicsClientId=client)[0].decode(): -1}
    for i in range(p.getNumJoints(body, physicsClientId=client)):
        out[p.getJointInfo(body, i, physicsClientId=client)[12].decode()] = i
    return out


def joint_indices(client: int, body: int) -> dict[str, int]:
    """pybullet joint index by joint name."""
    return {p.getJointInfo(body, i, physicsClientId=client)[1].decode(): i
            for i in range(p.getNumJoints(body, physicsClientId=client))}


class _Client:
    """A DIRECT client holding one robot, closed on exit."""

    def __init__(self, urdf: str, self_collision: bool = False) -> None:
        self.urdf, self.self_collision = urdf, self_collision

    def __enter__(self) -> tuple[int, int]:
        self.client = p.connect(p.DIRECT)
        flags = (p.URDF_USE_SELF_COLLISION | p.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
                 if self.self_collision else 0)
        body = p.loadURDF(self.urdf, useFixedBase=True, flags=flags, physicsClientId=self.client)
        return self.client, body

    def __exit__(self, *exc: object) -> None:
        p.disconnect(self.client)


def _pad_gap(client: int, body: int, pads: tuple[Sequence[int], Sequence[int]]
             ) -> tuple[float, np.ndarray, np.ndarray]:
    """Least distance between the two fingers' pad links and the two nearest points (world)."""
    best = (np.inf, np.zeros(3), np.zeros(3))
    for a in pads[0]:
        for b in pads[1]:
            for c in p.getClosestPoints(body, body, 0.5, a, b, physicsClientId=client):
                if c[8] < best[0]:
                    best = (float(c[8]), np.asarray(c[5], float), np.asarray(c[6], float))
    return best


def finger_table(urdf: str, finger_joints: tuple[str, str],
                 pads: tuple[tuple[str, ...], tuple[str, ...]], lower: float, upper: float,
                 steps: int = 121) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(widths m increasing, finger angles rad) for two revolute fingers closing together:
    the opening between the pads from fully open down to where they meet."""
    with _Client(urdf) as (client, body):
        links, joints = link_indices(client, body), joint_indices(client, body)
        js = [joints[n] for n in finger_joints]
        pad_idx = ([links[n] for n in pads[0]], [links[n] for n in pads[1]])
        widths, angles = [], []
        for a in np.linspace(lower, upper, steps):
            for j in js:
                p.resetJointState(body, j, float(a), physicsClientId=client)
            gap = _pad_gap(client, body, pad_idx)[0]
            if widths and gap >= widths[-1]:
                continue                        # keep the table strictly monotonic
            widths.append(max(gap, 0.0))
            angles.append(float(a))
            if gap <= 0.0:
                break
    return tuple(widths[::-1]), tuple(angles[::-1])


def pad_midpoint(urdf: str, finger_joints: tuple[str, str],
                 pads: tuple[tuple[str, ...], tuple[str, ...]], angle: float,
                 frame: str) -> np.ndarray:
    """Where the pads' nearest points meet (their midpoint) at finger ``angle``, in the link
    ``frame`` (m)."""
    with _Client(urdf) as (client, body):
        links, joints = link_indices(client, body), joint_indices(client, body)
        for n in finger_joints:
            p.resetJointState(body, joints[n], float(angle), physicsClientId=client)
        _, a, b = _pad_gap(client, body, ([links[n] for n in pads[0]],
                                          [links[n] for n in pads[1]]))
        pos, quat = p.getLinkState(body, links[frame], computeForwardKinematics=True,
                                   physicsClientId=client)[4:6]
        inv_pos, inv_quat = p.invertTransform(pos, quat)
        mid = p.multiplyTransforms(inv_pos, inv_quat, ((a + b) / 2).tolist(), [0, 0, 0, 1])[0]
        return np.asarray(mid, float)


def always_touching(urdf: str, arm_joints: Sequence[str], lower: np.ndarray,
                    upper: np.ndarray, finger_joints: Sequence[str] = (),
                    finger_range: tuple[float, float] = (0.0, 0.0), samples: int = 300,
                    seed: int = 0) -> frozenset[frozenset[str]]:
    """Link-name pairs in contact in at least ``ALWAYS_SHARE`` of ``samples`` random
    configurations (fingers random too); parent-child pairs are left to pybullet's own
    exclusion (the planning scene loads with the same flags)."""
    rng = np.random.default_rng(seed)
    counts: dict[tuple[int, int], int] = {}
    with _Client(urdf, self_collision=True) as (client, body):
        links, joints = link_indices(client, body), joint_indices(client, body)
        names = {i: n for n, i in links.items()}
        arm = [joints[n] for n in arm_joints]
        fingers = [joints[n] for n in finger_joints]
        for _ in range(samples):
            q = rng.uniform(lower, upper)
            for j, v in zip(arm, q, strict=True):
                p.resetJointState(body, j, float(v), physicsClientId=client)
            f = float(rng.uniform(*finger_range))
            for j in fingers:
                p.resetJointState(body, j, f, physicsClientId=client)
            p.performCollisionDetection(physicsClientId=client)
            seen = {(min(c[3], c[4]), max(c[3], c[4]))
                    for c in p.getContactPoints(body, body, physicsClientId=client)
                    if c[8] <= 0.0}
            for pair in seen:
                counts[pair] = counts.get(pair, 0) + 1
    return frozenset(frozenset((names[a], names[b])) for (a, b), k in counts.items()
                     if k >= ALWAYS_SHARE * samples)


def reach(urdf: str, arm_joints: Sequence[str], tool_frame: str, lower: np.ndarray,
          upper: np.ndarray, samples: int = 4000, seed: int = 0) -> float:
    """The farthest the tool frame gets from the first arm joint's axis origin (m), over
    random configurations within the limits (pinocchio forward kinematics)."""
    import pinocchio as pin

    full = pin.buildModelFromUrdf(urdf)
    lock = [full.getJointId(n) for n in full.names if n not in arm_joints and n != "universe"]
    model = pin.buildReducedModel(full, lock, pin.neutral(full))
    data = model.createData()
    tool = model.getFrameId(tool_frame)
    first = model.getJointId(arm_joints[0])
    rng = np.random.default_rng(seed)
    best = 0.0
    for q in rng.uniform(lower, upper, (samples, len(arm_joints))):
        pin.framesForwardKinematics(model, data, q)
        d = data.oMf[tool].translation - data.oMi[first].translation
        best = max(best, float(np.linalg.norm(d)))
    return best


def place_base(client: int, body: int, position: Sequence[float], quat: Sequence[float]) -> None:
    """Put ``body``'s base LINK frame at (position, quat xyzw).  pybullet's
    resetBasePositionAndOrientation places the base's inertial frame, which loadURDF puts at
    the link's <inertial> origin: without composing it, a moved robot stands that far off
    (the Panda 5 cm low)."""
    local_pos, local_orn = p.getDynamicsInfo(body, -1, physicsClientId=client)[3:5]
    pos, orn = p.multiplyTransforms(list(position), list(quat), local_pos, local_orn)
    p.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=client)
