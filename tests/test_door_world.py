"""The door world's door, an ``articulated`` entity of worlds/door.yaml: latch, spring,
opening, and the same door (geometry and seeded draws) as the door builder made before the
world became a list of entities (real pybullet, DIRECT)."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pybullet_data
import pytest
import yaml
from sim_helpers import ROOT

from adl_exec.worlds import entity
from skills.sim.door import Door, DoorSpec, door_params, sample_door_spec
from skills.sim.kinds.base import build_entity

WORLD = yaml.safe_load((ROOT / "worlds" / "door.yaml").read_text())
DOOR = entity(WORLD, "door")
# The door section of worlds/door.yaml before issue 14 (the old builder's parameters).
OLD_DOOR = {
    "width": 0.80, "height": 2.00, "thickness": 0.04, "hinge_side": "left",
    "distance": {"nominal": 0.75, "range": 0.10}, "lateral": {"nominal": 0.0, "range": 0.05},
    "yaw_deg": {"nominal": 0.0, "range": 15.0},
    "handle_height": {"nominal": 1.00, "range": 0.08},
    "handle": {"type": "lever", "length": 0.12, "radius": 0.011, "standoff": 0.06, "inset": 0.08,
               "spring_stiffness": 1.5, "max_angle_deg": 60, "latch_threshold_deg": 25},
    "hinge_friction": 0.8,
}


@pytest.fixture
def client():
    c = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=c)
    p.setTimeStep(1.0 / 240.0, physicsClientId=c)
    p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=c)
    p.loadURDF("plane.urdf", physicsClientId=c)
    yield c
    p.disconnect(c)


def make_door(client, seed=0):
    """The world file's door, drawn with ``seed``."""
    return build_entity(client, DOOR, np.random.default_rng(seed))


def step(door, n: int, push_lever: float = 0.0, pull: float = 0.0) -> None:
    """Step with an optional downward force on the lever's tip and a pull at the pivot."""
    c = door.client
    for _ in range(n):
        door.before_step(0.0)
        if push_lever or pull:
            gt = door.handle_truth("handle")
            if push_lever:
                tip = gt["pivot"] + gt["bar_dir"] * 0.9 * gt["length"]
                p.applyExternalForce(door.body, door.index["handle"], [0, 0, -push_lever],
                                     tip.tolist(), p.WORLD_FRAME, physicsClientId=c)
            if pull:
                f = (gt["axis"] * pull).tolist()
                p.applyExternalForce(door.body, door.index["door"], f, gt["pivot"].tolist(),
                                     p.WORLD_FRAME, physicsClientId=c)
        p.stepSimulation(physicsClientId=c)


@pytest.mark.parametrize("seed", [0, 3, 11])
def test_the_world_file_door_is_the_old_builders_door(client, seed):
    """Same geometry and the same seeded draws as the pre-issue-14 door builder: the handle's
    pivot, axis and bar, and the hinge, agree to a micrometre."""
    new = make_door(client, seed)
    old = Door(client, sample_door_spec(OLD_DOOR, np.random.default_rng(seed)))
    a, b = new.handle_truth("handle"), old.true_handle_pose()
    for key in ("pivot", "axis", "bar_dir"):
        assert np.allclose(a[key], b[key], atol=1e-6), key
    assert (a["length"], a["radius"]) == (b["length"], b["radius"])
    hinge = new.part_axis("door")
    assert np.allclose(hinge["point"][:2], old.true_hinge()["point"][:2], atol=1e-6)
    assert np.allclose(hinge["axis"], [0, 0, -1], atol=1e-9)     # opening = about -z
    assert new.release["door"] == pytest.approx(old.object.release["door"])
    assert new.friction["door"] == 0.8


def test_door_params_read_the_world_file_back():
    for seed in (0, 5):
        a = sample_door_spec(door_params(DOOR), np.random.default_rng(seed))
        b = sample_door_spec(OLD_DOOR, np.random.default_rng(seed))
        for key, value in a.__dict__.items():
            assert value == pytest.approx(getattr(b, key), abs=1e-12) if \
                isinstance(value, float) else value == getattr(b, key), key


def test_latch_holds_door_closed_when_pulled(client):
    door = make_door(client, seed=1)
    step(door, 480, pull=80.0)
    m = door.measures()
    assert m["door_angle_deg"] < 1.0
    assert not m["door_unlatched"]
    assert m["handle_angle_deg"] < 3.0


def test_turning_handle_unlatches_and_door_opens(client):
    door = make_door(client, seed=2)
    step(door, 240, push_lever=15.0)
    m = door.measures()
    assert m["handle_angle_deg"] > 25.0
    assert m["door_unlatched"]
    assert m["door_angle_deg"] < 1.0  # nobody pulled yet
    step(door, 240, push_lever=15.0, pull=20.0)
    m = door.measures()
    assert m["door_angle_deg"] > 10.0
    assert m["handle_max_angle_deg"] >= m["handle_angle_deg"]
    assert m["handle_max_angle_deg"] <= 60.0 + 1.0


def test_spring_returns_released_handle(client):
    door = make_door(client, seed=3)
    step(door, 120, push_lever=15.0)
    assert door.measures()["handle_angle_deg"] > 20.0
    step(door, 240)
    m = door.measures()
    assert m["handle_angle_deg"] < 3.0
    assert m["handle_max_angle_deg"] > 20.0
    assert not m["door_unlatched"]  # released before the door moved: the latch caught again


def test_door_relatches_when_closed_again(client):
    door = make_door(client, seed=4)
    step(door, 120, push_lever=15.0)
    step(door, 120, push_lever=15.0, pull=20.0)
    assert door.measures()["door_angle_deg"] > 3.0
    step(door, 600, pull=-20.0)  # push it shut with the handle released
    m = door.measures()
    assert m["door_angle_deg"] < 1.0 and not m["door_unlatched"]
    step(door, 240, pull=60.0)  # latched again: pulling does not open it
    assert door.measures()["door_angle_deg"] < 1.0


def test_unlatched_door_friction_holds_against_tiny_force(client):
    door = make_door(client, seed=5)
    step(door, 120, push_lever=15.0)
    assert door.measures()["door_unlatched"]
    step(door, 240, push_lever=15.0, pull=0.5)  # 0.5 N at the handle: below hinge friction
    assert door.measures()["door_angle_deg"] < 1.0
    step(door, 240, push_lever=15.0, pull=5.0)  # 5 N: well above it
    assert door.measures()["door_angle_deg"] > 5.0


def test_ground_truth_geometry_at_zero_yaw(client):
    spec = DoorSpec(distance=0.6, lateral=0.02, yaw=0.0, handle_height=1.0)
    door = Door(client, spec)
    gt = door.true_handle_pose()
    assert np.allclose(gt["axis"], [-1, 0, 0], atol=1e-6)
    assert np.allclose(gt["bar_dir"], [0, 1, 0], atol=1e-6)  # left hinge: lever points to +y
    free_edge_y = 0.02 - spec.width / 2
    assert np.allclose(gt["pivot"], [0.6 - spec.handle_standoff, free_edge_y + spec.handle_inset,
                                     1.0], atol=1e-6)


def test_a_right_hinged_door_mirrors(client):
    spec = DoorSpec(distance=0.6, hinge_side="right", handle_height=1.0)
    door = Door(client, spec)
    gt = door.true_handle_pose()
    assert np.allclose(gt["bar_dir"], [0, -1, 0], atol=1e-6)
    assert gt["pivot"][1] == pytest.approx(spec.width / 2 - spec.handle_inset, abs=1e-6)
    door.update()
    assert door.measure()["door_angle_deg"] == pytest.approx(0.0, abs=1e-9)


def test_sampled_specs_stay_in_their_ranges():
    cfg = door_params(DOOR)
    specs = [sample_door_spec(cfg, np.random.default_rng(s)) for s in range(40)]
    for name, key, scale in (("distance", "distance", 1.0), ("lateral", "lateral", 1.0),
                             ("yaw", "yaw_deg", math.pi / 180), ("handle_height",
                                                                 "handle_height", 1.0)):
        lo = (cfg[key]["nominal"] - cfg[key]["range"]) * scale
        hi = (cfg[key]["nominal"] + cfg[key]["range"]) * scale
        vals = np.array([getattr(s, name) for s in specs])
        assert np.all(vals >= lo - 1e-12) and np.all(vals <= hi + 1e-12), name
        assert np.ptp(vals) > 0.3 * (hi - lo), name  # actually randomised
    assert specs[0] != specs[1]


def test_door_without_handle(client):
    door = Door(client, DoorSpec(with_handle=False))
    assert door.handle_joint == -1
    assert p.getNumJoints(door.body, physicsClientId=client) == 1
    door.update()
    p.stepSimulation(physicsClientId=client)
    assert door.measure()["handle_angle_deg"] == 0.0
    with pytest.raises(ValueError):
        door.true_handle_pose()
