"""Keep a CoalScene a mirror of a PlanningScene: base, obstacles, held parts, finger opening.

The planning scene is what perception and the skills edit (obstacles added, moved, removed,
objects attached to the hand, the fingers set); ``mirror`` brings the coal scene to the same
state before a plan, touching only what changed (an obstacle whose shape tuple is the one
seen last time is unchanged: PlanningScene replaces the tuple on every edit).
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from skills.motion.coal_scene import CoalScene
from skills.motion.scene import PlanningScene


def _held_shape(scene: PlanningScene, body: int) -> tuple[int, list[float]]:
    """A held part's pybullet kind and PlanningScene.attach dims: box half extents,
    cylinder (radius, length)."""
    kind, dims = p.getCollisionShapeData(body, -1, physicsClientId=scene.client)[0][2:4]
    if kind == p.GEOM_BOX:
        return kind, [float(v) / 2.0 for v in dims]
    if kind == p.GEOM_CYLINDER:
        return kind, [float(dims[1]), float(dims[0])]
    raise ValueError(f"held part body {body}: geometry kind {kind} is not a box or cylinder")


def mirror(coal: CoalScene, scene: PlanningScene) -> CoalScene:
    """``coal`` brought to ``scene``'s base pose, obstacles, held parts and finger joints;
    returned."""
    if not np.allclose(coal.base.matrix(), scene.base.matrix(), atol=1e-9):
        coal.set_base(scene.base)              # the base drove: every placement changes
    seen = coal.mirrored
    shapes = scene._shapes                     # noqa: SLF001 - read only, the scene's record
    for name in [n for n in coal.obstacles if n not in shapes]:
        coal.remove(name)
        seen.pop(name, None)
    for name, spec in shapes.items():
        if seen.get(name) is spec:
            continue
        kind, dims, pose = spec
        old = coal.obstacles.get(name)
        if old is not None and old[0] == kind and old[1] == dims:
            coal.move(name, pose)
        else:
            coal._add(name, (kind, list(dims), pose))     # noqa: SLF001 - our own module
        seen[name] = spec
    held = {name: (body, T) for name, (body, T) in scene.attached.items()}
    for name in [n for n in coal.attached if n not in held]:
        coal.detach(name)
    for name, (body, T) in held.items():
        kind, dims = _held_shape(scene, body)
        mine = coal.attached.get(name)
        if mine is None or mine[0] != kind or mine[1] != dims or not np.array_equal(mine[2], T):
            coal.attach(name, kind, dims, T)
    for iq, j in zip(coal.robot.finger_q, scene.idx.finger_joints, strict=True):
        if iq >= 0:
            coal.set_finger_joint(int(iq), p.getJointState(scene.robot, j,
                                                           physicsClientId=scene.client)[0])
    return coal
