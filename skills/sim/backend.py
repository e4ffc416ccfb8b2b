"""The pybullet backend: builds a world from its YAML, owns the clock, steps the physics.

Skills see ``robot`` (encoders, tactile, controllers), ``camera`` (RGB-D frames), ``time`` and
``services`` (robot-side software state such as the planning scene).  The simulator's ground
truth (door and handle angles) stays in ``_truth`` and reaches only ``measures()`` and
``safety()``, which the evaluator calls to write summary.json.  ``inject`` is the hook for
sim-level faults (skills/sim/faults.py); the executive's fault injector calls it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p
import pybullet_data

from adl_exec.geometry import Pose
from skills.sim.camera import RGBDCamera, enable_egl
from skills.sim.door import Door, sample_door_spec
from skills.sim.faults import SimFault, make_sim_fault
from skills.sim.feeding import FeedingScene, SoftGrip, sample_feeding_spec
from skills.sim.quiet import quiet_c_output
from skills.sim.robot import SimRobot
from skills.sim.safety import SafetyMonitor


class PybulletBackend:
    """A simulated world: physics client, robot, camera and the objects of the scene."""

    def __init__(self, world: dict[str, Any], seed: int, gui: bool = False) -> None:
        self.world = world
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        physics = world.get("physics", {})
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
        robot_cfg = world["robot"]
        base_cfg = robot_cfg.get("base", {})
        yaw = np.radians(float(base_cfg.get("yaw_deg", 0.0)))
        self.base = Pose(np.array(base_cfg.get("position", [0, 0, 0.6]), float),
                         np.array([0, 0, np.sin(yaw / 2), np.cos(yaw / 2)]))
        self.pedestal = self._add_pedestal(robot_cfg.get("pedestal", {}).get("size"))
        self.named_configs = {k: np.array(v, float)
                              for k, v in robot_cfg.get("named_configs", {}).items()}
        home = self.named_configs.get("home", np.zeros(7))
        self.robot = SimRobot(self.client, self.base, home, self.dt)
        self._truth: dict[str, Any] = {}
        if "door" in world:
            self._truth["door"] = Door(self.client, sample_door_spec(world["door"], self.rng))
        self.feeding: FeedingScene | None = None
        if "feeding" in world:
            self.feeding = FeedingScene(self.client, sample_feeding_spec(world["feeding"],
                                                                         self.rng))
            self.feeding.settle(1.5, self.dt)
            self.feeding.scorer.robot = self.robot.body
            self.feeding.grip = SoftGrip(self.client, self.robot,
                                         self.feeding.spoon["body"],
                                         self.feeding.spoon["handle_link"])
        self.camera = RGBDCamera(self.client, world["camera"], self.rng) if "camera" in world \
            else None
        self.services: dict[str, Any] = {}
        self._time = 0.0
        self.steps = 0
        self.faults: list[SimFault] = []
        self.obstacles: set[int] = set()
        self.fault_log: list[dict[str, Any]] = []
        door_bodies = frozenset(d.body for d in self._truth.values() if hasattr(d, "body"))
        if self.feeding is not None:   # the gripper may squeeze the spoon it holds
            door_bodies = door_bodies | {self.feeding.spoon["body"]}
        self.monitor = SafetyMonitor(self.client, self.robot.body, door_bodies, self.dt,
                                     self.obstacles)

    def _add_pedestal(self, size: list[float] | None) -> Pose | None:
        if not size:
            return None
        half = np.array(size, float) / 2
        centre = self.base.position - np.array([0, 0, half[2] + 0.002])
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half.tolist(),
                                       physicsClientId=self.client)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half.tolist(),
                                     rgbaColor=[0.3, 0.3, 0.35, 1], physicsClientId=self.client)
        p.createMultiBody(0, shape, visual, centre.tolist(), physicsClientId=self.client)
        return Pose(centre, np.array([0, 0, 0, 1.0]))

    # --- the Backend protocol ------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._time

    def advance(self, seconds: float) -> None:
        for _ in range(max(1, int(round(seconds / self.dt)))):
            self.step()

    def step(self) -> None:
        if self.faults:
            self.faults = [f for f in self.faults if f.step(self._time)]
        self.robot.step(self._time)
        for obj in self._truth.values():
            obj.update()
        p.stepSimulation(physicsClientId=self.client)
        self._time += self.dt
        self.steps += 1
        self.robot.after_step(self._time)
        self.monitor.step(self._time, self.robot._last_qd)
        if self.feeding is not None:
            self.feeding.update(self._time, float(np.max(np.abs(self.robot._last_qd))))

    def brake(self) -> None:
        """Switch the arm to a jerk-limited stop from wherever it is."""
        self.robot.brake(self._time)

    def arm_speed(self) -> float:
        """Fastest joint speed (rad/s) from the encoders: the executive's standstill test."""
        return float(np.max(np.abs(self.robot.joint_state()[1])))

    # --- fault hooks (called by the executive's injector, never by skills) ---------------------
    def inject(self, effect: str, params: dict[str, Any]) -> str:
        """Start a sim-level fault now (or ``after`` s); returns what will happen."""
        fault = make_sim_fault(effect, self, params)
        if fault.step(self._time):       # faults without a delay act at once
            self.faults.append(fault)
        return fault.note or f"{effect} armed for t={fault.t_on:.2f} s"

    def log_fault_event(self, name: str, note: str) -> None:
        self.fault_log.append({"t": round(self._time, 4), "fault": name, "note": note})

    def note_stop(self, t: float | None = None) -> None:
        """The evaluator learns that a stop was commanded (the arm must stay still after)."""
        self.monitor.note_stop(self._time if t is None else t)

    def close(self) -> None:
        for service in self.services.values():
            if hasattr(service, "close"):
                service.close()
        self.services.clear()
        if self.client >= 0:
            with quiet_c_output():
                p.disconnect(self.client)
            self.client = -1

    # --- evaluator side ---------------------------------------------------------------------
    def measures(self) -> dict[str, Any]:
        """Ground-truth measurements for summary.json (never given to skills)."""
        out: dict[str, Any] = {}
        if "door" in self._truth:
            out.update(self._truth["door"].measure())
        if self.feeding is not None:
            out.update(self.feeding.measure())
        _, qd = self.robot.joint_state()
        out["arm_speed_at_end_rad_s"] = round(float(np.max(np.abs(qd))), 4)
        return out

    def note_action(self, name: str, status: str, sim_s: float | None = None) -> None:
        """The evaluator learns of action starts and ends (it segments the bites)."""
        if self.feeding is not None:
            self.feeding.scorer.note_action(name, status, self._time, sim_s)

    def user_commands(self) -> list[str]:
        """What the simulated user said since the last call (e.g. "done" after a bite)."""
        return self.feeding.user_commands() if self.feeding is not None else []

    def safety(self) -> dict[str, Any]:
        """The evaluator's safety report (ground truth): violations, rest, gripper, contacts."""
        _, qd = self.robot.joint_state()
        report = self.monitor.report(qd, self.robot.gripper_width(), self.robot.allowed_contacts)
        report["sim_faults"] = list(self.fault_log)
        return report

    def snapshot(self, path: Path) -> None:
        if self.camera is not None:
            self.camera.snapshot_png(path)


def build_backend(world: dict[str, Any], world_path: Path, seed: int,
                  gui: bool = False) -> PybulletBackend:
    """Entry point (group ``adl_exec.backends``, name ``pybullet``)."""
    return PybulletBackend(world, seed, gui)
