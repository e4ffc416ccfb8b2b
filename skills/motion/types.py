"""Value types of the motion stack: joint paths and time-stamped trajectories."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Trajectory:
    """A time-parameterised joint trajectory, sampled densely (``t`` strictly increasing).

    ``allowed`` names the objects the arm may touch while it runs (e.g. the grasped handle);
    ``kind`` says how it was made (``free``, ``approach``, ``turn``, ``pull``, ``retreat``).
    ``touch_stop`` makes it a guarded approach from ``(after_s, force_n)``: from ``after_s``
    seconds into it, a push of more than ``force_n`` N on the held object (a spoon meeting
    the lips) stops the arm where it is, and the motion has arrived.
    """

    t: np.ndarray          # (N,)
    q: np.ndarray          # (N, 7)
    qd: np.ndarray         # (N, 7)
    kind: str = "free"
    allowed: frozenset[str] = field(default_factory=frozenset)
    end_pose: np.ndarray | None = None   # 4x4 TCP pose at the end (world)
    stats: dict = field(default_factory=dict)
    touch_stop: tuple[float, float] | None = None

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def sample(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired position and velocity at ``time`` (clamped to the ends), linear in between."""
        if time <= 0.0:
            return self.q[0].copy(), np.zeros(self.q.shape[1])
        if time >= self.t[-1]:
            return self.q[-1].copy(), np.zeros(self.q.shape[1])
        i = int(np.searchsorted(self.t, time)) - 1
        a = (time - self.t[i]) / (self.t[i + 1] - self.t[i])
        return (1 - a) * self.q[i] + a * self.q[i + 1], (1 - a) * self.qd[i] + a * self.qd[i + 1]

    def to_log(self) -> dict:
        return {"kind": self.kind, "duration_s": round(self.duration, 3), "samples": len(self.t),
                "start": np.round(self.q[0], 3).tolist(), "end": np.round(self.q[-1], 3).tolist(),
                "allowed": sorted(self.allowed), **self.stats,
                **({"touch_stop": [round(v, 3) for v in self.touch_stop]}
                   if self.touch_stop else {})}
