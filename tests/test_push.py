"""Pushing a hinged part open from behind its leaf (skills/manipulation/push.py): where the
fingertips go, how the hand trails the leaf, and the cabinet task that pulls, then pushes."""

from __future__ import annotations

import numpy as np
import pytest
from sim_helpers import run_task

from skills.manipulation.push_geometry import (
    PushParams,
    contact_poses,
    edge_confirmed,
    hinge_radius,
    lag_pose,
    leaf_frame,
    seen_edge,
)
from skills.manipulation.scene import CLEARANCE, FACE_THICKNESS
from skills.perception.articulated_types import PartEstimate
from skills.perception.frame import RGBDFrame


def cabinet_door(hinge_left: bool, q_deg: float) -> PartEstimate:
    """A 0.49 x 0.66 m leaf facing the robot (-x) at x = 0.78, hinged at its left (+y) or
    right edge, its axis signed so that a positive angle swings the handle toward the robot."""
    s = 1.0 if hinge_left else -1.0
    return PartEstimate(
        point=np.array([0.78, 0.0, 0.42]), normal=np.array([-1.0, 0.0, 0.0]),
        u=np.array([0.0, 1.0, 0.0]), v=np.array([0.0, 0.0, 1.0]), width=0.49, height=0.66,
        body_point=np.array([0.80, 0.0, 0.38]), body_half=(0.24, 0.38), handle_kind="bar",
        handle_centre=np.array([0.735, -s * 0.19, 0.47]), handle_dir=np.array([0.0, 0.0, 1.0]),
        handle_length=0.14, handle_radius=0.012, joint="revolute",
        joint_point=np.array([0.78, s * 0.245, 0.42]), joint_axis=np.array([0.0, 0.0, -s]),
        q=float(np.radians(q_deg)))


def test_leaf_frame_points_from_the_hinge_to_the_free_edge():
    for left in (True, False):
        n, e, v = leaf_frame(cabinet_door(left, 0.0))
        assert np.allclose(n, [-1, 0, 0]) and np.allclose(v, [0, 0, 1])
        assert np.allclose(e, [0, -1 if left else 1, 0])


@pytest.mark.parametrize("left", [True, False])
@pytest.mark.parametrize("q_deg", [0.0, 35.0])
def test_the_fingertips_touch_the_inner_face_near_the_free_edge(left, q_deg):
    """Every candidate puts the fingertips (tip_m beyond the tool frame) on the leaf's inner
    face, as the planning scene models it, inside the leaf, within the insets of its free
    edge; the fingers point into the leaf (the way it swings open) and the frame is a
    rotation."""
    part, p = cabinet_door(left, q_deg), PushParams()
    c, n, u = part.face_now()
    _, e0, _ = leaf_frame(part)
    R_q, _ = part.transform(part.q)
    e = R_q @ e0
    poses = contact_poses(part, p, part.q)
    assert len(poses) == (len(p.insets_m) * len(p.heights) * len(p.tilts_deg)
                          * len(p.leans_deg) * 2)
    for T, approach in poses:
        R = T[:3, :3]
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0.999
        assert np.allclose(approach, R[:, 2])
        tip = T[:3, 3] + R[:, 2] * p.tip_m
        depth = (c - tip) @ n
        assert depth == pytest.approx(FACE_THICKNESS + CLEARANCE, abs=1e-9)
        from_edge = 0.5 * part.width - (tip - c) @ e
        assert min(p.insets_m) - 1e-9 <= from_edge <= max(p.insets_m) + 1e-9
        assert abs((tip - c)[2]) < 0.5 * part.height
        tilt = np.degrees(np.arccos(R[:, 2] @ n))
        assert min(p.tilts_deg) - 1e-6 <= tilt <= max(p.tilts_deg) + 1e-6


def test_the_hand_trails_the_leaf_by_the_gap():
    """Turned back about the hinge by gap / radius, the fingertips keep their radius and
    height and sit the gap behind the leaf's inner face (to first order)."""
    part, p = cabinet_door(True, 35.0), PushParams()
    c, n, _ = part.face_now()
    for T, _ in contact_poses(part, p, part.q)[:12]:
        tip = T[:3, 3] + T[:3, 2] * p.tip_m
        r = hinge_radius(part, tip)
        T_lag = lag_pose(part, T, -p.gap_m / r)
        tip_lag = T_lag[:3, 3] + T_lag[:3, 2] * p.tip_m
        assert hinge_radius(part, tip_lag) == pytest.approx(r, abs=1e-9)
        assert tip_lag[2] == pytest.approx(tip[2], abs=1e-9)
        behind = (c - tip_lag) @ n - (FACE_THICKNESS + CLEARANCE)
        assert behind == pytest.approx(p.gap_m, rel=0.05)


def test_the_cabinet_is_pulled_part_of_the_way_then_pushed_past_60_degrees(tmp_path):
    """trees/open_cabinet.yaml on one seed: the door is pulled to ~35 deg by its handle, let
    go and pushed on from behind its leaf; the evaluator measures it past 60 deg, at rest,
    with no unsafe contact."""
    summary = run_task("open the cabinet", 105, tmp_path / "run")
    m = summary["measures"]
    assert m["door_angle_deg"] > 60.0 and m["at_rest"], m
    assert not summary["safety"]["violations"], summary["safety"]
    names = [a["name"].split("(")[0] for a in summary["actions"]]
    assert names.index("openArticulated") < names.index("pushArticulated") \
        < names.index("withdraw"), names


def synthetic_frame(part: PartEstimate, edge_m: float, occluder: bool) -> RGBDFrame:
    """A depth image of the leaf ``part`` (its plane at its opening) ending ``edge_m`` from the
    hinge, a wall 0.6 m behind it, and optionally a box in front hiding its far part: ray
    casting through a 160 x 120 pinhole camera at the robot's shoulder looking at the leaf."""
    W, H, f = 160, 120, 120.0
    K = np.array([[f, 0, W / 2], [0, f, H / 2], [0, 0, 1.0]])
    eye, target = np.array([0.0, 0.55, 1.45]), np.array([0.7, 0.0, 0.45])
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = np.column_stack([x, y, z]), eye
    c, n, _ = part.face_now()
    R_q, _ = part.transform(part.q)
    _, e0, v0 = leaf_frame(part)
    e, v = R_q @ e0, R_q @ v0
    hinge = np.asarray(part.joint_point, float)
    cols, rows = np.meshgrid(np.arange(W), np.arange(H))
    rays = np.stack([(cols - W / 2) / f, (rows - H / 2) / f, np.ones_like(cols, float)], -1)
    d = rays.reshape(-1, 3) @ T[:3, :3].T                    # world directions, per pixel
    t_leaf = ((c - eye) @ n) / (d @ n)                       # the leaf's plane
    pt = eye + t_leaf[:, None] * d
    on = (t_leaf > 0) & ((pt - hinge) @ e > 0) & ((pt - hinge) @ e < edge_m) \
        & (np.abs((pt - c) @ v) < part.height / 2)
    hits = [np.where(on, t_leaf, np.inf),
            np.where(d[:, 0] > 0, (1.4 - eye[0]) / np.maximum(d[:, 0], 1e-9), np.inf)]
    if occluder:                                             # a box where an arm would be
        lo, hi = np.array([0.25, 0.08, 0.65]), np.array([0.40, 0.25, 1.05])
        with np.errstate(divide="ignore", invalid="ignore"):
            t0, t1 = (lo - eye) / d, (hi - eye) / d
        near = np.max(np.minimum(t0, t1), axis=1)
        far = np.min(np.maximum(t0, t1), axis=1)
        hits.append(np.where((near < far) & (near > 0), near, np.inf))
    t = np.min(hits, axis=0)
    depth = np.where(np.isfinite(t), t * (d @ z), np.nan).reshape(H, W).astype(np.float32)
    return RGBDFrame(np.zeros((H, W, 3), np.uint8), depth, K, T)


def test_an_edge_counts_as_seen_only_where_the_image_shows_it_ending():
    """The free edge of a 0.49 m leaf opened 35 deg: seen in full, it is found within 2 cm and
    confirmed (the wall is seen just beyond it); with a box hiding the far part of the leaf,
    the points stop short and that short edge is not confirmed, so the estimate's stands."""
    part = cabinet_door(True, 35.0)
    clear = synthetic_frame(part, 0.49, occluder=False)
    edge = seen_edge(clear, part, min_points=20)
    assert edge is not None and abs(edge - 0.49) < 0.02, edge
    assert edge_confirmed(clear, part, edge)
    hidden = synthetic_frame(part, 0.49, occluder=True)
    short = seen_edge(hidden, part, min_points=20)
    assert short is not None and short < 0.40, short
    assert not edge_confirmed(hidden, part, short)
