"""Kind ``robot``: the arm, its mounting (a pedestal box), its base pose and named joint
configurations (``home`` required: the arm starts there)."""

from __future__ import annotations

import difflib
import math
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from adl_exec.worlds.fields import Ident, Problem, Section, problems, vector
from adl_exec.worlds.kinds import EntitySection, WorldKind

# Joint position limits (rad) per description, from pybullet_data's franka_panda/panda.urdf
# (the model SimRobot loads); a named configuration must have one value per joint, inside them.
JOINT_LIMITS: dict[str, tuple[tuple[float, float], ...]] = {
    "franka_panda": ((-2.9671, 2.9671), (-1.8326, 1.8326), (-2.9671, 2.9671), (-3.1416, 0.0),
                     (-2.9671, 2.9671), (-0.0873, 3.8223), (-2.9671, 2.9671)),
}
LIMIT_SLACK = 1e-6     # rad: a value written with the limit's own digits is inside it
START_CONFIG = "home"  # the arm starts at this named configuration
PEDESTAL_GAP = 0.002   # m between the pedestal's top and the base


class Base(Section):
    """Where the robot's base stands in the world (fixed, not randomised)."""

    position: vector(3)                                  # m
    yaw_deg: float = Field(0.0, ge=-360.0, le=360.0)     # about world z


class Pedestal(Section):
    """A box under the base."""

    size: vector(3, gt=0.0, le=5.0)                      # m, x y z


class Mount(Section):
    """The robot's own mounting geometry: known to the planner, not perceived."""

    pedestal: Pedestal | None = None


class RobotSection(EntitySection):
    """The arm: its description, base, mounting and named joint configurations (rad)."""

    description: Literal["franka_panda"]
    base: Base
    mount: Mount = Mount()
    named_configs: dict[Ident, list[float]]      # rad, one value per joint

    @model_validator(mode="after")
    def _configs_fit_the_arm(self) -> RobotSection:
        limits = JOINT_LIMITS[self.description]
        found: list[Problem] = []
        if START_CONFIG not in self.named_configs:
            close = difflib.get_close_matches(START_CONFIG, list(self.named_configs), 1, 0.6)
            at = ("named_configs", close[0]) if close else ("named_configs",)
            found.append(Problem(at, f"named configs without '{START_CONFIG}'",
                                 f"a '{START_CONFIG}' configuration: the arm starts there",
                                 f"did you mean '{START_CONFIG}'?" if close else ""))
        for name, q in self.named_configs.items():
            if len(q) != len(limits):
                found.append(Problem(("named_configs", name),
                                     f"a configuration of {len(q)} joint value(s)",
                                     f"{len(limits)} values, one per joint of "
                                     f"{self.description}"))
                continue
            for j, (v, (lo, hi)) in enumerate(zip(q, limits, strict=True)):
                if not lo - LIMIT_SLACK <= v <= hi + LIMIT_SLACK:
                    found.append(Problem(("named_configs", name, j), f"{v:g} rad for joint {j + 1}",
                                         f"a value in [{lo:g}, {hi:g}] (the joint's limits)"))
        if found:
            raise problems(found)
        return self


class RobotEntity:
    """The built arm: ``robot`` (SimRobot), ``base`` (Pose), ``mount`` (MountBoxes),
    ``named_configs`` (name -> q, rad)."""

    kind = "robot"

    def __init__(self, section: RobotSection, ctx: Any) -> None:
        import pybullet as p

        from adl_exec.geometry import Pose
        from adl_exec.interfaces import MountBox
        from skills.sim.robot import SimRobot

        self.name = section.name
        yaw = math.radians(section.base.yaw_deg)
        self.base = Pose(np.array(section.base.position, float),
                         np.array([0, 0, math.sin(yaw / 2), math.cos(yaw / 2)]))
        self.pedestal: Pose | None = None
        boxes = []
        if section.mount.pedestal is not None:
            half = np.array(section.mount.pedestal.size, float) / 2
            centre = self.base.position - np.array([0, 0, half[2] + PEDESTAL_GAP])
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half.tolist(),
                                           physicsClientId=ctx.client)
            visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half.tolist(),
                                         rgbaColor=[0.3, 0.3, 0.35, 1], physicsClientId=ctx.client)
            p.createMultiBody(0, shape, visual, centre.tolist(), physicsClientId=ctx.client)
            self.pedestal = Pose(centre, np.array([0, 0, 0, 1.0]))
            boxes.append(MountBox("pedestal", self.pedestal.matrix(), half))
        self.mount = tuple(boxes)
        self.named_configs = {k: np.array(v, float) for k, v in section.named_configs.items()}
        self.robot = SimRobot(ctx.client, self.base, self.named_configs[START_CONFIG], ctx.dt)

    def before_step(self, t: float) -> None:
        self.robot.step(t)

    def after_step(self, t: float) -> None:
        self.robot.after_step(t)

    def arm_speed(self) -> float:
        """Fastest joint speed (rad/s) the last step."""
        return float(np.max(np.abs(self.robot._last_qd)))

    def measures(self) -> dict[str, Any]:
        _, qd = self.robot.joint_state()
        return {"arm_speed_at_end_rad_s": round(float(np.max(np.abs(qd))), 4)}

    def touchable(self) -> frozenset[int]:
        return frozenset()


def build(section: RobotSection, ctx: Any) -> RobotEntity:
    return RobotEntity(section, ctx)


KIND = WorldKind("robot", RobotSection, "skills.sim.kinds.robot:build",
                 doc="the arm (franka_panda), its pedestal, base pose and named configs")
