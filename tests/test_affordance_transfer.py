"""The affordance's depth-based transfer (skills/affordance/front_frame.py), the part it points
at (part.py) and the executive's run options it needs (--tune, --memory)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from skills.affordance.affordance import Affordance
from skills.affordance.front_frame import carry, front_frame, leaving_direction
from skills.affordance.image import ObjectImage, project
from skills.affordance.part import nearest_part, with_affordance_joint
from skills.perception.articulated_types import PartEstimate
from skills.perception.frame import camera_rays, look_at_pose

W, H = 320, 240
K = np.array([[300.0, 0, W / 2], [0, 300.0, H / 2], [0, 0, 1]])


def front_image(centre: np.ndarray, yaw_deg: float, half: tuple[float, float],
                knob_a: float | None, eye=(0.0, 0.3, 1.2), seed: int = 0) -> ObjectImage:
    """A depth image of a vertical rectangle (the object's front, facing -x turned by
    ``yaw_deg``) with a 4 cm square knob standing 4.5 cm off it at ``knob_a`` m along u."""
    rng = np.random.default_rng(seed)
    yaw = np.radians(yaw_deg)
    n = np.array([-np.cos(yaw), -np.sin(yaw), 0.0])         # toward the robot
    v = np.array([0.0, 0.0, 1.0])
    u = np.cross(v, n)
    T = look_at_pose(eye, centre)
    rays_cam = camera_rays(K, H, W).reshape(-1, 3)
    rays = rays_cam @ T[:3, :3].T
    o = T[:3, 3]
    depth = np.full(H * W, np.nan)
    mask = np.zeros(H * W, bool)
    for offset, lo, hi in ((0.0, (-half[0], -half[1]), (half[0], half[1])),
                           *(((0.045, (knob_a - 0.02, -0.02), (knob_a + 0.02, 0.02)),)
                             if knob_a is not None else ())):
        p0 = centre + offset * n
        t = ((p0 - o) @ n) / (rays @ n)                     # along the ray (z_cam = 1)
        P = o + t[:, None] * rays
        a, b = (P - p0) @ u, (P - p0) @ v
        hit = (a >= lo[0]) & (a <= hi[0]) & (b >= lo[1]) & (b <= hi[1]) & (t > 0)
        closer = hit & ~(depth < t)
        depth[closer] = t[closer]
        mask |= hit
    depth = depth + rng.normal(0.0, 0.0005, depth.shape)
    return ObjectImage(rgb=np.zeros((H, W, 3), np.uint8), mask=mask.reshape(H, W),
                       depth=depth.reshape(H, W).astype(np.float32), K=K.copy(),
                       T_world_cam=T)


def test_front_frame_recovers_a_turned_front():
    centre = np.array([1.0, 0.05, 0.6])
    img = front_image(centre, 12.0, (0.22, 0.30), None)
    f = front_frame(img)
    assert f is not None
    n_true = np.array([-np.cos(np.radians(12)), -np.sin(np.radians(12)), 0.0])
    assert np.degrees(np.arccos(f.n @ n_true)) < 2.0
    assert np.linalg.norm(f.centre - centre) < 0.015
    assert abs(f.half[0] - 0.22) < 0.02 and abs(f.half[1] - 0.30) < 0.02
    p = centre + 0.1 * f.u - 0.05 * f.v + 0.03 * f.n        # a point's place and back
    assert np.allclose(f.from_front(f.to_front(p)), p, atol=1e-9)


def test_a_contact_lands_on_the_same_place_of_a_bigger_turned_front():
    demo = front_image(np.array([1.0, 0.0, 0.6]), 0.0, (0.20, 0.30), 0.12)
    obs = front_image(np.array([0.95, -0.1, 0.65]), -8.0, (0.23, 0.33), 0.138)
    fd, fo = front_frame(demo), front_frame(obs)
    assert fd is not None and fo is not None
    contact_demo = fd.centre + 0.12 * fd.u + 0.045 * fd.n
    out = carry(fd, demo, contact_demo, fd.n, fo, obs)
    truth = fo.centre + 0.138 * fo.u + 0.045 * fo.n
    assert not out.reflected
    assert np.linalg.norm(out.contact_world - truth) < 0.015
    assert np.degrees(np.arccos(out.direction_world @ fo.n)) < 2.0


def test_a_mirrored_object_takes_the_reflected_contact():
    """A door hinged on the other side: its knob is on the other side of the front; the
    transfer reflects the demonstration because the knob is there, not because it was told."""
    demo = front_image(np.array([1.0, 0.0, 0.6]), 0.0, (0.20, 0.30), 0.15)
    obs = front_image(np.array([1.0, 0.05, 0.6]), 5.0, (0.21, 0.30), -0.155)
    fd, fo = front_frame(demo), front_frame(obs)
    assert fd is not None and fo is not None
    d_demo = 0.8 * fd.n + 0.6 * fd.u                    # leaves toward its own side too
    out = carry(fd, demo, fd.centre + 0.15 * fd.u + 0.045 * fd.n, d_demo, fo, obs)
    assert out.reflected
    truth = fo.centre - 0.155 * fo.u + 0.045 * fo.n
    assert np.linalg.norm(out.contact_world - truth) < 0.015
    assert out.direction_world @ fo.u < -0.5            # the sideways part reflected too
    straight = carry(fd, demo, fd.centre + 0.15 * fd.u + 0.045 * fd.n, d_demo, fd, demo)
    assert not straight.reflected and straight.shape_mismatch < out.shape_mismatch + 0.5


def test_leaving_direction_is_the_start_of_the_path():
    arc = np.array([[np.cos(t), np.sin(t), 0.0] for t in np.linspace(0, 1.2, 30)]) * 0.4
    d = leaving_direction(arc, min_m=0.04)
    assert d is not None and d[1] > 0.95               # tangent at the start, not the chord
    assert leaving_direction(np.zeros((5, 3))) is None


def _part(handle_a: float, width: float = 0.44) -> PartEstimate:
    n, u, v = np.array([-1.0, 0, 0]), np.array([0, -1.0, 0]), np.array([0, 0, 1.0])
    c = np.array([0.8, 0.0, 0.6])
    hc = c + handle_a * u + 0.045 * n
    return PartEstimate(point=c, normal=n, u=u, v=v, width=width, height=0.6, body_point=c,
                        body_half=(0.25, 0.35), handle_kind="bar", handle_centre=hc,
                        handle_dir=v, handle_length=0.12, handle_radius=0.012,
                        joint="prismatic", joint_point=hc, joint_axis=n)


def _aff(joint: str, hinge: str = "", direction=(-1.0, 0, 0), contact=(0.755, 0.18, 0.6)):
    return Affordance(contact_world=np.array(contact), direction_world=np.array(direction),
                      normal_world=np.array([-1.0, 0, 0]), contact_px=np.zeros(2),
                      direction_px=np.array([1.0, 0]), demo_id="d", task="t",
                      category="cabinet", joint=joint, hinge=hinge, amount=70.0)


def test_a_revolute_affordance_hinges_the_part_on_the_demonstrated_side():
    part = _part(-0.18)                                   # the handle on the -u (left) side
    far, _ = with_affordance_joint(part, _aff("revolute", "far"))
    near, _ = with_affordance_joint(part, _aff("revolute", "near"))
    a_far = (far.joint_point - part.point) @ part.u
    a_near = (near.joint_point - part.point) @ part.u
    assert far.joint == "revolute" and a_far == pytest.approx(0.22)
    assert a_near == pytest.approx(-0.22)
    for p in (far, near):   # a small positive turn swings the handle toward the robot
        hc_now = p.handle_now(np.radians(5.0))[0]
        assert (hc_now - part.handle_centre) @ part.normal > 0


def test_a_prismatic_affordance_keeps_a_good_axis_and_refuses_a_bad_one():
    part = _part(0.0)
    tilted = np.array([-np.cos(np.radians(10)), np.sin(np.radians(10)), 0.0])
    good, note = with_affordance_joint(part, _aff("prismatic", direction=tilted))
    assert np.allclose(good.joint_axis, tilted) and "10.0 deg" in note
    bad, note = with_affordance_joint(part, _aff("prismatic", direction=(-0.5, 0, -0.866)))
    assert np.allclose(bad.joint_axis, part.normal) and "60.0 deg off" in note
    pushed, _ = with_affordance_joint(part, _aff("prismatic", direction=(1.0, 0, 0)))
    assert np.allclose(pushed.joint_axis, part.normal)    # a push still opens positive


def test_the_nearest_handle_to_the_contact_or_why_none():
    top, bottom = _part(0.0), _part(0.0)
    bottom.handle_centre = bottom.handle_centre - np.array([0, 0, 0.3])
    near = nearest_part([top, bottom], top.handle_centre + np.array([0, 0.02, -0.03]))
    assert near is top
    why = nearest_part([top, bottom], top.handle_centre + np.array([0, 0.3, 0.0]))
    assert isinstance(why, str) and "30.0 cm away" in why


def test_projection_round_trip_of_the_synthetic_camera():
    img = front_image(np.array([1.0, 0.0, 0.6]), 0.0, (0.2, 0.3), None)
    uv = project(img, np.array([1.0, 0.0, 0.6]))
    assert np.all(np.abs(uv - [W / 2, H / 2]) < 1.0)


@pytest.mark.parametrize("tune, says", [
    ("retrieveAffordance.nope=1", "has no parameter 'nope'"),
    ("noSuchSkill.k=1", "no skill with tuning parameters"),
])
def test_a_bad_tune_is_exit_2_with_the_reason(tune, says):
    out = subprocess.run([sys.executable, "-m", "adl_exec.cli", "run", "open the drawer",
                          "--tune", tune, "--quiet"], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 2
    assert says in out.stderr and "--tune" in out.stderr and "Traceback" not in out.stderr


def test_the_drawer_opens_from_the_shipped_memory(tmp_path):
    """End to end (about 12 s): trees/affordance/open_drawer.yaml on a seed the memory was not
    recorded from; the transferred contact lands within 5 cm of the handle the task names
    (the evaluator's truth, read here only) and the top drawer is pulled out."""
    import json

    from adl_exec.registry import SkillRegistry
    from adl_exec.runner import run_task
    s = run_task("trees/affordance/open_drawer.yaml", seed=3, out_dir=tmp_path / "run",
                 registry=SkillRegistry())
    assert s["success"], s["reason"]
    assert s["measures"]["travel_fraction"]["top_drawer"] >= 0.75
    calls = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").open()]
    aff = next(e["info"]["affordance"] for e in calls if e.get("skill") == "retrieveAffordance"
               and e.get("status") == "success")
    truth = s["measures"]["handles_start"]["top_pull"]
    assert aff["demo_id"].startswith("open_drawer-") and aff["joint"] == "prismatic"
    assert np.linalg.norm(np.subtract(aff["contact_world"], truth["centre"])) < 0.05
    assert np.dot(aff["direction_world"], truth["open_dir"]) > np.cos(np.radians(10))
