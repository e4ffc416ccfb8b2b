"""Kind ``urdf``: a body loaded from a URDF file (relative to the world file's folder or
pybullet_data), with a (possibly randomised) pose, a scale, fixed or free."""

from __future__ import annotations

from pathlib import PurePosixPath
from typing import Annotated, Any

from pydantic import AfterValidator, Field

from adl_exec.worlds.fields import Name, Problem, problems
from adl_exec.worlds.kinds import EntitySection, WorldKind
from adl_exec.worlds.sections import Placement
from skills.sim.kinds.base import Entity, draw_placement


def _relative(path: str) -> str:
    """A URDF is named relative to the world's folder (or pybullet_data): no absolute paths,
    no ``..`` (a world must not make the simulator read any file on the machine)."""
    parts = PurePosixPath(path.replace("\\", "/")).parts
    if path.startswith(("/", "\\")) or ":" in path or ".." in parts or \
            not path.endswith(".urdf"):
        raise problems([Problem((), repr(path), "a .urdf path relative to the world's folder, "
                                "without '..'{for}")])
    return path


class UrdfSection(EntitySection):
    """``file`` (a .urdf), ``pose``, ``scale`` (global scaling) and ``fixed``."""

    file: Annotated[Name, AfterValidator(_relative)]
    pose: Placement
    scale: float = Field(1.0, gt=0.0, le=100.0)
    fixed: bool = True


class UrdfBody(Entity):
    """``body``, its drawn ``pose``; joints are left free (their motors off)."""

    kind = "urdf"

    def __init__(self, section: UrdfSection, ctx: Any) -> None:
        import pybullet as p

        from skills.sim.urdf import free_joints

        super().__init__(section.name)
        self.client = ctx.client
        self.pose = draw_placement(section.pose, ctx.rng)
        path = section.file
        if ctx.world_dir is not None and (ctx.world_dir / path).exists():
            path = str(ctx.world_dir / path)
        self.body = p.loadURDF(path, self.pose.position.tolist(), self.pose.quat.tolist(),
                               useFixedBase=section.fixed, globalScaling=section.scale,
                               physicsClientId=ctx.client)
        free_joints(ctx.client, self.body)
        self.fixed = section.fixed

    def measures(self) -> dict[str, Any]:
        import pybullet as p

        if self.fixed:
            return {}
        pos, _ = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        return {f"{self.name}_position_m": [round(v, 4) for v in pos]}

    def touchable(self) -> frozenset[int]:
        return frozenset({self.body})


def build(section: UrdfSection, ctx: Any) -> UrdfBody:
    return UrdfBody(section, ctx)


KIND = WorldKind("urdf", UrdfSection, "skills.sim.kinds.urdf_file:build",
                 doc="a body from a URDF file (pose ranges, scale, fixed or free)")
