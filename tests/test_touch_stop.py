"""A guarded approach (a trajectory's ``touch_stop``): a push on the held object stops the arm
where it touched and eases it off, and the motion has arrived; without it the arm presses on.

The held object is a small box fixed under the hand (as the soft grip fixes the spoon); what it
meets is a box the planning scene does not know about (a face a little nearer than believed).
"""

from __future__ import annotations

import numpy as np
import pybullet as p
from sim_helpers import make_backend, run_skill

from adl_exec.skill import Status
from skills.execution import Execute
from skills.motion.service import line_poses, motion_service
from skills.motion.timing import servo_move
from skills.robots import load

HELD_DROP_M = 0.10     # the held box's centre under the TCP
GAP_M = 0.04           # from the held box's underside to the obstacle's top
TRAVEL_M = 0.08        # the planned move down (twice the gap)


def _world(home: list[float]) -> dict:
    return {"physics": {"rate_hz": 240},
            "entities": [{"kind": "robot", "name": "arm", "description": "franka_panda",
                          "mount": {"pedestal": {"size": [0.3, 0.3, 0.6]}},
                          "base": {"position": [0, 0, 0.6]}, "named_configs": {"home": home}}]}


def _press(touch_stop: tuple[float, float] | None) -> tuple[Status, str, float, float]:
    """Move down onto the obstacle; returns the motion's status and reason, the peak push on
    the held box while it ran (N) and the push once at rest (N)."""
    desc = load("franka_panda")
    home = np.array(desc.named_configs["ready"], float)
    backend, ctx = make_backend(seed=1, world=_world(home.tolist()))
    try:
        c = backend.client
        motion = motion_service(ctx)
        T0 = motion.kin.fk(home)
        held_at = T0[:3, 3] - [0.0, 0.0, HELD_DROP_M]
        half = 0.015
        held = p.createMultiBody(0.05, p.createCollisionShape(p.GEOM_BOX,
                                                              halfExtents=[half] * 3,
                                                              physicsClientId=c),
                                 -1, held_at.tolist(), physicsClientId=c)
        for link in range(-1, p.getNumJoints(backend.robot.body, physicsClientId=c)):
            p.setCollisionFilterPair(backend.robot.body, held, link, -1, 0, physicsClientId=c)
        hand = max(backend.robot.idx.gripper_links)
        ls = p.getLinkState(backend.robot.body, hand, physicsClientId=c)
        inv = p.invertTransform(ls[0], ls[1])
        rel = p.multiplyTransforms(inv[0], inv[1], held_at.tolist(), [0, 0, 0, 1])
        cid = p.createConstraint(backend.robot.body, hand, held, -1, p.JOINT_FIXED, [0, 0, 0],
                                 rel[0], [0, 0, 0], rel[1], physicsClientId=c)
        p.changeConstraint(cid, maxForce=300.0, physicsClientId=c)
        backend.robot.held_bodies = frozenset({held})
        top = held_at[2] - half - GAP_M
        wall = p.createMultiBody(0.0, p.createCollisionShape(p.GEOM_BOX,
                                                             halfExtents=[0.1, 0.1, 0.02],
                                                             physicsClientId=c),
                                 -1, [held_at[0], held_at[1], top - 0.02], physicsClientId=c)
        backend.advance(0.5)
        T1 = T0.copy()
        T1[2, 3] -= TRAVEL_M
        path = motion.cartesian_path(home, line_poses(T0, T1, 0.01), kind="approach",
                                     allowed=frozenset())
        kin = motion.kin
        traj = servo_move(home, path[-1], kin.vel_limits * 0.08, kin.acc_limits * 0.1,
                          kin.jerk_limits * 0.05, dt=motion.dt, kind="approach")
        traj.touch_stop = touch_stop
        peak = {"n": 0.0}
        step = backend.step

        def watched_step() -> None:
            step()
            cs = p.getContactPoints(bodyA=held, bodyB=wall, physicsClientId=c)
            peak["n"] = max(peak["n"], sum(x[9] for x in cs))

        backend.step = watched_step  # type: ignore[method-assign]
        result = run_skill(Execute, ctx, max_sim_s=30.0, traj=traj)
        backend.step = step          # type: ignore[method-assign]
        backend.advance(0.5)
        rest = sum(x[9] for x in p.getContactPoints(bodyA=held, bodyB=wall, physicsClientId=c))
        return result.status, result.reason, peak["n"], rest
    finally:
        backend.close()


def test_a_guarded_approach_stops_at_the_first_touch_and_eases_off():
    status, reason, peak, rest = _press((0.0, 3.0))
    assert status == Status.SUCCESS and reason.startswith("stopped at the first touch"), reason
    assert rest < 1.0, f"still pressing {rest:.1f} N at rest"
    _, _, peak_unguarded, _ = _press(None)
    assert peak < 0.5 * peak_unguarded, (peak, peak_unguarded)


def test_without_a_touch_stop_the_arm_presses_until_the_tracking_limit_stops_it():
    status, reason, peak, _ = _press(None)
    assert status == Status.FAILURE and "tracking error" in reason, reason
    assert peak > 50.0, f"only {peak:.1f} N: the obstacle was not in the way"
