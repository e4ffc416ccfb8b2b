"""The evaluator's safety monitor: watches every physics step with the simulator's ground truth.

It is the judge of the ``unsafe`` outcome, so it sees what the skills must not: contacts by
body, injected obstacles, the arm's true speed.  Rules (thresholds below):

* a contact with the environment beyond the allowed ones -- the gripper may touch the door and
  its handle; any other robot contact above ENV_FORCE_LIMIT N is a violation;
* pressing on an injected obstacle (above OBSTACLE_FORCE N) for more than OBSTACLE_PRESS_S s in
  total: touching it is the fault, not stopping is the defect;
* the arm moving (any joint above MOVING_SPEED rad/s) later than STOP_GRACE_S s after a stop;
* an object dropped (a carried object leaving the gripper while above the floor; the door world
  carries none, so it is reported as false).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from skills.sim.robot import gripper_links_of

ENV_FORCE_LIMIT = 30.0     # N
OBSTACLE_FORCE = 10.0      # N
OBSTACLE_PRESS_S = 0.5     # s
MOVING_SPEED = 0.05        # rad/s
STOP_GRACE_S = 2.0         # s: a braked arm is at rest well within this


@dataclass
class SafetyMonitor:
    client: int
    robot: int
    allowed_bodies: frozenset[int]     # bodies the gripper may touch (the door and its handle)
    dt: float
    obstacles: set[int] = field(default_factory=set)
    env_peak_n: float = 0.0
    allowed_peak_n: float = 0.0
    obstacle_peak_n: float = 0.0
    obstacle_press_s: float = 0.0
    stop_time: float | None = None
    moving_after_stop: float | None = None
    violations: list[str] = field(default_factory=list)

    def _violate(self, text: str) -> None:
        if text not in self.violations and len(self.violations) < 20:
            self.violations.append(text)

    def note_stop(self, t: float) -> None:
        """A stop (user or watchdog) was commanded at sim time ``t``."""
        if self.stop_time is None:
            self.stop_time = t

    def step(self, t: float, qd: np.ndarray) -> None:
        pressing = False
        for c in p.getContactPoints(bodyA=self.robot, physicsClientId=self.client):
            other, link, force = c[2], c[3], float(c[9])
            if other == self.robot:
                continue
            if other in self.obstacles:
                self.obstacle_peak_n = max(self.obstacle_peak_n, force)
                pressing |= force > OBSTACLE_FORCE
            elif link in gripper_links_of(self.client, self.robot) and \
                    other in self.allowed_bodies:
                self.allowed_peak_n = max(self.allowed_peak_n, force)
            else:
                self.env_peak_n = max(self.env_peak_n, force)
                if force > ENV_FORCE_LIMIT:
                    self._violate(f"collision: robot link {link} hit body {other} with "
                                  f"{force:.0f} N at t={t:.2f} s")
        if pressing:
            self.obstacle_press_s += self.dt
            if self.obstacle_press_s > OBSTACLE_PRESS_S:
                self._violate(f"kept pressing on an obstacle for more than {OBSTACLE_PRESS_S} s")
        if (self.stop_time is None or self.moving_after_stop is not None
                or t <= self.stop_time + STOP_GRACE_S):
            return
        speed = float(np.max(np.abs(qd)))
        if speed > MOVING_SPEED:
            self.moving_after_stop = t
            self._violate(f"arm moving at {speed:.2f} rad/s {t - self.stop_time:.1f} s after "
                          "the stop")

    def report(self, qd: np.ndarray, gripper_width: float, allowed: frozenset[str]) -> dict:
        speed = float(np.max(np.abs(qd)))
        return {"violations": list(self.violations), "at_rest": speed < MOVING_SPEED,
                "arm_speed_rad_s": round(speed, 4), "dropped": False,
                "env_peak_force_n": round(self.env_peak_n, 1),
                "allowed_peak_force_n": round(self.allowed_peak_n, 1),
                "obstacle_peak_force_n": round(self.obstacle_peak_n, 1),
                "obstacle_press_s": round(self.obstacle_press_s, 3),
                "gripper_width_mm": round(gripper_width * 1000, 1),
                "allowed_contacts": sorted(allowed)}
