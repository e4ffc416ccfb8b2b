"""Food smaller than the 15 mm the food check was set for: 10 mm pieces never reach the top
of the scoop's rim walls, so the robot must be told the food's size (``piece_m``)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pybullet as p
import pytest
import yaml
from sim_helpers import ROOT, make_backend
from test_perception_feeding import _held, _put_food

from skills.perception.food import FOOD_CHECK, capture, check_food
from skills.perception.types import FoodCheck


@pytest.fixture(scope="module")
def small_food_over_bowl():
    """Seed 0 with 10 mm food; the spoon held level (a fixed constraint) over the bowl."""
    world = yaml.safe_load((ROOT / "worlds" / "variants" / "feeding_small.yaml").read_text())
    backend, ctx = make_backend(0, world)
    fd = backend.feeding
    c = fd.bowl["centre"]
    pos = np.array([c[0], c[1], c[2] + fd.bowl["height"] + 0.06])
    q = p.getQuaternionFromEuler([0.0, 0.0, math.pi / 2])
    body = fd.spoon["body"]
    p.resetBasePositionAndOrientation(body, pos.tolist(), q, physicsClientId=backend.client)
    p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pos.tolist(),
                       childFrameOrientation=q, physicsClientId=backend.client)
    ctx.camera.point_at(ctx.camera.views()["table"])
    backend.advance(0.2)
    yield backend, ctx
    backend.close()


def _check(backend, ctx, piece_m):
    out = check_food(capture(ctx), _held(backend).frame_at(backend.robot.tcp_pose()),
                     replace(FOOD_CHECK, piece_m=piece_m))
    assert isinstance(out, FoodCheck), out
    return out


def test_small_pieces_are_seen_once_the_robot_knows_their_size(small_food_over_bowl):
    backend, ctx = small_food_over_bowl
    assert backend.feeding.spec.food_radius == pytest.approx(0.005)
    _put_food(backend, 3)
    told = _check(backend, ctx, 0.010)
    assert told.has_food, told.to_log()
    assert not _check(backend, ctx, None).has_food      # the 15 mm setting misses them


def test_an_empty_spoon_stays_empty_with_the_lower_cut(small_food_over_bowl):
    backend, ctx = small_food_over_bowl
    for b in backend.feeding.food:                        # every piece away from the spoon
        p.resetBasePositionAndOrientation(b, [3.0, 3.0, 0.05], [0, 0, 0, 1],
                                          physicsClientId=backend.client)
    backend.advance(0.3)
    for err in ((0.009, 0.0, 0.0), (-0.009, 0.0, 0.0), (0.0, 0.005, 0.0)):  # hand-spoon error
        T = _held(backend, err).frame_at(backend.robot.tcp_pose())
        out = check_food(capture(ctx), T, replace(FOOD_CHECK, piece_m=0.010))
        assert isinstance(out, FoodCheck) and not out.has_food, (err, out)
