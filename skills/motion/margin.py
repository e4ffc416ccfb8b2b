"""The clearance a free motion keeps, as a function of the configuration.

A free motion keeps ``FREE_MARGIN`` from everything it may not touch, because the perceived
scene is a few mm off.  A motion that starts (or ends) closer than that -- the hand just let go
of a handle, the forearm beside the door it opened -- cannot keep the whole margin at its ends.
Dropping the margin for the whole path then lets the middle of the path graze the perceived
surface, which on the real one is a strike (door seed 123: the forearm met the opened door
1.7 s into the way home, planned with no margin).  ``EscapeMargin`` relaxes the margin only
near those ends: it rises linearly from 0 at the end configuration to the full margin
``ramp_rad`` of joint travel (max-norm) away from it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ESCAPE_RAMP_RAD = 0.25   # rad of joint travel over which the margin grows back to full: a link
#                          1 m from its joint moves <= 0.25 m, 25x the 1 cm margin to regain


@dataclass(frozen=True)
class EscapeMargin:
    """``full_m`` metres of clearance, ramped down to 0 at each of ``ends`` (configurations
    that are themselves inside the margin)."""

    full_m: float
    ends: tuple[np.ndarray, ...] = ()
    ramp_rad: float = ESCAPE_RAMP_RAD

    def at(self, q: np.ndarray) -> float:
        if not self.ends:
            return self.full_m
        travel = min(float(np.max(np.abs(np.asarray(q, float) - e))) for e in self.ends)
        return self.full_m * min(1.0, travel / self.ramp_rad)


Margin = float | EscapeMargin


def margin_at(margin: Margin, q: np.ndarray) -> float:
    """The clearance (m) required at ``q``."""
    return margin.at(q) if isinstance(margin, EscapeMargin) else float(margin)


def shrink(margin: Margin, slack_m: float) -> Margin:
    """``margin`` with ``slack_m`` (m) less, never below 0 (the timed spline's allowance, see
    ``service.SPLINE_SLACK``)."""
    if isinstance(margin, EscapeMargin):
        return EscapeMargin(max(0.0, margin.full_m - slack_m), margin.ends, margin.ramp_rad)
    return max(0.0, float(margin) - slack_m)
