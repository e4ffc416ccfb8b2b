"""Rim-pinch affordances (issue 17): a bowl pick's record says where round the rim, from the
side facing the robot, and how deep the hand pinched (skills/affordance/pick_record.py); the
pinch carries onto another bowl as far round from the robot and as deep
(skills/affordance/pick.py); isRimPickPossibleAt plans there (skills/pick/grasp_at.py); one
real pick from the shipped memory."""

from __future__ import annotations

import json

import numpy as np
import pytest

from skills.affordance.demo import Demonstration
from skills.affordance.image import ObjectImage
from skills.affordance.pick import AffordanceGraspParams, demo_rim, transfer_rim
from skills.affordance.pick_record import PickEvidence, azimuth_from_robot, grasp_kind
from skills.perception.free_object_types import CylinderEstimate, SurfaceEstimate
from skills.pick.grasp import PickParams, rim_candidates

TABLE = SurfaceEstimate(np.array([0.6, 0.0, 0.55]), np.array([1.0, 0.0, 0.0]), (0.3, 0.5))
ROBOT = np.array([0.0, 0.0, 0.6])


def bowl(x: float, y: float, radius: float, height: float) -> CylinderEstimate:
    return CylinderEstimate(np.array([x, y, 0.55]), radius, height, TABLE, open_top=True)


def rim_point(b: CylinderEstimate, from_robot_deg: float, below_top_m: float) -> np.ndarray:
    """The point on ``b``'s rim ``from_robot_deg`` round (counter-clockwise) from the side
    facing ROBOT, ``below_top_m`` under its top."""
    to_robot = (ROBOT - b.base)[:2]
    a = np.arctan2(to_robot[1], to_robot[0]) + np.radians(from_robot_deg)
    return b.base + np.array([b.radius * np.cos(a), b.radius * np.sin(a),
                              b.height - below_top_m])


def rim_demo(motion: dict) -> Demonstration:
    img = ObjectImage(rgb=np.zeros((4, 4, 3), np.uint8), mask=np.ones((4, 4), bool))
    return Demonstration(id="pick_bowl-synthetic", task="pick up the bowl", category="bowl",
                         source="robot", image=img, contact_px=np.zeros(2),
                         trajectory_px=np.array([[0.0, 3.0], [0.0, 0.0]]),
                         direction_px=np.array([0.0, -1.0]), T_world_obj=np.eye(4),
                         contact_obj=np.zeros(3), trajectory_obj=np.zeros((2, 3)),
                         motion=motion)


def test_the_azimuth_is_counted_counter_clockwise_from_the_side_facing_the_robot():
    base = np.array([0.6, 0.0, 0.55])
    assert azimuth_from_robot(np.array([-1.0, 0.0, 0.0]), base, ROBOT) == pytest.approx(0.0)
    assert np.degrees(azimuth_from_robot(np.array([0.0, -1.0, 0.0]), base, ROBOT)) == \
        pytest.approx(90.0)
    assert abs(np.degrees(azimuth_from_robot(np.array([1.0, 0.0, 0.0]), base, ROBOT))) == \
        pytest.approx(180.0)


@pytest.mark.parametrize("from_robot_deg", [0.0, -60.0, 90.0])
def test_a_bowl_pick_record_holds_where_round_the_rim_and_how_deep_the_hand_closed(
        from_robot_deg):
    b = bowl(0.56, -0.2, 0.065, 0.055)
    ev = PickEvidence(b.base, b.radius, b.height, np.zeros(7), np.zeros(7))
    kind = grasp_kind(rim_point(b, from_robot_deg, 0.012), ev, ROBOT)
    assert kind["grasp"] == "rim"
    assert kind["azimuth_deg"] == pytest.approx(from_robot_deg, abs=0.01)
    assert kind["below_top_m"] == pytest.approx(0.012, abs=1e-4)
    # a side grasp's TCP closes on the axis: no azimuth to keep
    on_axis = b.base + np.array([0.004, -0.003, 0.03])
    assert grasp_kind(on_axis, ev, ROBOT) == {"grasp": "side"}


def test_a_pinch_lands_as_far_round_from_the_robot_and_as_deep_on_another_bowl():
    az_deg, below = demo_rim(rim_demo({"joint": "free", "grasp": "rim", "azimuth_deg": -60.0,
                                       "below_top_m": 0.012}))
    new = bowl(0.50, 0.10, 0.072, 0.062)     # elsewhere (the robot seen from another side),
    share, az, point = transfer_rim(az_deg, below, new, ROBOT, AffordanceGraspParams())
    np.testing.assert_allclose(point, rim_point(new, -60.0, 0.012), atol=1e-9)
    assert share == pytest.approx((0.062 - 0.012) / 0.062)    # as deep in metres
    # the pick check's first candidates pinch there, the fingers across the wall
    for T, approach in rim_candidates(new, ROBOT, PickParams(rim_turns_deg=(0.0,)), share,
                                      az)[:2]:
        np.testing.assert_allclose(T[:3, 3], point, atol=1e-9)
        radial = (point - new.base) * np.array([1.0, 1.0, 0.0]) / new.radius
        assert abs(float(T[:3, 1] @ radial)) == pytest.approx(1.0, abs=1e-9)
        np.testing.assert_allclose(approach, [0.0, 0.0, -1.0])
    # too deep a pinch is kept on the wall's upper half
    s_deep, _, _ = transfer_rim(0.0, 0.05, new, ROBOT, AffordanceGraspParams())
    assert s_deep == pytest.approx(0.5)


@pytest.mark.parametrize("motion", [{"joint": "free", "grasp": "side"},
                                    {"joint": "free"},
                                    {"joint": "prismatic"}])
def test_a_side_grasp_or_a_joint_demonstration_is_no_rim_pinch(motion):
    with pytest.raises(ValueError, match="no rim pinch"):
        demo_rim(rim_demo(motion))


def test_the_bowl_is_pinched_where_the_shipped_memory_pinched_and_put_back(tmp_path):
    """End to end (about 10 s): trees/affordance/pick_bowl.yaml on a seed the memory was not
    recorded from: the pinch is as far round from the robot as the retrieved
    demonstration's, on the true rim within 1.5 cm (the evaluator's measures, read here
    only), taken there, and the bowl was lifted and stands back upright where it was."""
    from adl_exec.console import ConsoleReporter
    from adl_exec.registry import SkillRegistry
    from adl_exec.runner import run_task
    from skills.affordance.memory import Memory, default_memory_dir

    s = run_task("trees/affordance/pick_bowl.yaml", seed=4, out_dir=tmp_path / "run",
                 registry=SkillRegistry(), console=ConsoleReporter(None))
    assert s["success"], s["reason"]
    m = s["measures"]
    assert m["bowl_max_lift_m"] >= 0.05 and m["bowl_tilt_deg"] < 10.0 and m["bowl_released"]
    assert np.linalg.norm(np.subtract(m["bowl_position_m"], m["bowl_start_m"])[:2]) < 0.03
    calls = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").open()]
    done = [e for e in calls if e.get("kind") == "skill_call" and e.get("status") == "success"]
    pinch = next(e["info"] for e in done if e["skill"] == "affordanceRimGrasp")
    demo = Memory(default_memory_dir()).get(pinch["demo_id"])
    assert demo.id.startswith("pick_bowl-") and demo.motion["grasp"] == "rim"
    assert pinch["demo_azimuth_deg"] == pytest.approx(demo.motion["azimuth_deg"])
    start, (radius, height) = np.asarray(m["bowl_start_m"]), m["bowl_size_m"]
    true_bowl = CylinderEstimate(start, radius, height, TABLE, open_top=True)
    truth = rim_point(true_bowl, demo.motion["azimuth_deg"], (1 - pinch["share"]) * height)
    assert np.linalg.norm(np.subtract(pinch["contact_world"], truth)) < 0.015
    planned = next(e["info"] for e in done if e["skill"] == "isRimPickPossibleAt")
    assert planned["pinch"] == "as given"
