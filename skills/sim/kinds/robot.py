"""Kind ``robot``: the arm (a robot description: ``franka_panda``, ``kinova_jaco2`` or a .urdf
path relative to the world's folder; skills/robots), its mounting (a pedestal box, or a
wheelchair with the arm on its side), its base pose, optional arm joints / tool frame overrides
and named joint configurations (``home`` required: the arm starts there)."""

from __future__ import annotations

import difflib
import math
from pathlib import PurePosixPath
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, Field, model_validator

from adl_exec.worlds.fields import Ident, Name, Problem, Section, problems, vector
from adl_exec.worlds.kinds import EntitySection, WorldKind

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


class DriveRegion(Section):
    """Where on the floor the base may stand: world x and y intervals, m."""

    x: vector(2)                                         # m, [low, high]
    y: vector(2)                                         # m, [low, high]

    @model_validator(mode="after")
    def _ordered(self) -> DriveRegion:
        bad = [Problem((k,), f"[{v[0]:g}, {v[1]:g}]", "[low, high] with low < high")
               for k, v in (("x", self.x), ("y", self.y)) if not v[0] < v[1]]
        if bad:
            raise problems(bad)
        return self


class Drive(Section):
    """The wheelchair's drive: a ``holonomic`` base moves along any planar direction, a
    ``differential`` one turns on the spot and drives along its heading (x).  It moves at most
    ``max_speed`` m/s, ``max_yaw_rate`` deg/s, accelerating at ``max_accel`` m/s^2.  A base
    placement is searched among ``samples`` poses up to ``search_radius`` m and
    ``search_yaw`` deg from where it stands (inside ``region`` if given), ``clearance`` m
    from every obstacle.  With ``carries_cameras`` the world's cameras are mounted on the
    wheelchair and move with it."""

    model: Literal["holonomic", "differential"]
    max_speed: float = Field(0.15, gt=0.0, le=1.0)           # m/s
    max_yaw_rate: float = Field(20.0, gt=0.0, le=90.0)       # deg/s
    max_accel: float = Field(0.3, gt=0.0, le=2.0)            # m/s^2
    search_radius: float = Field(0.6, gt=0.0, le=3.0)        # m
    search_yaw: float = Field(20.0, ge=0.0, le=180.0)        # deg
    samples: int = Field(48, ge=1, le=500)
    clearance: float = Field(0.05, ge=0.0, le=0.5)           # m
    region: DriveRegion | None = None
    carries_cameras: bool = False      # the world's cameras ride on the wheelchair


class Wheelchair(Section):
    """A powered wheelchair the arm is fixed to, on the side of its seat: boxes for the seat,
    backrest, wheels and the arm's mounting post (the planner knows them).  ``seat_centre`` is
    where the seat's centre is in the arm base's frame (x forward, y left), m.  Without a
    ``drive`` it stands braked (a fixed mount)."""

    seat_centre: vector(2)                               # m
    seat_size: vector(2, gt=0.0, le=2.0) = [0.45, 0.45]  # m, x y
    seat_height: float = Field(0.50, gt=0.1, le=1.5)     # m above the floor
    wheel_diameter: float = Field(0.60, gt=0.1, le=1.5)  # m
    backrest_height: float = Field(0.55, gt=0.0, le=1.5) # m above the seat
    post_size: float = Field(0.10, gt=0.01, le=0.5)      # m, square section under the base
    drive: Drive | None = None


class Mount(Section):
    """The robot's own mounting geometry: known to the planner, not perceived."""

    pedestal: Pedestal | None = None
    wheelchair: Wheelchair | None = None


def _description(name: str) -> str:
    """A built-in description, or a .urdf relative to the world's folder (no absolute paths,
    no ``..``: a world must not make the simulator read any file on the machine)."""
    from skills.robots import builtin_names, is_urdf_path

    if name in builtin_names():
        return name
    parts = PurePosixPath(name.replace("\\", "/")).parts
    if is_urdf_path(name) and name.endswith(".urdf") and not name.startswith(("/", "\\")) \
            and ":" not in name and ".." not in parts:
        return name
    close = difflib.get_close_matches(name, builtin_names(), 1, 0.6)
    raise problems([Problem((), repr(name), f"one of {', '.join(builtin_names())}, or a .urdf "
                            "path relative to the world's folder",
                            f"did you mean '{close[0]}'?" if close else "")])


class RobotSection(EntitySection):
    """The arm: its description, base, mounting and named joint configurations (rad)."""

    description: Annotated[Name, AfterValidator(_description)]
    base: Base
    mount: Mount = Mount()
    arm_joints: list[Name] | None = None         # override the description's, in order
    tool_frame: Name | None = None               # override the description's tool link
    named_configs: dict[Ident, list[float]]      # rad, one value per joint

    @model_validator(mode="after")
    def _configs_fit_the_arm(self) -> RobotSection:
        from skills.robots import DescriptionError, is_urdf_path, load

        found: list[Problem] = []
        if self.mount.pedestal is not None and self.mount.wheelchair is not None:
            found.append(Problem(("mount",), "a pedestal and a wheelchair",
                                 "one mounting: pedestal or wheelchair"))
        if self.description.endswith(".urdf") and is_urdf_path(self.description):
            limits = None       # read when the world is built (the file is found then)
        else:
            try:
                desc = load(self.description, tuple(self.arm_joints or ()) or None,
                            self.tool_frame)
            except DescriptionError as exc:
                raise problems([Problem(("arm_joints",) if self.arm_joints else (),
                                        str(exc), "joints and a tool frame of the robot")]
                               ) from exc
            limits = tuple(zip(desc.lower.tolist(), desc.upper.tolist(), strict=True))
        if START_CONFIG not in self.named_configs:
            close = difflib.get_close_matches(START_CONFIG, list(self.named_configs), 1, 0.6)
            at = ("named_configs", close[0]) if close else ("named_configs",)
            found.append(Problem(at, f"named configs without '{START_CONFIG}'",
                                 f"a '{START_CONFIG}' configuration: the arm starts there",
                                 f"did you mean '{START_CONFIG}'?" if close else ""))
        for name, q in self.named_configs.items():
            if limits is None:
                continue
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
        from adl_exec.geometry import Pose
        from skills.robots import load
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
            self.pedestal = Pose(centre, np.array([0, 0, 0, 1.0]))
            boxes.append(("pedestal", self.pedestal, half))
        if section.mount.wheelchair is not None:
            boxes += wheelchair_boxes(section.mount.wheelchair, self.base)
        built = [_build_box(ctx.client, *b) for b in boxes]
        self.mount = tuple(box for _, box in built)
        self.named_configs = {k: np.array(v, float) for k, v in section.named_configs.items()}
        name = section.description
        if name.endswith(".urdf") and ctx.world_dir is not None \
                and (ctx.world_dir / name).is_file():
            name = str(ctx.world_dir / name)
        self.description = load(name, tuple(section.arm_joints or ()) or None,
                                section.tool_frame)
        home = self.named_configs[START_CONFIG]
        if len(home) != self.description.dof:
            raise ValueError(f"robot {section.name}: '{START_CONFIG}' has {len(home)} values, "
                             f"{self.description.name} has {self.description.dof} arm joints")
        self.robot = SimRobot(ctx.client, self.base, home, ctx.dt,
                              description=self.description)
        self.drive = None       # skills.sim.base_drive.BaseDrive of a wheelchair that drives
        self._entities: dict[str, Any] | None = None
        chair = section.mount.wheelchair
        if chair is not None and chair.drive is not None:
            from skills.sim.base_drive import BaseDrive

            self._entities = ctx.entities if chair.drive.carries_cameras else None
            T_base_world = np.linalg.inv(self.base.matrix())
            self.drive = BaseDrive(ctx.client, self.robot,
                                   [(body, T_base_world @ box.T_world_box) for body, box in built],
                                   drive_spec(chair.drive))

    def before_step(self, t: float) -> None:
        if self.drive is not None:
            if self._entities is not None:   # the cameras are built after the robot
                self.drive.carry([e.camera for e in self._entities.values()
                                  if e.kind == "camera"])
                self._entities = None
            self.drive.step(t)
        self.robot.step(t)

    def after_step(self, t: float) -> None:
        self.robot.after_step(t)
        if self.drive is not None:
            self.drive.after_step(t)

    def arm_speed(self) -> float:
        """Fastest joint speed (rad/s) the last step."""
        return float(np.max(np.abs(self.robot._last_qd)))

    def measures(self) -> dict[str, Any]:
        _, qd = self.robot.joint_state()
        out: dict[str, Any] = {"arm_speed_at_end_rad_s": round(float(np.max(np.abs(qd))), 4)}
        if self.drive is not None:
            out["base_motion"] = self.drive.measures()
        return out

    def touchable(self) -> frozenset[int]:
        return frozenset()


def wheelchair_boxes(chair: Wheelchair, base: Any) -> list[tuple[str, Any, np.ndarray]]:
    """(name, centre pose, half extents) of the wheelchair's boxes, placed from the arm's base
    pose: seat, backrest, the two drive wheels and the arm's post (floor to under the base)."""
    from adl_exec.geometry import Pose

    R = base.matrix()[:3, :3]
    sx, sy = chair.seat_size
    cx, cy = chair.seat_centre
    h, r = chair.seat_height, chair.wheel_diameter / 2
    ground = np.array([base.position[0], base.position[1], 0.0])
    post_h = float(base.position[2]) - PEDESTAL_GAP
    local = [("wheelchair:seat", (cx, cy, h - 0.04), (sx / 2, sy / 2, 0.04)),
             ("wheelchair:backrest", (cx - sx / 2 - 0.03, cy, h + chair.backrest_height / 2),
              (0.03, sy / 2, chair.backrest_height / 2)),
             ("wheelchair:wheel_left", (cx - 0.05, cy + sy / 2 + 0.04, r), (r, 0.02, r)),
             ("wheelchair:wheel_right", (cx - 0.05, cy - sy / 2 - 0.04, r), (r, 0.02, r)),
             ("wheelchair:post", (0.0, 0.0, post_h / 2),
              (chair.post_size / 2, chair.post_size / 2, post_h / 2))]
    out = []
    for name, at, half in local:
        centre = ground + R @ np.array(at, float)
        out.append((name, Pose(centre, base.quat.copy()), np.array(half, float)))
    return out


def drive_spec(drive: Drive) -> Any:
    """The drive section as the ``Base`` device states it (SI units, rad)."""
    from adl_exec.interfaces import DriveSpec

    region = None if drive.region is None else (tuple(drive.region.x), tuple(drive.region.y))
    return DriveSpec(drive.model, drive.max_speed, math.radians(drive.max_yaw_rate),
                     drive.max_accel, drive.search_radius, math.radians(drive.search_yaw),
                     drive.samples, drive.clearance, region, drive.carries_cameras)


def _build_box(client: int, name: str, pose: Any, half: np.ndarray) -> tuple[int, Any]:
    """A static box of the mounting in the simulated world: its body, and its MountBox for the
    planner."""
    import pybullet as p

    from adl_exec.interfaces import MountBox

    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half.tolist(), physicsClientId=client)
    visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half.tolist(),
                                 rgbaColor=[0.3, 0.3, 0.35, 1], physicsClientId=client)
    body = p.createMultiBody(0, shape, visual, pose.position.tolist(), pose.quat.tolist(),
                             physicsClientId=client)
    return body, MountBox(name, pose.matrix(), half)


def build(section: RobotSection, ctx: Any) -> RobotEntity:
    return RobotEntity(section, ctx)


KIND = WorldKind("robot", RobotSection, "skills.sim.kinds.robot:build",
                 doc="the arm (franka_panda, kinova_jaco2 or a URDF), its pedestal or "
                     "wheelchair, base pose and named configs")
