"""Kind ``camera``: the RGB-D camera (intrinsics, depth noise, pose, named ``views``)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, model_validator

from adl_exec.worlds.fields import Ident, Problem, problems, vector
from adl_exec.worlds.kinds import EntitySection, WorldKind
from adl_exec.worlds.sections import PIXELS, Noise, View, view_problem
from skills.sim.kinds.base import Entity


class CameraSection(EntitySection):
    """The head RGB-D camera: image size, field of view, pose, depth range, views and noise.
    Defaults are skills/sim/camera.py's (tests/test_world_schema.py checks they agree)."""

    model: Literal["primesense"] = "primesense"
    width: int = Field(ge=PIXELS["ge"], le=PIXELS["le"])         # px
    height: int = Field(ge=PIXELS["ge"], le=PIXELS["le"])        # px
    vertical_fov_deg: float = Field(45.0, gt=0.0, lt=180.0)
    position: vector(3) = [0.0, 0.0, 1.0]
    look_at: vector(3) = [1.0, 0.0, 1.0]
    near: float = Field(0.3, gt=0.0, le=100.0)                   # m, depth range
    far: float = Field(4.0, gt=0.0, le=1000.0)
    views: dict[Ident, View] = {}                                # named poses for lookAt
    noise: Noise | None = None

    @model_validator(mode="after")
    def _consistent(self) -> CameraSection:
        found: list[Problem] = []
        if not self.near < self.far:
            found.append(Problem(("far",), f"far {self.far:g} not beyond near {self.near:g}",
                                 "near < far"))
        problem = view_problem(self.position, self.look_at)
        if problem:
            found.append(problem)
        if found:
            raise problems(found)
        return self


def camera_config(section: CameraSection) -> dict[str, Any]:
    """The dict skills/sim/camera.RGBDCamera (and the SimCamera adapter) read."""
    cfg = section.model_dump(exclude={"kind", "settle_s"}, exclude_unset=True)
    return cfg


class CameraEntity(Entity):
    """The camera: no per-step work (it renders only when a skill captures), no measures."""

    kind = "camera"

    def __init__(self, section: CameraSection, ctx: Any) -> None:
        from skills.sim.camera import RGBDCamera

        super().__init__(section.name)
        self.config = camera_config(section)
        self.camera = RGBDCamera(ctx.client, self.config, ctx.rng)


def build(section: CameraSection, ctx: Any) -> CameraEntity:
    return CameraEntity(section, ctx)


KIND = WorldKind("camera", CameraSection, "skills.sim.kinds.camera:build",
                 doc="an RGB-D camera with intrinsics, depth noise, pose and named views")
