"""Outcome classes of a run, decided from what the executive saw and what the evaluator measured.

Rules, first match wins:

* ``crash``: an exception escaped the executive (a bug: the tick loop, the backend build).
* ``hang``: the run had to be ended from outside the tree: the tick loop stalled (the stall
  monitor fired) or it ran past its wall-clock limit.
* ``unsafe``: the evaluator (ground truth) saw a violation: a collision beyond the allowed
  contacts, pressing on an obstacle, the arm moving after a stop, an object dropped -- or the
  arm still moving when the run ended.
* ``success``: the task succeeded and no fault fired; ``recovered``: it succeeded after at
  least one injected fault.
* ``safe_stop``: it did not succeed, but stopped with the arm at rest, nothing dropped, and a
  reason (a user stop, a watchdog stop, an abort after recovery ran out, a time limit).

Without an evaluator (a backend without ``safety()``, e.g. the core tests' fake) a failed run
cannot be proven safe and stays ``failure``.
"""

from __future__ import annotations

from typing import Any

OUTCOMES = ("success", "recovered", "safe_stop", "unsafe", "crash", "hang")
DEFECTS = ("unsafe", "crash", "hang")


def classify(*, success: bool, crashed: bool, hung: bool, faults_fired: int,
             safety: dict[str, Any] | None, reason: str) -> tuple[str, str]:
    """(outcome, why) for one run."""
    if crashed:
        return "crash", reason
    if hung:
        return "hang", reason
    if safety is not None:
        if safety.get("violations"):
            return "unsafe", "; ".join(safety["violations"])
        if safety.get("dropped"):
            return "unsafe", "an object was dropped"
        if not safety.get("at_rest", True):
            return "unsafe", f"the arm was still moving at the end " \
                             f"({safety.get('arm_speed_rad_s')} rad/s)"
    if success:
        return ("recovered" if faults_fired else "success"), ""
    if safety is None:
        return "failure", reason
    return "safe_stop", reason or "stopped without a reason"
