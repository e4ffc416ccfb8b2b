"""The skill plug-in contract: what a skill declares, what it receives, what it returns.

A skill is a small class with a name, a one-line description and an ordered list of typed
parameters (inputs and outputs).  The executive calls ``start`` once with the bound inputs;
an immediate skill answers SUCCESS or FAILURE at once, a long-running one answers RUNNING and
is then ``tick``-ed once per behaviour-tree tick until it finishes, or ``halt``-ed (which must
leave the robot safe: braked to a stop).  Skills get everything through the ``SkillContext``
they are built with -- no globals -- and never read the simulator's ground truth.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, Protocol, runtime_checkable

import numpy as np

from adl_exec.interfaces import Arm, Base, Clock, Gripper, RGBDCamera, RobotModel
from adl_exec.values import VALUE_TYPES as VALUE_TYPES  # value types: adl_exec/values.py
from adl_exec.values import alternatives as alternatives
from adl_exec.values import known_type as known_type
from adl_exec.values import types_compatible as types_compatible
from adl_exec.worldmodel import Entry, WorldModel, WorldView


class Status(enum.Enum):
    """Outcome of a skill call (mirrors py_trees' statuses without depending on them)."""

    SUCCESS = "success"
    FAILURE = "failure"
    RUNNING = "running"


@dataclass(frozen=True)
class Param:
    """One typed parameter of a skill.  ``type`` is a value-type name such as ``Pose``."""

    name: str
    type: str
    direction: Literal["in", "out"] = "in"
    description: str = ""


@dataclass
class SkillResult:
    """What ``start``/``tick`` return.  ``outputs`` is keyed by output parameter name."""

    status: Status
    outputs: dict[str, Any] = field(default_factory=dict)
    reason: str = ""
    info: dict[str, Any] = field(default_factory=dict)  # extra numbers for the event log

    @classmethod
    def success(cls, reason: str = "", **outputs: Any) -> SkillResult:
        return cls(Status.SUCCESS, outputs, reason)

    @classmethod
    def failure(cls, reason: str, **info: Any) -> SkillResult:
        return cls(Status.FAILURE, {}, reason, info)

    @classmethod
    def running(cls, **info: Any) -> SkillResult:
        return cls(Status.RUNNING, {}, "", info)


@runtime_checkable
class Backend(Protocol):
    """What the runner needs from a simulator or robot backend: a clock, a stepper, the
    devices it hands to skills, and the evaluator it keeps for itself."""

    @property
    def time(self) -> float:
        """Simulated seconds since the world was built."""
        ...

    def advance(self, seconds: float) -> None:
        """Step the physics forward by ``seconds`` (whole physics steps)."""
        ...

    def brake(self) -> None:
        """Bring the arm to a stop within its limits (used on halt / stop)."""
        ...

    def close(self) -> None: ...


class EventSink(Protocol):
    def event(self, kind: str, **fields: Any) -> None: ...


class NullEvents:
    """An event sink that drops everything (for tests and tools)."""

    def event(self, kind: str, **fields: Any) -> None:
        return None


class NoFaults:
    """The fault injector used when no faults are configured: never injects anything."""

    def check(self, point: str, **info: Any) -> Any | None:
        return None


@dataclass
class SkillContext:
    """Everything a skill may use, and nothing else: the devices (typed Protocols from
    adl_exec/interfaces.py; ``base`` only on a mobile mount), the robot model, the clock, the
    robot-side motion service (the planning scene every motion skill shares), the world model,
    the run's seed and random generator, and the event sink.  The simulator's truth is not
    reachable from here.

    ``params`` are per-skill parameter overrides from YAML (skill name -> field -> value).
    ``object_models`` are what the robot was given offline to know objects by sight (name ->
    model, e.g. a keypoint model built from views of the object alone): read-only, and not
    part of the world model, which a reset clears.
    ``user_events`` is the inbox of what the user said that is not a control command (e.g.
    ``{"event": "done", "t": 12.3, "source": "the user (serve)"}``, ``t`` in sim seconds): the
    runner appends, skills only read -- so several skills may wait on the same event.
    """

    clock: Clock | None = None
    arm: Arm | None = None
    gripper: Gripper | None = None
    camera: RGBDCamera | None = None
    model: RobotModel | None = None
    base: Base | None = None   # the mobile base the arm is on; None: a fixed mount
    motion: Any = None     # skills.motion.service.MotionService, made on first use
    world_model: WorldModel = field(default_factory=WorldModel)
    params: dict[str, dict[str, Any]] = field(default_factory=dict)
    object_models: Mapping[str, Any] = field(default_factory=dict)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    seed: int = 0
    events: EventSink = field(default_factory=NullEvents)
    user_events: list[dict[str, Any]] = field(default_factory=list)

    @property
    def time(self) -> float:
        """The clock's time in s (0 without a clock, e.g. when building a tree offline)."""
        return float(self.clock.time) if self.clock is not None else 0.0

    def reset(self) -> None:
        """Forget what the last task left: the world model and the user's inbox."""
        self.world_model.clear()
        self.user_events.clear()


class Skill:
    """Base class of every skill.  Subclasses set the class attributes and override ``start``.

    Long-running skills (``long_running = True``) return RUNNING from ``start`` and override
    ``tick`` and ``halt``.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    params: ClassVar[tuple[Param, ...]] = ()
    long_running: ClassVar[bool] = False
    # world-model entries this skill writes (with their types) and reads (by name); reads in
    # ``reads_optional`` may find nothing written (adl_exec/worldmodel.py)
    writes: ClassVar[tuple[Entry, ...]] = ()
    reads: ClassVar[tuple[str, ...]] = ()
    reads_optional: ClassVar[tuple[str, ...]] = ()

    def __init__(self, ctx: SkillContext) -> None:
        self.ctx = ctx
        self.world: WorldView = ctx.world_model.view(
            self.name, tuple(self.reads) + tuple(self.reads_optional),
            tuple(e.name for e in self.writes))

    @classmethod
    def inputs(cls) -> tuple[Param, ...]:
        return tuple(p for p in cls.params if p.direction == "in")

    @classmethod
    def outputs(cls) -> tuple[Param, ...]:
        return tuple(p for p in cls.params if p.direction == "out")

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        raise NotImplementedError

    def tick(self) -> SkillResult:
        return SkillResult.failure(f"skill {self.name!r} is not long-running and cannot be ticked")

    def halt(self) -> None:
        """Stop whatever is running and leave the robot safe.  Default: nothing to stop."""
        return None
