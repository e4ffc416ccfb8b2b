"""What the trajectory optimiser is asked (start, waypoints, goal or pose targets, path
constraints, allowed contacts, safety margins), its settings and what it answers."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class PathConstraint:
    """An orientation constraint on every waypoint of the path.

    ``level``: the tool axis ``tool_axis`` (in the TCP frame) stays within ``tolerance`` rad of
    the world axis ``world_axis`` (e.g. the spoon's normal stays vertical).
    ``axis``: the tool rotates, relative to ``reference`` (3x3), only about ``world_axis``.
    """

    kind: str
    world_axis: np.ndarray
    tolerance: float
    tool_axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    reference: np.ndarray | None = None


@dataclass
class PoseTarget:
    """A TCP pose to reach at waypoint ``index`` (-1: the last); ``free_axis`` is unconstrained."""

    T: np.ndarray
    index: int = -1
    free_axis: np.ndarray | None = None
    pos_tol: float = 2e-3
    rot_tol: float = np.radians(1.0)


@dataclass
class Problem:
    q_start: np.ndarray
    n_waypoints: int = 20
    q_goal: np.ndarray | None = None                 # a joint goal (hard)
    poses: list[PoseTarget] = field(default_factory=list)
    path: list[PathConstraint] = field(default_factory=list)
    allowed: frozenset[str] = frozenset()
    q_nom: np.ndarray | None = None
    safety: float = 0.02                             # m: the hinge starts this far out


@dataclass
class Settings:
    q1: float = 1.0            # weight of squared joint steps
    q2: float = 1e-3           # weight of the distance to the nominal posture
    max_step: float = 0.3      # rad per segment (velocity limit of the discretised path)
    penalty: float = 20.0      # initial L1 penalty weight
    penalty_growth: float = 10.0
    max_penalty_rounds: int = 3
    max_iterations: int = 25
    trust: float = 0.3         # rad, initial box trust region
    min_trust: float = 1e-4
    improve_ratio: float = 0.1
    tol: float = 2e-3          # stop when the merit improves by less than this fraction
    time_budget: float = 5.0   # s: the iteration cap ends it long before, unless CPU-starved


@dataclass
class OptResult:
    q: np.ndarray
    success: bool
    reason: str
    iterations: int
    qp_solves: int
    ms: float
    violations: dict[str, float]

    def stats(self) -> dict:
        return {"opt_iterations": self.iterations, "opt_qps": self.qp_solves,
                "opt_ms": round(self.ms, 1),
                **{f"viol_{k}": round(v, 5) for k, v in self.violations.items()}}
