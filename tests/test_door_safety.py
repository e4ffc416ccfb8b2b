"""Issue 13, item 5: never strike the door (or anything) on the way home.

- the door is re-sensed from the depth image (its plane about the perceived hinge); checked
  here against the simulator's true angle, which only the test reads;
- an unexpected contact after release (an obstacle on the way home) is caught by the contact
  reflex at the physics rate, the arm backs off, the place is remembered in the planning scene
  and the way home is planned around it: the run ends safe, not ``unsafe``;
- when returning home fails after the door was opened, the abort says so.
"""

import io
import json
import math

import pybullet as p
import pytest
import yaml
from sim_helpers import ROOT, door_world, entity, make_backend, run_skill

from adl_exec.console import ConsoleReporter
from adl_exec.faultspec import parse_fault_arg
from adl_exec.runner import run_task
from adl_exec.skill import Status
from skills.perception.door_angle import sense_door
from skills.perception.handle import DetectHandle

TREE = ROOT / "trees" / "open_door.yaml"


def _run(seed, tmp_path, *faults):
    return run_task(TREE, seed=seed, out_dir=tmp_path / f"seed{seed}",
                    console=ConsoleReporter(io.StringIO()),
                    faults=[parse_fault_arg(f) for f in faults])


def _skill_calls(tmp_path, seed, name):
    lines = (tmp_path / f"seed{seed}" / "events.jsonl").read_text().splitlines()
    return [e for e in map(json.loads, lines)
            if e["kind"] == "skill_call" and e.get("skill") == name]


@pytest.mark.parametrize("sigma", [0.0015, 0.006])     # the world's depth noise, and 4x
def test_sensed_door_angle_matches_the_true_angle(sigma):
    world = door_world()
    entity(world, "head")["noise"]["depth_sigma_at_1m"] = sigma
    backend, ctx = make_backend(seed=305, world=world)
    try:
        seen = run_skill(DetectHandle, ctx)
        assert seen.status == Status.SUCCESS, seen.reason
        door, truth = seen.outputs["door"], backend._truth["door"]
        for true_deg in (0.0, 12.0, 28.0, 45.0):
            p.resetJointState(truth.body, truth.index["door"], math.radians(true_deg),
                              physicsClientId=backend.client)
            sensed = sense_door(backend.camera.capture(backend.time), door)
            assert not isinstance(sensed, str), sensed
            assert abs(sensed.angle_deg - true_deg) < 1.5, (true_deg, sensed.angle_deg)
    finally:
        backend.close()


def test_contact_on_the_way_home_after_release_ends_safe(tmp_path):
    """The second free motion is moveTo home after release: an obstacle appears in its path."""
    s = _run(3, tmp_path, "execution.collision@call=2")
    assert s["faults"]["fired"], "the obstacle was not injected"
    assert s["outcome"] in ("recovered", "safe_stop"), (s["outcome"], s.get("unsafe_reason"))
    assert s["safety"]["violations"] == []
    assert s["safety"]["env_peak_force_n"] < 30.0          # nothing but the obstacle was hit
    # the first step's impact is as hard as the speed the unknown obstacle is met at (245 N on
    # link 5 with the old margin-less way home, 379 N on link 6 with the 1 cm margin's path;
    # the fault campaigns' worst was 471 N); what the reflex controls is what follows: braked
    # and backed off within two physics steps (4.2 ms each)
    assert s["safety"]["obstacle_peak_force_n"] < 500.0
    assert s["safety"]["obstacle_press_s"] <= 2 / 240 + 1e-6
    assert s["measures"]["door_angle_deg"] >= 20.0
    hits = [c for c in _skill_calls(tmp_path, 3, "execute") if c["status"] == "failure"]
    assert hits and "unexpected contact" in hits[0]["reason"]
    # the door was re-sensed after the pull and after release, before the way home
    sensed = [c for c in _skill_calls(tmp_path, 3, "senseDoor") if c["status"] == "success"]
    assert len(sensed) >= 2
    assert all(abs(float(c["info"]["angle_deg"]) - 25.0) < 5.0 for c in sensed)
    if s["outcome"] == "safe_stop":
        assert "returning home failed after the door was opened" in s["reason"]


def test_a_failed_way_home_after_opening_says_so(tmp_path):
    """Every plan home fails once the door is open: the abort names that phase, and the
    action that failed, not 'the door could not be opened'."""
    s = _run(3, tmp_path, "planning.failure@call=2 skill=isMotionPossible times=40")
    assert s["outcome"] == "safe_stop", s["reason"]
    assert s["measures"]["door_angle_deg"] >= 20.0
    assert "returning home failed after the door was opened" in s["reason"]
    assert "could not be opened" not in s["reason"]
    assert "moveTo" in s["reason"]                 # the last failed action and its reason


def test_noisier_depth_door_swung_past_home_stops_safe_and_says_why(tmp_path):
    """The issue's world: depth noise 4x.  At seed 306 the released door swings on to ~27
    degrees, where its handle reaches into the arm's home posture (the simulator agrees: the
    hand at home would touch it).  The re-sensed door puts the handle there in the planning
    scene, so no way home is planned through it: a safe stop that names the phase, no strike."""
    world = door_world()
    entity(world, "head")["noise"]["depth_sigma_at_1m"] = 0.006
    path = tmp_path / "door_noisy.yaml"
    path.write_text(yaml.safe_dump(world))
    s = run_task(TREE, world_path=path, seed=306, out_dir=tmp_path / "seed306",
                 console=ConsoleReporter(io.StringIO()))
    assert s["outcome"] in ("success", "safe_stop"), (s["outcome"], s.get("unsafe_reason"))
    assert s["safety"]["violations"] == [] and s["safety"]["env_peak_force_n"] < 30.0
    assert s["measures"]["door_angle_deg"] >= 20.0
    if s["outcome"] == "safe_stop":
        assert "returning home failed after the door was opened" in s["reason"]
