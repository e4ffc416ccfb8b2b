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
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, Protocol, runtime_checkable

import numpy as np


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


# Value types that ports may carry.  A tree that wires an output of one type into an input of
# another fails at validation.  "Any" matches everything; "Symbol" is a bare name from the tree.
# A parameter may accept alternatives, written "A|B" (each one a name from this table).
VALUE_TYPES: dict[str, str] = {
    "Any": "anything",
    "Symbol": "a symbolic object name from the tree (e.g. gripper, handle)",
    "float": "a number",
    "int": "an integer",
    "bool": "true or false",
    "str": "text",
    "Pose": "an end-effector / object pose (adl_exec.geometry.Pose)",
    "JointConfig": "a joint configuration of the arm (numpy array, radians)",
    "Trajectory": "a time-parameterised joint trajectory (skills.motion.types.Trajectory)",
    "HandleEstimate": "a perceived door handle (skills.perception.types.HandleEstimate)",
    "DoorEstimate": "a perceived door plane and hinge (skills.perception.types.DoorEstimate)",
    "Grasp": "a grasp: pre-grasp, grasp and post-grasp poses with their joint solutions",
    "Constraints": "task constraints on a motion (skills.motion.constraints.Constraints)",
    "SpoonEstimate": "a perceived spoon (skills.perception.types.SpoonEstimate)",
    "BowlEstimate": "a perceived bowl (skills.perception.types.BowlEstimate)",
    "ObjectPose": "a perceived known object's pose (skills.perception.types.ObjectPose)",
    "MouthEstimate": "a perceived mouth target of the user (skills.perception.types.MouthEstimate)",
    "FoodCheck": "what the camera saw on the spoon (skills.perception.types.FoodCheck)",
    "HeldObject": "an object held in the gripper and its pose in the hand "
                  "(skills.motion.values.HeldObject)",
}


def alternatives(type_name: str) -> tuple[str, ...]:
    """The types a (possibly union) type name stands for: ``"A|B"`` -> ("A", "B")."""
    return tuple(t.strip() for t in type_name.split("|"))


def known_type(type_name: str) -> bool:
    """True when every alternative of ``type_name`` is a value type of VALUE_TYPES."""
    return all(t in VALUE_TYPES for t in alternatives(type_name))


def types_compatible(produced: str, expected: str) -> bool:
    """True when a value of type ``produced`` may feed a parameter of type ``expected``.

    ``expected`` may be a union "A|B": any alternative will do.  A union ``produced`` fits only
    when each of its alternatives does, since the value may turn out to be any of them.
    """
    wanted = alternatives(expected)
    if produced == expected or "Any" in wanted:
        return True
    return all(p == "Any" or p in wanted for p in alternatives(produced))


@runtime_checkable
class Backend(Protocol):
    """What the executive needs from a simulator or robot backend: a clock and a stepper."""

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
    """Everything a skill may use.  ``backend`` is the sim (or robot) interface.

    ``user_events`` is the inbox of what the user said that is not a control command (e.g.
    ``{"event": "done", "t": 12.3, "source": "the user (serve)"}``, ``t`` in sim seconds): the
    runner appends, skills only read -- so several skills may wait on the same event.
    """

    backend: Any
    config: dict[str, Any] = field(default_factory=dict)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    faults: Any = field(default_factory=NoFaults)
    events: EventSink = field(default_factory=NullEvents)
    user_events: list[dict[str, Any]] = field(default_factory=list)


class Skill:
    """Base class of every skill.  Subclasses set the class attributes and override ``start``.

    Long-running skills (``long_running = True``) return RUNNING from ``start`` and override
    ``tick`` and ``halt``.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    params: ClassVar[tuple[Param, ...]] = ()
    long_running: ClassVar[bool] = False

    def __init__(self, ctx: SkillContext) -> None:
        self.ctx = ctx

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
