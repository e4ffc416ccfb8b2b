"""Infeasible from here: a run that failed because the task is out of the arm's reach from
where the robot stands -- not because something went wrong on the way.

A check skill says so by failing with ``out_of_reach_m`` in its info (the hand's shortfall,
m); the skill call records it (``Runtime.out_of_reach``).  The run is reported infeasible
from here when it failed and its last failed action failed on such a check: the summary
gains ``infeasible_from_here`` (the check, its reason, the shortfall) and its reason says so
first.  Driving the base elsewhere, or a person moving the object, may make it feasible."""

from __future__ import annotations

from typing import Any

OUT_OF_REACH_KEY = "out_of_reach_m"


def reach_record(skill: str, call: str, reason: str, info: dict[str, Any], t_sim: float
                 ) -> dict[str, Any] | None:
    """What a failed check's result says about reach, or None when it says nothing."""
    miss = info.get(OUT_OF_REACH_KEY)
    if not isinstance(miss, (int, float)) or isinstance(miss, bool):
        return None
    return {"skill": skill, "call": call, "reason": reason,
            "shortfall_m": round(float(miss), 4), "t_sim": round(t_sim, 4)}


def infeasible_from_here(success: bool, actions: list[dict[str, Any]],
                         out_of_reach: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The out-of-reach record that ended a failed run, or None."""
    if success or not out_of_reach:
        return None
    failed = [a for a in actions if a.get("status") == "failure" and a.get("reason")]
    if not failed:
        return None
    last = failed[-1]
    for rec in reversed(out_of_reach):
        if rec["reason"] and rec["reason"] in last["reason"]:
            return {**rec, "action": last["name"]}
    return None


def infeasible_reason(rec: dict[str, Any], reason: str) -> str:
    return (f"infeasible from here (the hand {rec['shortfall_m']:.2f} m short of reach, "
            f"{rec['skill']}): {reason}")
