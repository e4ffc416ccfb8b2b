"""The food left in the bowl, from one depth frame (skills/perception/food_left.py).

The bowl and the table come from the robot's perception; the food is moved (and counted)
with the simulator's truth here only, to set up bowls of known content.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest
import yaml
from sim_helpers import ROOT, make_backend, run_skill

from adl_exec.skill import Status
from skills.feeding.scene import table_height
from skills.motion.values import HeldObject
from skills.perception.food import capture
from skills.perception.food_left import IsBowlEmpty, IsFoodInBowl, covered_area
from skills.perception.spoon import DetectSpoonInBowl


def test_covered_area_counts_cells_once():
    xs, ys = np.meshgrid(np.arange(0.0, 0.030, 0.001), np.arange(0.0, 0.030, 0.001))
    pts = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    area = covered_area(np.vstack([pts, pts + [0, 0, 0.01]]), 0.003)  # two layers, one area
    assert area == pytest.approx(9e-4, rel=0.05)
    assert covered_area(np.zeros((0, 3)), 0.003) == 0.0


@pytest.fixture(scope="module")
def bowl_seen():
    """Seed 3: the bowl from the table view, the spoon held (a fixed constraint, no robot)
    level above the rim, out of the bowl's way."""
    world = yaml.safe_load((ROOT / "worlds" / "feeding.yaml").read_text())
    backend, ctx = make_backend(3, world)
    ctx.camera.point_at(ctx.camera.views()["table"])
    res = run_skill(DetectSpoonInBowl, ctx)
    assert res.status is Status.SUCCESS, res.reason
    bowl = res.outputs["bowl"]
    table_z = table_height(capture(ctx), np.asarray(bowl.centre, float))
    assert table_z is not None
    ctx.world_model.set("table_z", table_z)
    fd = backend.feeding
    c = fd.bowl["centre"]
    pos = [c[0] - 0.02, c[1] - 0.25, c[2] + fd.bowl["height"] + 0.08]   # beside the bowl
    q = p.getQuaternionFromEuler([0.0, 0.0, math.pi / 2])
    body = fd.spoon["body"]
    p.resetBasePositionAndOrientation(body, pos, q, physicsClientId=backend.client)
    p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pos,
                       childFrameOrientation=q, physicsClientId=backend.client)
    backend.advance(1.0)
    T = backend.feeding.spoon_frame()
    held = HeldObject("spoon", np.linalg.inv(backend.robot.tcp_pose()) @ T)
    yield backend, ctx, bowl, held
    backend.close()


def _keep(backend, n: int) -> int:
    """Leave ``n`` pieces in the bowl (the rest taken away); the true count left."""
    fd = backend.feeding
    for k, b in enumerate(fd.food[n:]):
        p.resetBasePositionAndOrientation(b, [3.0 + 0.05 * k, 3.0, 0.05], [0, 0, 0, 1],
                                          physicsClientId=backend.client)
    backend.advance(1.0)
    return int(fd.in_bowl(fd.food_positions()).sum())


def test_full_thin_and_empty_bowls(bowl_seen):
    backend, ctx, bowl, held = bowl_seen
    full = run_skill(IsFoodInBowl, ctx, bowl=bowl, held=held)
    assert full.status is Status.SUCCESS, full.reason
    assert full.info["food_left"]["pieces"] >= 20, full.info          # the top layer of 72
    assert run_skill(IsBowlEmpty, ctx, bowl=bowl, held=held).status is Status.FAILURE

    left = _keep(backend, 4)
    few = run_skill(IsFoodInBowl, ctx, bowl=bowl, held=held)
    assert few.status is Status.SUCCESS, few.reason
    assert 1.5 <= few.info["food_left"]["pieces"] <= left + 1.5, (left, few.info)

    assert _keep(backend, 0) == 0
    empty = run_skill(IsFoodInBowl, ctx, bowl=bowl, held=held)
    assert empty.status is Status.FAILURE and "the bowl is empty" in empty.reason, empty.reason
    done = run_skill(IsBowlEmpty, ctx, bowl=bowl, held=held)
    assert done.status is Status.SUCCESS and "the bowl is empty" in done.reason


def test_a_hidden_bowl_is_not_called_empty(bowl_seen):
    """Something over the bowl (a board standing in for the arm): the empty bowl is hidden,
    so isBowlEmpty fails and isFoodInBowl lets the scoop find out."""
    backend, ctx, bowl, held = bowl_seen
    _keep(backend, 0)
    c = np.asarray(bowl.centre, float)
    board = p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.12, 0.12,
                                                                               0.005],
                                                        physicsClientId=backend.client),
                              p.createVisualShape(p.GEOM_BOX, halfExtents=[0.12, 0.12, 0.005],
                                                  physicsClientId=backend.client),
                              [c[0], c[1], c[2] + 0.15], physicsClientId=backend.client)
    try:
        hidden = run_skill(IsBowlEmpty, ctx, bowl=bowl, held=held)
        assert hidden.status is Status.FAILURE and "hidden" in hidden.reason, hidden.reason
        go_on = run_skill(IsFoodInBowl, ctx, bowl=bowl, held=held)
        assert go_on.status is Status.SUCCESS and "finds out" in go_on.reason, go_on.reason
    finally:
        p.removeBody(board, physicsClientId=backend.client)
    clear = run_skill(IsBowlEmpty, ctx, bowl=bowl, held=held)
    assert clear.status is Status.SUCCESS, clear.reason
    assert clear.info["food_left"]["opening_seen"] > 0.8, clear.info
