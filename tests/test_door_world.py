"""The door asset: latch, spring, opening, sampled specs (real pybullet, DIRECT)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pybullet as p
import pybullet_data
import pytest
import yaml

from skills.sim.door import Door, DoorSpec, sample_door_spec

WORLD = yaml.safe_load((Path(__file__).resolve().parents[1] / "worlds" / "door.yaml").read_text())


@pytest.fixture
def client():
    c = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=c)
    p.setTimeStep(1.0 / 240.0, physicsClientId=c)
    p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=c)
    p.loadURDF("plane.urdf", physicsClientId=c)
    yield c
    p.disconnect(c)


def make_door(client, seed=0, **overrides) -> Door:
    spec = sample_door_spec(WORLD["door"], np.random.default_rng(seed))
    for k, v in overrides.items():
        setattr(spec, k, v)
    return Door(client, spec)


def step(door: Door, n: int, push_lever: float = 0.0, pull: float = 0.0) -> None:
    """Step with an optional downward force on the lever's tip and a pull at the pivot."""
    c = door.client
    for _ in range(n):
        door.update()
        if push_lever or pull:
            gt = door.true_handle_pose()
            if push_lever:
                tip = gt["pivot"] + gt["bar_dir"] * 0.9 * gt["length"]
                p.applyExternalForce(door.body, door.handle_link, [0, 0, -push_lever],
                                     tip.tolist(), p.WORLD_FRAME, physicsClientId=c)
            if pull:
                f = (gt["axis"] * pull).tolist()
                p.applyExternalForce(door.body, door.door_link, f, gt["pivot"].tolist(),
                                     p.WORLD_FRAME, physicsClientId=c)
        p.stepSimulation(physicsClientId=c)


def test_latch_holds_door_closed_when_pulled(client):
    door = make_door(client, seed=1)
    step(door, 480, pull=80.0)
    m = door.measure()
    assert m["door_angle_deg"] < 1.0
    assert not m["unlatched"]
    assert m["handle_angle_deg"] < 3.0


def test_turning_handle_unlatches_and_door_opens(client):
    door = make_door(client, seed=2)
    step(door, 240, push_lever=15.0)
    m = door.measure()
    assert m["handle_angle_deg"] > math.degrees(door.spec.latch_threshold)
    assert m["unlatched"]
    assert m["door_angle_deg"] < 1.0  # nobody pulled yet
    step(door, 240, push_lever=15.0, pull=20.0)
    m = door.measure()
    assert m["door_angle_deg"] > 10.0
    assert m["handle_max_angle_deg"] >= m["handle_angle_deg"]
    assert m["handle_max_angle_deg"] <= math.degrees(door.spec.max_angle) + 1.0


def test_spring_returns_released_handle(client):
    door = make_door(client, seed=3)
    step(door, 120, push_lever=15.0)
    assert door.measure()["handle_angle_deg"] > 20.0
    step(door, 240)
    m = door.measure()
    assert m["handle_angle_deg"] < 3.0
    assert m["handle_max_angle_deg"] > 20.0
    assert not m["unlatched"]  # released before the door moved: the latch caught again


def test_door_relatches_when_closed_again(client):
    door = make_door(client, seed=4)
    step(door, 120, push_lever=15.0)
    step(door, 120, push_lever=15.0, pull=20.0)
    assert door.measure()["door_angle_deg"] > 3.0
    step(door, 600, pull=-20.0)  # push it shut with the handle released
    m = door.measure()
    assert m["door_angle_deg"] < 1.0 and not m["unlatched"]
    step(door, 240, pull=60.0)  # latched again: pulling does not open it
    assert door.measure()["door_angle_deg"] < 1.0


def test_unlatched_door_friction_holds_against_tiny_force(client):
    door = make_door(client, seed=5)
    step(door, 120, push_lever=15.0)
    assert door.measure()["unlatched"]
    step(door, 240, push_lever=15.0, pull=0.5)  # 0.5 N at the handle: below hinge friction
    assert door.measure()["door_angle_deg"] < 1.0
    step(door, 240, push_lever=15.0, pull=5.0)  # 5 N: well above it
    assert door.measure()["door_angle_deg"] > 5.0


def test_ground_truth_geometry_at_zero_yaw(client):
    spec = DoorSpec(distance=0.6, lateral=0.02, yaw=0.0, handle_height=1.0)
    door = Door(client, spec)
    gt = door.true_handle_pose()
    assert np.allclose(gt["axis"], [-1, 0, 0], atol=1e-6)
    assert np.allclose(gt["bar_dir"], [0, 1, 0], atol=1e-6)  # left hinge: lever points to +y
    free_edge_y = 0.02 - spec.width / 2
    assert np.allclose(gt["pivot"], [0.6 - spec.handle_standoff, free_edge_y + spec.handle_inset,
                                     1.0], atol=1e-6)
    hinge = door.true_hinge()
    assert np.allclose(hinge["point"], [0.6, 0.02 + spec.width / 2, 1.0], atol=1e-6)
    # the door face is a plane in front of the frame: a ray along +x hits the panel at x=0.6
    p.performCollisionDetection(physicsClientId=client)
    hit = p.rayTest([0.0, 0.1, 1.5], [2.0, 0.1, 1.5], physicsClientId=client)[0]
    assert hit[0] == door.body and hit[1] == door.door_link and abs(hit[3][0] - 0.6) < 1e-3
    hit = p.rayTest([0.0, 0.02 + spec.width / 2 + 0.03, 1.5],
                    [2.0, 0.02 + spec.width / 2 + 0.03, 1.5], physicsClientId=client)[0]
    # ... and just outside the door's edge it hits the frame post, 2 cm behind the face
    assert hit[0] == door.body and hit[1] == -1 and abs(hit[3][0] - 0.62) < 1e-3


def test_right_hinge_opens_toward_robot(client):
    door = make_door(client, seed=6, hinge_side="right")
    gt = door.true_handle_pose()
    assert gt["bar_dir"][1] < -0.9  # lever points toward the hinge at -y
    x0 = gt["pivot"][0]
    step(door, 120, push_lever=15.0)
    assert door.measure()["unlatched"]
    step(door, 240, push_lever=15.0, pull=20.0)
    assert door.measure()["door_angle_deg"] > 10.0
    assert door.true_handle_pose()["pivot"][0] < x0 - 0.05  # moved toward the robot


def test_sampled_specs_in_range_and_seeded():
    cfg = WORLD["door"]
    specs = [sample_door_spec(cfg, np.random.default_rng(s)) for s in range(20)]
    for name, key, scale in (("distance", "distance", 1.0), ("lateral", "lateral", 1.0),
                             ("yaw", "yaw_deg", math.pi / 180), ("handle_height",
                                                                 "handle_height", 1.0)):
        lo = (cfg[key]["nominal"] - cfg[key]["range"]) * scale
        hi = (cfg[key]["nominal"] + cfg[key]["range"]) * scale
        vals = np.array([getattr(s, name) for s in specs])
        assert np.all(vals >= lo - 1e-12) and np.all(vals <= hi + 1e-12), name
        assert np.ptp(vals) > 0.3 * (hi - lo), name  # actually randomised
    assert specs[0] != specs[1]
    assert sample_door_spec(cfg, np.random.default_rng(7)) == sample_door_spec(
        cfg, np.random.default_rng(7))
    s = specs[0]
    assert s.width == 0.8 and s.hinge_side == "left" and s.handle_type == "lever"
    assert math.isclose(s.latch_threshold, math.radians(25)) and math.isclose(
        s.max_angle, math.radians(60))


def test_door_without_handle(client):
    door = make_door(client, seed=0, with_handle=False)
    assert door.handle_joint == -1
    assert p.getNumJoints(door.body, physicsClientId=client) == 1
    step(door, 60)
    assert door.measure()["handle_angle_deg"] == 0.0
    with pytest.raises(ValueError):
        door.true_handle_pose()
