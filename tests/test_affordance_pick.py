"""Pick affordances (issue 17): a pick demonstration's contact height transferred onto another
mug (skills/affordance/pick.py), the recorder's pick evidence from a run's events
(skills/affordance/pick_record.py) and one real pick from the shipped memory."""

from __future__ import annotations

import json

import numpy as np
import pytest

from skills.affordance.demo import Demonstration
from skills.affordance.image import ObjectImage, project
from skills.affordance.pick import AffordanceGraspParams, demo_share, transfer_share
from skills.affordance.pick_record import (
    PickEvidence,
    cylinder_frame,
    cylinder_mask,
    lift_path,
    pick_demonstration,
    pick_evidence,
)
from skills.perception.frame import RGBDFrame, camera_rays, look_at_pose
from skills.perception.free_object_types import CylinderEstimate, SurfaceEstimate
from skills.pick.grasp import PickParams, pick_candidates

W, H = 320, 240
K = np.array([[300.0, 0, W / 2], [0, 300.0, H / 2], [0, 0, 1]])
TABLE = SurfaceEstimate(np.array([0.6, 0.0, 0.55]), np.array([1.0, 0.0, 0.0]), (0.3, 0.5))


def mug(base: tuple[float, float], radius: float, height: float) -> CylinderEstimate:
    return CylinderEstimate(np.array([base[0], base[1], 0.55]), radius, height, TABLE)


def pick_demo(contact_z: float, height: float, with_share: bool = False) -> Demonstration:
    """A pick record whose gripper closed on its mug's axis ``contact_z`` m above its base."""
    traj = np.array([[0.0, 0.0, contact_z], [0.0, 0.0, contact_z + 0.12]])
    motion = {"joint": "free", "amount": 0.12, "height_m": height, "radius_m": 0.03}
    if with_share:
        motion["grasp_share"] = contact_z / height
    img = ObjectImage(rgb=np.zeros((4, 4, 3), np.uint8), mask=np.ones((4, 4), bool))
    return Demonstration(id="pick_mug-synthetic", task="pick up the mug", category="mug",
                         source="robot", image=img, contact_px=np.zeros(2),
                         trajectory_px=np.array([[0.0, 3.0], [0.0, 0.0]]),
                         direction_px=np.array([0.0, -1.0]), T_world_obj=np.eye(4),
                         contact_obj=traj[0], trajectory_obj=traj, motion=motion)


@pytest.mark.parametrize("with_share", [False, True])
def test_a_contact_at_70_percent_of_a_10_cm_mug_lands_at_70_percent_of_a_12_cm_one(with_share):
    share = demo_share(pick_demo(0.07, 0.10, with_share))
    assert share == pytest.approx(0.7)
    new = mug((0.52, -0.15), 0.034, 0.12)
    s, point = transfer_share(share, new, AffordanceGraspParams())
    assert s == pytest.approx(0.7)
    np.testing.assert_allclose(point, [0.52, -0.15, 0.55 + 0.084], atol=1e-9)
    # the pick check grasps there, not at mid height
    for T, _ in pick_candidates(new, np.array([0.0, 0.0, 0.6]), PickParams(), s):
        np.testing.assert_allclose(T[:3, 3], point, atol=1e-9)
    mid = pick_candidates(new, np.array([0.0, 0.0, 0.6]), PickParams())[0][0]
    assert mid[2, 3] == pytest.approx(0.55 + 0.06)


def test_a_transferred_share_is_kept_on_the_wall_and_a_joint_demo_is_no_pick():
    s, point = transfer_share(0.97, mug((0.5, 0.0), 0.03, 0.10), AffordanceGraspParams())
    assert s == pytest.approx(0.85) and point[2] == pytest.approx(0.55 + 0.085)
    demo = pick_demo(0.05, 0.10)
    demo.motion["joint"] = "prismatic"
    with pytest.raises(ValueError, match="not a pick"):
        demo_share(demo)


def _call(skill: str, status: str = "success", **fields) -> dict:
    return {"kind": "skill_call", "skill": skill, "status": status, **fields}


def _obj_log(x: float) -> dict:
    return {"base": [x, -0.2, 0.55], "radius": 0.03, "height": 0.1}


def test_the_pick_evidence_is_the_object_and_lift_of_the_successful_pick():
    lift = {"kind": "lift", "start": [0.1] * 7, "end": [0.2] * 7}
    events = [
        _call("detect_free_object", outputs={"obj": _obj_log(0.50)}),
        _call("execute", inputs={"traj": {"kind": "free+approach", "start": [0] * 7,
                                          "end": [9] * 7}}),
        {"kind": "action", "name": "pick(mug, gripper, home, g, p, t, l)",
         "status": "failure"},
        _call("detect_free_object", outputs={"obj": _obj_log(0.53)}),
        _call("execute", inputs={"traj": lift}),
        {"kind": "action", "name": "pick(mug, gripper, home, g, p, t, l)",
         "status": "success"},
        _call("execute", inputs={"traj": {"kind": "lift", "start": [5] * 7, "end": [6] * 7}}),
    ]
    ev = pick_evidence(events)
    assert isinstance(ev, PickEvidence)
    np.testing.assert_allclose(ev.base, [0.53, -0.2, 0.55])        # the re-perceived object
    np.testing.assert_allclose(ev.q_close, lift["start"])
    np.testing.assert_allclose(ev.q_lifted, lift["end"])
    assert (ev.radius, ev.height) == (0.03, 0.1)
    assert pick_evidence(events[:3]) == "no successful pick in the run"
    no_lift = [events[0], events[5]]
    assert "without an executed lift" in str(pick_evidence(no_lift))
    assert "before any detect_free_object" in str(pick_evidence(events[4:6]))


class _Model:
    """Forward kinematics of a toy arm: the TCP at q[:3] (m), identity orientation."""

    def fk(self, q: np.ndarray) -> np.ndarray:
        T = np.eye(4)
        T[:3, 3] = np.asarray(q, float)[:3]
        return T


def test_a_pick_record_holds_the_contact_height_and_the_lift_in_the_object_frame():
    base, camera = np.array([0.55, -0.2, 0.55]), np.array([1.3, -0.45, 1.45])
    T = cylinder_frame(base, camera)
    to_cam = (camera - base)[:2] / np.linalg.norm((camera - base)[:2])
    np.testing.assert_allclose(T[:2, 0], to_cam)
    np.testing.assert_allclose(T[:3, 2], [0, 0, 1])
    ev = PickEvidence(base, 0.03, 0.10, np.r_[0.55, -0.2, 0.61, np.zeros(4)],
                      np.r_[0.55, -0.2, 0.73, np.zeros(4)])
    path = lift_path(_Model(), ev)
    np.testing.assert_allclose(path[0], [0.55, -0.2, 0.61])
    np.testing.assert_allclose(path[-1], [0.55, -0.2, 0.73])
    assert np.allclose(path[:, :2], path[0, :2])                # straight up
    T_cam = look_at_pose(camera, base)
    img = ObjectImage(rgb=np.zeros((H, W, 3), np.uint8), mask=np.ones((H, W), bool), K=K,
                      T_world_cam=T_cam)
    demo = pick_demonstration("pick up the mug", "mug", "pick_mug-t", img, path, ev, {},
                              np.zeros(3))
    np.testing.assert_allclose(demo.contact_obj, [0.0, 0.0, 0.06], atol=1e-9)
    assert demo.motion["joint"] == "free"
    assert demo.motion["amount"] == pytest.approx(0.12)
    assert demo.motion["grasp_share"] == pytest.approx(0.6)
    np.testing.assert_allclose(demo.contact_px, project(img, path[0]))
    assert demo.direction_px[1] < -0.9                          # up in the image


def test_a_cylinder_mask_holds_the_mug_not_its_support():
    base, r, h = np.array([0.5, -0.2, 0.55]), 0.03, 0.10
    T = look_at_pose(np.array([0.2, -0.2, 1.4]), base)
    rays = camera_rays(K, H, W).reshape(-1, 3) @ T[:3, :3].T
    o = T[:3, 3]
    depth = (0.55 - o[2]) / rays[:, 2]                           # the table plane
    t_top = (base[2] + h - o[2]) / rays[:, 2]                    # the mug's top cap
    top = np.hypot(*(o[:2] + t_top[:, None] * rays[:, :2] - base[:2]).T) <= r
    depth[top] = t_top[top]
    frame = RGBDFrame(rgb=np.zeros((H, W, 3), np.uint8),
                      depth=depth.reshape(H, W).astype(np.float32), K=K, T_world_cam=T)
    mask = cylinder_mask(frame, base, r, h)
    assert mask.reshape(-1)[top].all()
    assert not mask.reshape(-1)[~top].any()
    with pytest.raises(ValueError, match="no depth point"):
        cylinder_mask(frame, base + [0.3, 0.0, 0.0], r, h)


def test_the_mug_is_picked_from_the_shipped_memory_and_put_back(tmp_path):
    """End to end (about 8 s): trees/affordance/pick_mug.yaml on a seed the memory was not
    recorded from: the grasp height is the retrieved demonstration's share of the mug's
    height; the mug was lifted while held and stands back upright where it was (the
    evaluator's measures, read here only)."""
    from adl_exec.console import ConsoleReporter
    from adl_exec.registry import SkillRegistry
    from adl_exec.runner import run_task
    from skills.affordance.memory import Memory, default_memory_dir

    s = run_task("trees/affordance/pick_mug.yaml", seed=4, out_dir=tmp_path / "run",
                 registry=SkillRegistry(), console=ConsoleReporter(None))
    assert s["success"], s["reason"]
    m = s["measures"]
    assert m["mug_max_lift_m"] >= 0.05 and m["bottle_max_lift_m"] == 0.0
    assert np.linalg.norm(np.subtract(m["mug_position_m"], m["mug_start_m"])[:2]) < 0.03
    assert m["mug_tilt_deg"] < 10.0 and m["mug_released"] and not m["knocked_over"]
    calls = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").open()]
    grasp = next(e["info"] for e in calls if e.get("skill") == "affordanceGrasp"
                 and e.get("status") == "success")
    demo = Memory(default_memory_dir()).get(grasp["demo_id"])
    assert demo.id.startswith("pick_mug-")
    assert grasp["share"] == pytest.approx(demo.motion["grasp_share"], abs=1e-4)
    truth = np.add(m["mug_start_m"], [0.0, 0.0, grasp["share"] * m["mug_size_m"][1]])
    assert np.linalg.norm(np.subtract(grasp["contact_world"], truth)) < 0.01


def _bench():
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import affordance
    return affordance


def test_the_benchmark_judges_a_pick_by_the_lift_the_put_back_and_the_neighbours():
    bench = _bench()
    m = {"mug_max_lift_m": 0.12, "mug_start_m": [0.55, -0.2, 0.55],
         "mug_position_m": [0.56, -0.2, 0.55], "mug_tilt_deg": 1.0, "mug_released": True,
         "mug_size_m": [0.03, 0.1], "bottle_tilt_deg": 0.0, "knocked_over": []}
    ok = {"success": True, "outcome": "success", "measures": m}
    assert bench.picked_failure(ok, "mug") == ""
    low = {**ok, "measures": {**m, "mug_max_lift_m": 0.02}}
    assert "lifted 2.0 cm" in bench.picked_failure(low, "mug")
    moved = {**ok, "measures": {**m, "mug_position_m": [0.60, -0.2, 0.55]}}
    assert "put down 5.0 cm" in bench.picked_failure(moved, "mug")
    knocked = {**ok, "measures": {**m, "bottle_tilt_deg": 80.0}}
    assert "knocked over: bottle" in bench.picked_failure(knocked, "mug")
    assert "no pick measures" in bench.picked_failure(ok, "bottle")
    err = bench.pick_errors(m, "mug", None, {"share": 0.7,
                                             "contact_world": [0.55, -0.2, 0.55 + 0.072]})
    assert err["contact_mm"] == pytest.approx(2.0)


@pytest.mark.slow
def test_a_demonstration_grasped_high_makes_the_pick_grasp_high_on_another_mug(tmp_path):
    """End to end (about 12 s; slow: the file's default real run is the one above): a pick
    recorded with the hand closing at 70 % of its mug's height (seed 1000, the generic tree
    tuned so) is the whole memory; on an unrecorded mug (seed 4: another radius, height and
    place) the pick grasps at 70 % of that mug's height, within 1 cm of its true axis there
    (the evaluator's measures), and succeeds."""
    from adl_exec.console import ConsoleReporter
    from adl_exec.registry import SkillRegistry
    from adl_exec.runner import run_task
    from skills.affordance.recorder import record

    memory = tmp_path / "memory"
    r = record("pick up the mug", 1000, memory, world="worlds/shelf.yaml",
               runs_root=tmp_path / "rec", tune={"isPickPossible": {"grasp_height": 0.7}})
    assert r.demo_id == "pick_mug-shelf-s1000", r.why
    s = run_task("trees/affordance/pick_mug.yaml", seed=4, out_dir=tmp_path / "run",
                 registry=SkillRegistry(), console=ConsoleReporter(None),
                 tune={"retrieveAffordance": {"memory": str(memory)}})
    assert s["success"], s["reason"]
    calls = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").open()]
    grasp = next(e["info"] for e in calls if e.get("skill") == "affordanceGrasp"
                 and e.get("status") == "success")
    assert grasp["share"] == pytest.approx(0.7, abs=0.01)
    m = s["measures"]
    truth = np.add(m["mug_start_m"], [0.0, 0.0, 0.7 * m["mug_size_m"][1]])
    assert np.linalg.norm(np.subtract(grasp["contact_world"], truth)) < 0.01
    assert m["mug_max_lift_m"] >= 0.05 and m["mug_tilt_deg"] < 10.0
