"""The pybullet backend: builds a world's entities in order, owns the clock, steps the physics.

A world is a list of entities, each built by its kind (``adl_exec.world_kinds`` entry points,
skills/sim/kinds/); the backend knows no task.  Each step it runs the active sim faults, every
entity's ``before_step``, the physics step, every entity's ``after_step`` (the safety monitor
right after the arm's sensors) -- and it merges the entities' ``measures``.

Devices (``devices()``: arm, gripper, camera, robot model, clock; skills/sim/devices.py) are
what skills get.  The backend itself is the ``Evaluator`` of adl_exec/interfaces.py (measures,
safety, note_action, note_stop, user_commands, snapshot), held by the runner only.  ``inject``
is the hook for sim-level faults (skills/sim/faults.py).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p
import pybullet_data

from adl_exec.worlds.kinds import world_kind
from skills.sim.camera import RGBDCamera, enable_egl
from skills.sim.faults import SimFault, make_sim_fault
from skills.sim.kinds.base import BuildContext, Entity
from skills.sim.objects import AssetDir
from skills.sim.quiet import quiet_c_output
from skills.sim.robot import SimRobot
from skills.sim.safety import SafetyMonitor


class PybulletBackend:
    """A simulated world: physics client and the entities of the world file, in order."""

    def __init__(self, world: dict[str, Any], seed: int, gui: bool = False,
                 world_dir: Path | None = None) -> None:
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        physics = world.get("physics", {}) or {}
        self.dt = 1.0 / float(physics.get("rate_hz", 240))
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        if not gui:   # software-GL renderer: ~2x faster frames; must precede any body
            with quiet_c_output():
                enable_egl(self.client)
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self.client)
        p.setGravity(0, 0, float(physics.get("gravity", -9.81)), physicsClientId=self.client)
        p.setTimeStep(self.dt, physicsClientId=self.client)
        if "solver_iterations" in physics:   # many resting contacts (food) cost per iteration
            p.setPhysicsEngineParameter(numSolverIterations=int(physics["solver_iterations"]),
                                        physicsClientId=self.client)
        p.loadURDF("plane.urdf", physicsClientId=self.client)
        self.entities: dict[str, Any] = {}
        ctx = BuildContext(self.client, self.rng, self.dt, self.entities, AssetDir(), world_dir)
        for raw in world["entities"]:
            kind = world_kind(raw["kind"])
            entity = kind.builder()(kind.schema.model_validate(raw), ctx)
            self.entities[entity.name] = entity
            self._settle(float(raw.get("settle_s", 0.0)))
        self._settle(float(physics.get("settle_s", 0.0)))
        arm = next(e for e in self.entities.values() if e.kind == "robot")
        self._arm = arm
        self.robot: SimRobot = arm.robot
        self.base = arm.base
        self.mount = arm.mount
        self.pedestal = arm.pedestal
        self.named_configs = arm.named_configs
        eye = next((e for e in self.entities.values() if e.kind == "camera"), None)
        self.camera: RGBDCamera | None = eye.camera if eye is not None else None
        self.camera_config: dict[str, Any] = dict(eye.config) if eye is not None else {}
        self.services: dict[str, Any] = {}
        self._time = 0.0
        self.steps = 0
        self.faults: list[SimFault] = []
        self.obstacles: set[int] = set()
        self.fault_log: list[dict[str, Any]] = []
        touchable = frozenset().union(*(e.touchable() for e in self.entities.values()))
        self.monitor = SafetyMonitor(self.client, self.robot.body, touchable, self.dt,
                                     self.obstacles)
        # the per-step hooks, in world order, without the base class's empty ones (most of
        # the feeding world's ten entities do nothing per step)
        self._before = [e.before_step for e in self.entities.values()
                        if _overrides(e, "before_step")]
        after = [e for e in self.entities.values() if _overrides(e, "after_step") or e is arm]
        self._after_arm = [e.after_step for e in after[:after.index(arm) + 1]]
        self._after_rest = [e.after_step for e in after[after.index(arm) + 1:]]

    def _settle(self, seconds: float) -> None:
        """Let what was just built come to rest (plain physics steps, before time 0)."""
        for _ in range(int(seconds / self.dt)):
            p.stepSimulation(physicsClientId=self.client)

    def __getattr__(self, name: str) -> Any:
        """An entity by its name (``backend.feeding``, ``backend.door``): ground truth for
        tests and benchmarks, never for skills."""
        entities = self.__dict__.get("entities", {})
        if name in entities:
            return entities[name]
        raise AttributeError(f"{type(self).__name__!s} has no attribute or entity {name!r}")

    @property
    def _truth(self) -> dict[str, Any]:
        return self.entities

    # --- what skills get ------------------------------------------------------------------
    def devices(self) -> Any:
        """The arm, gripper, camera, robot model and clock adapters (skills/sim/devices.py)."""
        from skills.sim.devices import make_devices

        return make_devices(self)

    # --- the clock and the physics --------------------------------------------------------
    @property
    def time(self) -> float:
        return self._time

    def advance(self, seconds: float) -> None:
        for _ in range(max(1, int(round(seconds / self.dt)))):
            self.step()

    def step(self) -> None:
        """One physics step: sim faults, the entities' before_step hooks, the step, their
        after_step hooks in world order with the safety monitor right after the arm's."""
        t = self._time
        if self.faults:
            self.faults = [f for f in self.faults if f.step(t)]
        for hook in self._before:
            hook(t)
        p.stepSimulation(physicsClientId=self.client)
        self._time = t = t + self.dt
        self.steps += 1
        for hook in self._after_arm:
            hook(t)
        self.monitor.step(t, self.robot._last_qd)
        for hook in self._after_rest:
            hook(t)

    def brake(self) -> None:
        """Switch the arm to a jerk-limited stop from wherever it is."""
        self.robot.brake(self._time)

    def arm_speed(self) -> float:
        """Fastest joint speed (rad/s) from the encoders: the executive's standstill test."""
        return float(np.max(np.abs(self.robot.joint_state()[1])))

    # --- fault hooks (called by the executive's injector, never by skills) ---------------
    def inject(self, effect: str, params: dict[str, Any]) -> str:
        """Start a sim-level fault now (or ``after`` s); returns what will happen."""
        fault = make_sim_fault(effect, self, params)
        if fault.step(self._time):       # faults without a delay act at once
            self.faults.append(fault)
        return fault.note or f"{effect} armed for t={fault.t_on:.2f} s"

    def log_fault_event(self, name: str, note: str) -> None:
        self.fault_log.append({"t": round(self._time, 4), "fault": name, "note": note})

    def close(self) -> None:
        for service in self.services.values():
            if hasattr(service, "close"):
                service.close()
        self.services.clear()
        if self.client >= 0:
            with quiet_c_output():
                p.disconnect(self.client)
            self.client = -1

    # --- the Evaluator (adl_exec.interfaces.Evaluator; the runner's only) ---------------
    @property
    def evaluator(self) -> PybulletBackend:
        """The Evaluator is the backend itself."""
        return self

    def measures(self) -> dict[str, Any]:
        """Every entity's ground-truth measures, merged (a key two entities report is
        prefixed with the entity's name)."""
        out: dict[str, Any] = {}
        for entity in self.entities.values():
            if entity is self._arm:
                continue
            for key, value in entity.measures().items():
                out[f"{entity.name}.{key}" if key in out else key] = value
        out.update(self._arm.measures())
        return out

    def note_action(self, name: str, status: str, sim_s: float | None = None) -> None:
        """The evaluator learns of action starts and ends (e.g. to segment bites)."""
        for entity in self.entities.values():
            if hasattr(entity, "note_action"):
                entity.note_action(name, status, self._time, sim_s)

    def note_stop(self, t: float | None = None) -> None:
        """The evaluator learns that a stop was commanded (the arm must stay still after)."""
        self.monitor.note_stop(self._time if t is None else t)

    def user_commands(self) -> list[str]:
        """What the simulated people said since the last call (e.g. "done" after a bite)."""
        said: list[str] = []
        for entity in self.entities.values():
            if hasattr(entity, "user_commands"):
                said += entity.user_commands()
        return said

    def safety(self) -> dict[str, Any]:
        """The evaluator's safety report (ground truth): violations, rest, gripper, contacts."""
        _, qd = self.robot.joint_state()
        report = self.monitor.report(qd, self.robot.gripper_width(), self.robot.allowed_contacts)
        report["sim_faults"] = list(self.fault_log)
        return report

    def snapshot(self, path: Path) -> None:
        if self.camera is not None:
            self.camera.snapshot_png(path)


def _overrides(entity: Any, hook: str) -> bool:
    """Whether the entity's ``hook`` does anything (is not the base class's empty one)."""
    return getattr(type(entity), hook, None) is not getattr(Entity, hook)


def build_backend(world: dict[str, Any], world_path: Path, seed: int,
                  gui: bool = False) -> PybulletBackend:
    """Entry point (group ``adl_exec.backends``, name ``pybullet``)."""
    return PybulletBackend(world, seed, gui, world_dir=Path(world_path).parent)
