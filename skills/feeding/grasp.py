"""The spoon grasp (isGraspPossible on a SpoonEstimate, sec. 4.4): a reachable grasp on the
handle from which the spoon can be brought to the mouth and the scoop is feasible (look-ahead),
with the spoon-in-hand estimate it implies.

The look-ahead uses what the feeding scene was built from -- the world-model entries ``bowl``,
``mouth`` and ``table_z`` written by updateFeedingScene (``SPOON_GRASP_READS``: the grasp skill
declares them as optional reads and passes its world view here).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from adl_exec.geometry import rotation_about, unit
from adl_exec.skill import SkillResult
from adl_exec.skillparams import params_for
from skills.feeding.feed import FeedParams, feed_reachable
from skills.feeding.held import attach_spoon
from skills.feeding.scoop import ScoopParams, scoop_path
from skills.motion.service import MotionError, grasp_postures, motion_service
from skills.motion.values import ArmPose, Grasp, HeldObject
from skills.spoon_model import spoon_frame_from_handle

SPOON_GRASP_READS = ("bowl", "mouth", "table_z")
SPOON_GRASP_KEY = "isGraspPossible.spoon"   # its skill_params key (a strategy, not a skill)


@dataclass(frozen=True)
class SpoonGraspParams:
    """Grasp candidates on the handle: the stand-off before closing (m), the approach's
    pitches about the handle's axis (deg), IK solutions kept per candidate."""

    pre_grasp_m: float = 0.10
    tilts_deg: tuple[float, ...] = (0.0, 30.0, -30.0, 50.0, -50.0)
    max_solutions: int = 2


def spoon_grasp_candidates(spoon: Any, params: SpoonGraspParams = SpoonGraspParams(),
                           ) -> list[tuple[np.ndarray, np.ndarray]]:
    """(TCP grasp pose, approach) on the handle: approach normal to the vertical plane through
    the axis, fingers closing across the handle; also pitched about the axis."""
    d = unit(spoon.axis)
    out = []
    for tilt in params.tilts_deg:
        Rt = rotation_about(d, np.radians(tilt))
        a = Rt @ unit(spoon.approach)
        for y0 in (unit(spoon.closing), -unit(spoon.closing)):
            y = Rt @ y0
            T = np.eye(4)
            T[:3, :3] = np.column_stack([np.cross(y, a), y, a])
            T[:3, 3] = spoon.point
            out.append((T, a))
    return out


def spoon_grasp(ctx: Any, spoon: Any, world: Any = None) -> SkillResult:
    """isGraspPossible for a spoon.  ``world`` (the grasp skill's world view, reading
    SPOON_GRASP_READS) gives the bowl, mouth and table for the look-ahead; without them the
    look-ahead is skipped."""
    P = params_for(SpoonGraspParams, ctx, SPOON_GRASP_KEY)
    scoop_p = params_for(ScoopParams, ctx, "isScoopPossible")
    feed_p = params_for(FeedParams, ctx, "isFeedPossible")

    def known(name: str) -> Any:
        return world.get(name) if world is not None else None

    bowl, mouth, table_z = known("bowl"), known("mouth"), known("table_z")
    mo = motion_service(ctx)
    q_now, _ = ctx.arm.joint_state()
    S = spoon_frame_from_handle(spoon.end, spoon.axis)
    cands = spoon_grasp_candidates(spoon, P)
    # the wrist's multi-turn joints centred: the level transport to the mouth turns them
    options = grasp_postures(mo, cands, q_now, ctx.rng, P.pre_grasp_m,
                             max_solutions=P.max_solutions, width=2 * float(spoon.radius),
                             centre_turns=True)
    why = "no reachable posture"
    for rank, (_, T, T_pre, q, q_pre, a) in enumerate(options, start=1):
        held = HeldObject("spoon", np.linalg.inv(T) @ S)
        if mouth is not None and not feed_reachable(mo, held, mouth, q, feed_p,
                                                    int(getattr(ctx, "seed", 0))):
            why = "the spoon could not be brought to the mouth level from this grasp"
            continue
        if bowl is not None:
            attach_spoon(mo, held)
            try:
                scoop_path(mo, q, held, bowl, table_z, 0.0, scoop_p)
            except MotionError as err:
                why = str(err)
                continue
            finally:
                mo.scene.detach(held.name)
        grasp = Grasp("spoon", ArmPose(T_pre, q_pre), ArmPose(T, q), a,
                      width=2 * float(spoon.radius))
        grasp.held = held   # type: ignore[attr-defined]
        return SkillResult.success(f"spoon grasp posture {rank} of {len(options)} "
                                   f"({len(cands)} grasp poses)", grasp=grasp)
    return SkillResult.failure(
        f"no grasp on the spoon's handle at {np.round(spoon.point, 3).tolist()} lets the arm "
        f"scoop: {len(options)} reachable postures of {len(cands)} grasp poses (last: {why})")


TUNING: dict[str, type] = {SPOON_GRASP_KEY: SpoonGraspParams}   # for check_params_table


def spoon_grasp_strategy(ctx: Any, world: Any, spoon: Any) -> SkillResult:
    """The grasp strategy for a SpoonEstimate (entry-point group adl_exec.grasp_strategies)."""
    return spoon_grasp(ctx, spoon, world)


spoon_grasp_strategy.tuning = TUNING   # type: ignore[attr-defined]  # its skill_params set
