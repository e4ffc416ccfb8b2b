"""A hinged door found open and pushed closed: the open leaf measured against its box's front
(skills/perception/articulated_open.py), the fingertips on its outer face
(skills/manipulation/push_geometry.py), and the cabinet task that closes it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import yaml
from sim_helpers import ROOT, entity, make_backend, run_task
from test_push import cabinet_door

from adl_exec.geometry import rotation_about
from skills.manipulation.push import stroke_end
from skills.manipulation.push_geometry import PushParams, contact_poses, lag_angle, leaf_frame
from skills.manipulation.scene import CLEARANCE
from skills.motion.errors import MotionError, StoppedAtPose
from skills.perception.articulated import detect_parts
from skills.perception.articulated_open import (
    box_front,
    closed_estimate,
    hinged_at,
    opening_from_front,
)
from skills.perception.articulated_types import PartEstimate
from skills.perception.free_object_types import SurfaceEstimate

BASE = np.array([0.0, 0.0, 0.6])


def overlay_door(hinge_left: bool, q_deg: float) -> PartEstimate:
    """``cabinet_door`` hung as the cabinet's is: its hinge at the edge of its back face, 2 cm
    behind the outer face, on the box's front (x = 0.80)."""
    door = cabinet_door(hinge_left, q_deg)
    return replace(door, joint_point=door.joint_point + np.array([0.02, 0.0, 0.0]))


def seen_open(hinge_left: bool, q_deg: float) -> PartEstimate:
    """The leaf of ``overlay_door`` as a detector sees it open: its face turned by ``q`` about
    the hinge, reported closed (q = 0) in that turned frame."""
    closed = overlay_door(hinge_left, q_deg)
    c, n, u = closed.face_now()
    R, t = closed.transform(closed.q)
    return replace(closed, point=c, normal=n, u=u, v=R @ closed.v,
                   handle_centre=R @ closed.handle_centre + t,
                   handle_dir=R @ closed.handle_dir, q=0.0)

# the cabinet's top, its front at x = 0.80 (where the door's back face and hinge are)
TOP = SurfaceEstimate(np.array([1.025, 0.0, 0.76]), np.array([1.0, 0.0, 0.0]), (0.225, 0.245))


@pytest.mark.parametrize("left", [True, False])
@pytest.mark.parametrize("q_deg", [40.0, 75.0])
def test_an_open_leaf_turned_back_by_its_opening_is_its_closed_face(left, q_deg):
    """From the leaf seen open and the box's top: the front faces the robot, the hinge is
    where the leaf's plane meets it (at the front's end, where this leaf's hinge is), the
    opening is the angle between them (within 0.1 deg), and the estimate, moved by that
    opening, puts the face and handle back where they were seen."""
    seen = seen_open(left, q_deg)
    found = box_front(None, [TOP], seen, BASE)
    assert found is not None
    _, front, hinge = found
    assert np.allclose(front[0], [-1.0, 0.0, 0.0])
    assert np.linalg.norm((hinge - seen.joint_point)[:2]) < 1e-9, hinge   # the prior's leaf
    hinged = hinged_at(seen, hinge)
    q = opening_from_front(hinged, front[0])
    assert q == pytest.approx(np.radians(q_deg), abs=np.radians(0.1))
    est = closed_estimate(hinged, q, TOP, front)
    assert np.allclose(est.normal, front[0], atol=1e-9)
    c, n, _ = est.face_now()
    assert np.allclose(c, hinged.point, atol=1e-9) and np.allclose(n, seen.normal, atol=1e-9)
    h, _, _ = est.handle_now()
    assert np.allclose(h, seen.handle_centre, atol=1e-9)
    assert est.q == pytest.approx(q) and "open" in est.hypothesis


def test_a_box_top_whose_front_is_away_from_the_hinge_is_not_its_box():
    """The leaf's plane must meet the box's front at its end: 20 cm deeper, no box is found;
    nor is one for a leaf in the front's own plane (closed)."""
    seen = seen_open(True, 60.0)
    far = SurfaceEstimate(np.array([1.225, 0.0, 0.76]), np.array([1.0, 0.0, 0.0]),
                          (0.225, 0.245))
    assert box_front(None, [far], seen, BASE) is None
    assert box_front(None, [TOP], cabinet_door(True, 0.0), BASE) is None


@pytest.mark.parametrize("left", [True, False])
def test_closing_the_fingertips_touch_the_outer_face_and_lead_the_leaf(left):
    """Closing (side -1): every fingertip lies on the leaf's outer face as modelled, the
    fingers point into it; the hand's lag is negative (it stays in front, at a larger
    opening), and turned by it the fingertips sit the gap in front of the face."""
    part, p = cabinet_door(left, 70.0), PushParams()
    c, n, _ = part.face_now()
    poses = contact_poses(part, p, part.q, side=-1)
    assert len(poses) == (len(p.insets_m) * len(p.heights) * len(p.close_tilts_deg)
                          * len(p.close_leans_deg) * len(p.rolls_deg))
    _, e0, _ = leaf_frame(part)
    for T, _ in poses:
        tip = T[:3, 3] + T[:3, 2] * p.tip_m
        assert (tip - c) @ n == pytest.approx(CLEARANCE, abs=1e-9)
        assert T[:3, 2] @ n < -0.3
        lag = lag_angle(part, T, p.gap_m, side=-1)
        assert lag < 0
        R = rotation_about(part.joint_axis, -lag)
        tip_lag = R @ (tip - part.joint_point) + part.joint_point
        assert (tip_lag - c) @ n == pytest.approx(CLEARANCE + p.gap_m, rel=0.05)


def test_the_open_cabinet_is_found_open_from_the_side_its_handle_faces():
    """worlds/cabinet_open.yaml, the door set open 40, 65 and 90 deg: from the camera view on
    the side the door faces, the detector reports a revolute part open by the angle the
    simulator has it at, within 2 deg (up to 80 deg; at 90 deg the leaf is edge-on to the
    other view and the test only asks that nothing be reported closed)."""
    world = yaml.safe_load((ROOT / "worlds" / "cabinet_open.yaml").read_text())
    for seed, q_deg in ((104, 40.0), (101, 65.0), (102, 80.0)):
        entity(world, "cabinet")["parts"][0]["initial"] = q_deg
        backend, ctx = make_backend(seed, world)
        try:
            backend.advance(0.2)
            found = []
            for name, view in ctx.camera.views().items():
                ctx.camera.point_at(view)
                out = detect_parts(ctx.camera.capture(), BASE)
                if not isinstance(out, str):
                    found += [(name, e) for e in out]
        finally:
            backend.close()
        assert found, (seed, q_deg)
        for name, e in found:
            assert e.joint == "revolute", (seed, name, e.joint)
            assert abs(np.degrees(e.q) - q_deg) < 2.0, (seed, name, np.degrees(e.q))


def test_the_open_cabinet_is_pushed_closed(tmp_path):
    """trees/close_cabinet.yaml on one seed: the door left open is found, pushed closed from in
    front of its leaf and sensed closed; the evaluator measures it within 3 deg of closed, at
    rest, with no unsafe contact, the arm home."""
    summary = run_task("close the cabinet", 100, tmp_path / "run")
    m = summary["measures"]
    assert abs(m["door_angle_deg"]) <= 3.0 and m["door_max_angle_deg"] > 45.0, m
    assert m["at_rest"], m
    assert not summary["safety"]["violations"], summary["safety"]
    names = [a["name"].split("(")[0] for a in summary["actions"]]
    assert "pushClosed" in names and "withdraw" in names, names


def test_a_closing_arc_stopped_along_the_way_becomes_a_shorter_stroke():
    """An arc from the hand's start (the opening now minus the lag) to ``q_end`` that stopped
    at pose 60 of 100 ends ``stroke_back_poses`` poses short of it instead; a failure with no
    pose along the arc (the withdrawal's, or a plain one) gives no stroke."""
    part, p = cabinet_door(True, 70.0), PushParams()
    lag, q_end = -0.05, np.radians(-1.5)
    q0 = part.q - lag
    q = stroke_end(StoppedAtPose("pull", 60, 100, "collision"), part, lag, q_end, p)
    assert q == pytest.approx(q0 + (q_end - q0) * (60 - p.stroke_back_poses) / 100)
    assert part.q > q > q_end
    assert stroke_end(StoppedAtPose("retreat", 5, 10, "collision"), part, lag, q_end, p) is None
    assert stroke_end(MotionError("no IK"), part, lag, q_end, p) is None
