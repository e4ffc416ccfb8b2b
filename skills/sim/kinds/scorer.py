"""Kind ``bite_scorer``: the feeding world's evaluator (skills/sim/feeding.py builds it): per
bite food on the spoon, delivered, spilled, tilt and head clearance."""

from __future__ import annotations

from adl_exec.worlds.fields import Ident
from adl_exec.worlds.kinds import EntitySection, WorldKind


class ScorerSection(EntitySection):
    """Scores the bites of a feeding world (evaluator only); names its entities."""

    bowl: Ident
    spoon: Ident
    food: Ident
    user: Ident


KIND = WorldKind("bite_scorer", ScorerSection, "skills.sim.feeding:build",
                 refs={"bowl": ("bowl",), "spoon": ("spoon",), "food": ("food",),
                       "user": ("user",)},
                 doc="scores the bites of a feeding world (evaluator only)")
