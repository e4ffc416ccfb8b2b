"""Grasp strategies, found by the type of the estimate to grasp (a registry, not isinstance).

``isGraspPossible(obj)`` looks up the strategy registered for ``type(obj).__name__`` -- the
estimate's value type (``HandleEstimate``, ``SpoonEstimate``, ...) -- in the entry-point group
``adl_exec.grasp_strategies``; a plug-in adds a strategy for its own estimate type there.  A
strategy is ``fn(ctx, world, estimate) -> SkillResult`` binding ``grasp``; ``world`` is the
calling skill's world-model view.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from importlib.metadata import entry_points
from typing import Any

from adl_exec.skill import SkillContext, SkillResult
from adl_exec.worldmodel import WorldView

GROUP = "adl_exec.grasp_strategies"
Strategy = Callable[[SkillContext, WorldView, Any], SkillResult]


@cache
def strategies() -> dict[str, Strategy]:
    """Every registered strategy by the value type it grasps (loaded once)."""
    return {ep.name: ep.load() for ep in entry_points(group=GROUP)}


def strategy_for(estimate: Any) -> Strategy | None:
    """The strategy for ``estimate``'s type, or None when no plug-in grasps that type."""
    return strategies().get(type(estimate).__name__)
