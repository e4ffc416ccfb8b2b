"""The feeding world in pybullet (entities of worlds/feeding.yaml): a bowl that holds free food
pieces, a spoon, distractors, the user; the scorer's per-bite bookkeeping; the soft-finger grip
model."""

from __future__ import annotations

import numpy as np
import pybullet as p
import yaml
from sim_helpers import ROOT, make_backend


def feeding_world() -> dict:
    return yaml.safe_load((ROOT / "worlds" / "feeding.yaml").read_text())


def test_food_rests_in_the_bowl_and_the_spoon_leans_in_it():
    backend, _ = make_backend(3, feeding_world())
    try:
        f = backend.feeding
        backend.advance(1.0)
        pts = f.food_positions()
        assert len(pts) == f.spec.food_count >= 40
        assert f.in_bowl(pts).all(), "every food piece starts inside the bowl"
        # nothing attaches food to anything: every piece is a free body with mass
        assert all(p.getDynamicsInfo(b, -1, physicsClientId=backend.client)[0] > 0
                   for b in f.food)
        assert p.getNumConstraints(physicsClientId=backend.client) == 0
        T = f.spoon_frame()
        assert np.linalg.norm((T[:3, 3] - f.bowl["centre"])[:2]) < f.bowl["radius"]
        assert 3.0 < f.tilt_deg() < 45.0
        assert len(f.distractors) >= 2
        assert 1.05 < f.user["mouth"][2] < 1.25
    finally:
        backend.close()


def test_seed_changes_bowl_spoon_and_head():
    a, _ = make_backend(0, feeding_world())
    b, _ = make_backend(1, feeding_world())
    try:
        for key in ("bowl_centre", "head_centre"):
            assert np.linalg.norm(getattr(a.feeding.spec, key) - getattr(b.feeding.spec, key)) \
                > 1e-3
        assert a.feeding.spec.spoon_azimuth != b.feeding.spec.spoon_azimuth
    finally:
        a.close()
        b.close()


def test_scoop_holds_food_when_level_and_pours_when_tipped():
    """The spoon's rimmed scoop really holds food (carried by contact only)."""
    backend, _ = make_backend(2, feeding_world())
    try:
        f = backend.feeding
        spoon = f.spoon["body"]
        centre = f.bowl["centre"] + [0.0, 0.0, 0.20]
        cid = p.createConstraint(spoon, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                                 centre.tolist(), physicsClientId=backend.client)
        backend.advance(0.3)
        for k, b in enumerate(f.food[:3]):
            p.resetBasePositionAndOrientation(b, (centre + [0.012 * (k - 1), 0, 0.012]).tolist(),
                                              [0, 0, 0, 1], physicsClientId=backend.client)
        backend.advance(1.0)
        assert f.on_spoon().sum() == 3
        q = p.getQuaternionFromEuler([0.0, np.radians(80), 0.0])
        p.changeConstraint(cid, centre.tolist(), q, physicsClientId=backend.client)
        backend.advance(1.5)
        assert f.on_spoon().sum() == 0, "tipped over, the food falls off"
        assert f.tilt_deg() > 60
    finally:
        backend.close()


def test_scorer_opens_and_closes_bites_on_actions():
    backend, _ = make_backend(4, feeding_world())
    try:
        backend.note_action("grasp", "start")
        backend.note_action("grasp", "success", sim_s=1.0)
        backend.note_action("grabFood", "start")
        backend.advance(0.1)
        backend.note_action("grabFood", "failure", sim_s=0.1)
        backend.note_action("grabFood", "start")      # a second scoop: the same bite
        backend.note_action("grabFood", "success", sim_s=0.2)
        backend.note_action("feedUser", "start")
        backend.note_action("feedUser", "success", sim_s=0.3)
        backend.note_action("traceBack", "start")
        backend.note_action("traceBack", "success", sim_s=0.4)
        m = backend.measures()
        assert len(m["bites"]) == 1
        bite = m["bites"][0]
        assert bite["scoops"] == 2 and len(bite["actions"]["grabFood"]) == 2
        for key in ("food_on_spoon", "delivered", "spilled", "max_tilt_deg",
                    "min_head_clearance_m"):
            assert key in bite
        assert m["delivered_total"] == 0
    finally:
        backend.close()


def test_a_seed_draws_the_same_feeding_world_and_every_draw_is_in_its_range():
    """The feeding entities draw in world order (bowl, spoon, user, distractors): a seed gives
    one world; the draws stay within the YAML's ranges."""
    a, _ = make_backend(5, feeding_world())
    b, _ = make_backend(5, feeding_world())
    try:
        sa, sb = a.feeding.spec, b.feeding.spec
        for key in ("bowl_centre", "head_centre"):
            assert np.array_equal(getattr(sa, key), getattr(sb, key))
        assert (sa.spoon_azimuth, sa.bowl_radius, sa.face_yaw) == \
            (sb.spoon_azimuth, sb.bowl_radius, sb.face_yaw)
        assert abs(sa.bowl_centre[0] - 0.52) <= 0.06 and abs(sa.bowl_centre[1] + 0.10) <= 0.06
        assert abs(np.degrees(sa.spoon_azimuth) - 180.0) <= 35.0
        assert abs(sa.head_centre[2] - 0.035 - 1.15) <= 0.04
        assert sa.food_count == 72 and len(a.feeding.food) == 72
    finally:
        a.close()
        b.close()
