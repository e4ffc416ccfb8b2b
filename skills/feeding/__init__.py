"""Self-feeding skills (thesis ch. 4, 5.2.2): grasp the spoon, scoop, feed, trace back.

Everything here plans from what the robot perceived and knows: the spoon estimate (its handle),
the spoon's known model (skills/spoon_model.py), the bowl's rim circle, the table plane and the
user's mouth.  The held spoon is attached to the planning scene in two parts -- ``spoon:tip``
(scoop and neck) and ``spoon:handle`` -- so free and constrained motions keep it clear of the
table, the bowl and the user; only the tip may enter the user's clearance zone, and only on the
final, slow approach to the mouth.

One module per job: ``frames`` (spoon frames and paths), ``bowl`` (the bowl prior and handle
clearance), ``common`` (contact sets, servo move, level check), ``grasp`` (the spoon grasp),
``held`` (holdObject, refineHeldSpoon, releaseObject), ``look`` (lookAtScoop), ``scene``
(updateFeedingScene), ``scoop`` (isScoopPossible), ``feed`` (isFeedPossible), ``traceback``
(isTraceBackPossible, isDescentPossible, isLevelRetreatPossible).  Each skill's tuning
constants are a frozen parameter dataclass there, overridable per skill from the world file's
``skill_params:`` (adl_exec/skillparams.py).  Values pass between the skills as ports or as
declared world-model entries (``held``, ``bowl``, ``mouth``, ``table_z``, ``scoop_yaws``).
"""

from skills.feeding.grasp import SPOON_GRASP_READS, spoon_grasp

__all__ = ["SPOON_GRASP_READS", "spoon_grasp"]
