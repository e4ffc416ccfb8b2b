"""Getting a mug out of a cabinet: the front of a part is the patch connected to its face, the
open carcass is hollow in the planning scene, an object under a cabinet's top is seen, and
the whole task (open, take out, put on the table, close) on one seed."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yaml
from sim_helpers import ROOT, entity, make_backend, run_skill, run_task

from skills.manipulation.scene import BODY_DEPTH, WALL_M, carcass_boxes, hollow
from skills.perception.articulated_types import PartEstimate
from skills.perception.free_object import detect_cylinders, detect_surfaces
from skills.perception.front_rect import connected_span
from skills.user import LookAt


def test_connected_span_leaves_out_what_merely_lines_up() -> None:
    """A 0.4 m face with a handle's 5 cm shadow in it, and 25 cm to its side a table's back
    face in the same plane, reaching lower: the span is the face's alone."""
    rng = np.random.default_rng(0)
    face = rng.uniform([-0.2, -0.19], [0.2, 0.19], (4000, 2))
    face = face[~((np.abs(face[:, 0] - 0.15) < 0.025) & (np.abs(face[:, 1]) < 0.06))]
    table = rng.uniform([-0.75, -0.6], [-0.45, -0.15], (3000, 2))
    (a_lo, a_hi), (b_lo, b_hi) = connected_span(np.vstack([face, table]), np.zeros(2))
    assert a_lo == pytest.approx(-0.2, abs=0.005) and a_hi == pytest.approx(0.2, abs=0.005)
    assert b_lo == pytest.approx(-0.19, abs=0.005) and b_hi == pytest.approx(0.19, abs=0.005)


def _door(q_deg: float) -> PartEstimate:
    """A 0.40 x 0.38 m door facing the robot (-x) at x = 0.6, hinged on its +y edge."""
    return PartEstimate(
        point=np.array([0.6, 0.0, 0.75]), normal=np.array([-1.0, 0.0, 0.0]),
        u=np.array([0.0, -1.0, 0.0]), v=np.array([0.0, 0.0, 1.0]), width=0.40, height=0.38,
        body_point=np.array([0.62, 0.0, 0.75]), body_half=(0.20, 0.19), handle_kind="bar",
        handle_centre=np.array([0.555, -0.16, 0.75]), handle_dir=np.array([0.0, 0.0, 1.0]),
        handle_length=0.12, handle_radius=0.011, joint="revolute",
        joint_point=np.array([0.62, 0.20, 0.75]), joint_axis=np.array([0.0, 0.0, -1.0]),
        q=float(np.radians(q_deg)))


def _inside(point: np.ndarray, boxes: dict) -> list[str]:
    """The boxes (axis-aligned here: the door faces -x) holding ``point``."""
    return [n for n, (c, half) in boxes.items()
            if np.all(np.abs(point - c) <= half[[0, 1, 2]])]


def test_an_open_carcass_is_hollow_behind_its_door() -> None:
    door = _door(70.0)
    assert hollow(door, door.q) and not hollow(door, np.radians(30.0))
    assert not hollow(dataclasses.replace(door, joint="prismatic"), 1.0)   # a drawer
    boxes = carcass_boxes(door)
    assert set(boxes) == {f"carcass:{s}" for s in ("side0", "side1", "top", "bottom", "back")}
    # the opening (the leaf shrunk by the rim) is free at every depth short of the back
    for depth in (0.02, 0.15, BODY_DEPTH - WALL_M - 0.01):
        for dy, dz in ((0.0, 0.0), (0.16, 0.15), (-0.16, -0.15)):
            assert _inside(np.array([0.62 + depth, dy, 0.75 + dz]), boxes) == []
    # the rims round it and the back are not
    assert _inside(np.array([0.75, 0.19, 0.75]), boxes) == ["carcass:side1"]
    assert _inside(np.array([0.75, -0.19, 0.75]), boxes) == ["carcass:side0"]
    assert _inside(np.array([0.75, 0.0, 0.75 + 0.18]), boxes) == ["carcass:top"]
    assert _inside(np.array([0.75, 0.0, 0.75 - 0.18]), boxes) == ["carcass:bottom"]
    assert _inside(np.array([0.62 + BODY_DEPTH - 0.005, 0.0, 0.75]), boxes) == ["carcass:back"]


def test_a_mug_under_the_cabinet_top_is_seen_on_the_cabinet_floor() -> None:
    world = yaml.safe_load((ROOT / "worlds" / "cabinet_mug.yaml").read_text())
    entity(world, "cabinet")["parts"][0]["initial"] = 65.0
    backend, ctx = make_backend(100, world)
    try:
        backend.advance(0.5)
        run_skill(LookAt, ctx, view="table")
        frame = ctx.camera.capture()
        base = np.asarray(ctx.model.T_world_base[:3, 3], float)
        surfaces = detect_surfaces(frame, base)
        objs, _ = detect_cylinders(frame, base, surfaces)
        truth = backend.entities["mug"]
        import pybullet as p

        centre, _ = p.getBasePositionAndOrientation(truth.body, physicsClientId=backend.client)
        assert len(objs) == 1, [o.base for o in objs]      # not also on the counter below
        mug = objs[0]
        assert np.linalg.norm(mug.base[:2] - np.asarray(centre[:2])) < 0.006
        assert mug.support.z == pytest.approx(centre[2] - truth.height / 2, abs=0.006)
        assert mug.radius == pytest.approx(truth.radius, abs=0.004)
    finally:
        backend.close()


def test_get_me_the_mug_from_the_cabinet(tmp_path) -> None:
    m = run_task("get me the mug from the cabinet", 100, tmp_path / "run")["measures"]
    assert m["placed"] and m["target_error_m"] < 0.03 and m["released"]
    assert m["door_max_angle_deg"] > 55.0          # opened for the hand to reach in
    assert m["door_angle_deg"] < 3.0 and m["at_rest"]    # and shut again


def test_a_stopped_straight_motion_got_to_the_pose_before_its_stop() -> None:
    """13 poses 5 mm apart over 6 cm, stopped at the 7th: the 6th, 2.5 cm along, was met."""
    from skills.motion.errors import StoppedAtPose, reached_m

    assert reached_m(StoppedAtPose("retreat", 7, 13, "joint 4"), 0.06) == pytest.approx(0.025)
    assert reached_m(StoppedAtPose("lift", 1, 25, "collision"), 0.12) < 0.0    # none met


def test_a_part_left_open_may_be_grasped_to_close_it_alone() -> None:
    """Closed: the grasp must open it by the look-ahead.  Open: back to closed and a little
    further open, or else back to closed alone (a drawer far out, its handle near the arm)."""
    from skills.manipulation.grasp import PartGraspParams, task_ends

    p = PartGraspParams()
    drawer = dataclasses.replace(_door(0.0), joint="prismatic",
                                 joint_axis=np.array([-1.0, 0.0, 0.0]), q=0.0)
    assert task_ends(drawer, p) == [[pytest.approx(p.lookahead_prismatic_m)]]
    ends = task_ends(dataclasses.replace(drawer, q=0.2), p)
    assert ends[0] == [0.0, pytest.approx(0.2 + 0.3 * p.lookahead_prismatic_m)]
    assert ends[1] == [0.0]
