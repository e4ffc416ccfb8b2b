"""Fake skills and a fake backend for core tests (no simulator needed)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from adl_exec.registry import SkillRegistry
from adl_exec.skill import Param, Skill, SkillResult


class FakeBackend:
    """A clock that only moves when advanced, and counters for brake/close."""

    dt = 1 / 240    # s: it also serves as the skills' clock (adl_exec.interfaces.Clock)

    def __init__(self) -> None:
        self.time = 0.0
        self.brakes = 0
        self.closed = False
        self.snapshots: list[str] = []

    def advance(self, seconds: float) -> None:
        self.time += seconds

    def devices(self) -> Any:
        """Only a clock for the skills (a fake has no arm or camera); the fake is its own."""
        return SimpleNamespace(clock=self)

    def brake(self) -> None:
        self.brakes += 1

    def close(self) -> None:
        self.closed = True

    def measures(self) -> dict[str, Any]:
        return {"door_angle_deg": 21.5}


class Script:
    """Scripted behaviour shared by the fake skills: name -> list of results / settings."""

    def __init__(self) -> None:
        self.fail: dict[str, str] = {}      # skill name -> failure reason
        self.ticks: dict[str, int] = {}     # skill name -> RUNNING ticks before success
        self.raises: dict[str, Exception] = {}
        self.calls: list[tuple[str, dict[str, Any]]] = []
        self.halts: list[str] = []


def make_skills(script: Script) -> list[type[Skill]]:
    """Fake versions of the door skills, all reading ``script``."""

    class Base(Skill):
        outs: dict[str, Any] = {}

        def start(self, inputs: dict[str, Any]) -> SkillResult:
            script.calls.append((self.name, dict(inputs)))
            if self.name in script.raises:
                raise script.raises[self.name]
            self.left = script.ticks.get(self.name, 0)
            return self._step()

        def _step(self) -> SkillResult:
            if self.left > 0:
                self.left -= 1
                return SkillResult.running()
            if self.name in script.fail:
                return SkillResult.failure(script.fail[self.name])
            return SkillResult.success(**{p.name: self.outs.get(p.name, p.name)
                                          for p in self.outputs()})

        def tick(self) -> SkillResult:
            return self._step()

        def halt(self) -> None:
            script.halts.append(self.name)

        def resume(self) -> None:
            if f"{self.name}.resume" in script.raises:
                raise script.raises[f"{self.name}.resume"]

    def skill(name: str, params: tuple[Param, ...], outs: dict[str, Any] | None = None,
              long: bool = False) -> type[Skill]:
        return type(name, (Base,), {"name": name, "description": f"fake {name}",
                                    "params": params, "outs": outs or {},
                                    "long_running": long})

    P = Param
    return [
        skill("detect_handle", (P("handle", "HandleEstimate", "out"),
                                P("door", "DoorEstimate", "out"))),
        skill("updatePlanningScene", (P("door", "DoorEstimate"), P("handle", "HandleEstimate"))),
        skill("isGraspPossible", (P("grasp", "Grasp", "out"), P("obj", "HandleEstimate"))),
        skill("isMotionPossible", (P("traj", "Trajectory", "out"), P("start", "Any"),
                                   P("goal", "Any")), {"traj": np.zeros((3, 2))}),
        skill("isTurnPossible", (P("traj", "Trajectory", "out"), P("goal", "Pose", "out"),
                                 P("handle", "HandleEstimate"), P("start", "Any"),
                                 P("angle_deg", "float"))),
        skill("isPullPossible", (P("traj", "Trajectory", "out"), P("goal", "Pose", "out"),
                                 P("door", "DoorEstimate"), P("start", "Any"),
                                 P("angle_deg", "float"))),
        skill("isRetreatPossible", (P("traj", "Trajectory", "out"), P("goal", "Pose", "out"),
                                    P("start", "Any"), P("distance", "float"))),
        skill("execute", (P("traj", "Trajectory"),), long=True),
        skill("openGripper", (P("gripper", "Symbol"),)),
        skill("closeGripper", (P("gripper", "Symbol"),)),
        skill("graspHeld", (P("obj", "Any"), P("gripper", "Symbol"))),
        skill("handleTurned", (P("handle", "HandleEstimate"),)),
        skill("doorOpened", (P("door", "DoorEstimate"),)),
        skill("countTo", (P("n", "int"), P("total", "int", "out")), long=True),
    ]


# ---- pytest fixtures shared by tests/test_core_*.py (imported explicitly, no conftest.py)

FIXTURES = Path(__file__).parent / "fixtures"


@pytest.fixture
def script() -> Script:
    return Script()


@pytest.fixture
def registry(script: Script) -> SkillRegistry:
    return SkillRegistry(make_skills(script), discover=False)


@pytest.fixture
def backend() -> FakeBackend:
    return FakeBackend()


@pytest.fixture
def fixtures() -> Path:
    return FIXTURES


__all__ = ["FakeBackend", "Script", "make_skills", "backend", "fixtures", "registry", "script"]


def make_entry_skills(*names: str) -> list[type[Skill]]:
    """Fake skills that read and write world-model entries (for validate's entry checks);
    ``names`` picks some of them (default: all)."""
    from adl_exec.worldmodel import Entry

    class Base(Skill):
        def start(self, inputs: dict[str, Any]) -> SkillResult:
            return SkillResult.success()

    def skill(name: str, **decl: Any) -> type[Skill]:
        return type(name, (Base,), {"name": name, "description": f"fake {name}",
                                    "params": (Param("obj", "Symbol"),), **decl})

    held = Entry("held", "HeldObject", "the object in the hand")
    every = [
        skill("holdThing", writes=(held,)),
        skill("isFoodOn", reads=("held",)),
        skill("holdAsPose", writes=(Entry("held", "Pose"),)),
        skill("writeOdd", writes=(Entry("odd", "Oddity"),)),
        skill("peekHeld", reads_optional=("held",)),
    ]
    return [c for c in every if not names or c.name in names]
