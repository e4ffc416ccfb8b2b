"""Boxes (issue 16): the placeable kind's ``shape: box``; the box fit in depth against the
world's truth (which only the test reads); the grasp across its narrower side; a known,
printed packet whose model the world file gives the robot (``model: true``), found by the
known-object detector; each task end to end on one seed."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pybullet as p
import pytest
import yaml
from sim_helpers import ROOT, entity, make_backend, run_skill, run_task

from skills.perception.box_fit import edge_distance, fit_box
from skills.perception.detect_box import DetectBox
from skills.perception.free_object import (
    FreeObjectParams,
    _upright,
    detect_surfaces,
    detect_upright,
)
from skills.perception.free_object_types import BoxEstimate, CylinderEstimate, SurfaceEstimate
from skills.perception.known_box import box_on_surface
from skills.perception.known_object import DetectObject
from skills.pick.box_grasp import box_candidates
from skills.pick.grasp import PickParams

TABLE = SurfaceEstimate(np.array([0.7, 0.0, 0.55]), np.array([1.0, 0.0, 0.0]), (0.3, 0.5))


def world(name: str) -> dict:
    return yaml.safe_load((ROOT / "worlds" / name).read_text())


def yaw_of(body: int, client: int) -> float:
    _, q = p.getBasePositionAndOrientation(body, physicsClientId=client)
    return float(p.getEulerFromQuaternion(q)[2])


def axis_error_deg(u: np.ndarray, yaw: float) -> float:
    """The angle between ``u`` and the yaw's x axis, as lines (mod 180 deg)."""
    d = np.degrees(np.arctan2(u[1], u[0]) - yaw)
    return float(abs((d + 90.0) % 180.0 - 90.0))


def box_points(centre_xy, yaw, size, height, rng, eye=(1.3, -0.45, 1.45), step=0.004):
    """The points a camera at ``eye`` sees of an upright box on TABLE: its top and the faces
    turned toward it, with 1 mm noise."""
    R = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    hx, hy = size[0] / 2, size[1] / 2
    z0 = TABLE.z
    gx, gy = np.meshgrid(np.arange(-hx, hx, step), np.arange(-hy, hy, step))
    top = np.column_stack([gx.ravel(), gy.ravel()])
    pts = [np.column_stack([top @ R.T + centre_xy, np.full(len(top), z0 + height)])]
    zs = np.arange(z0 + 0.005, z0 + height, step)
    for axis, half, other in ((0, hx, hy), (1, hy, hx)):
        for sign in (1, -1):
            n = np.zeros(2)
            n[axis] = sign
            if (R @ n) @ (np.asarray(eye[:2]) - centre_xy) <= 0:
                continue                                   # faces away from the camera
            t = np.arange(-other, other, step)
            face = np.zeros((len(t), 2))
            face[:, axis], face[:, 1 - axis] = sign * half, t
            xy = face @ R.T + centre_xy
            pts.append(np.column_stack([np.repeat(xy, len(zs), 0), np.tile(zs, len(xy))]))
    P = np.vstack(pts)
    return P + rng.normal(0.0, 0.001, P.shape)


def cylinder_points(centre_xy, radius, height, rng, step=0.004):
    a = np.arange(-np.pi / 2, np.pi / 2, step / radius)          # the half facing +x
    zs = np.arange(TABLE.z + 0.005, TABLE.z + height, step)
    side = np.column_stack([np.repeat(centre_xy[0] + radius * np.cos(a), len(zs)),
                            np.repeat(centre_xy[1] + radius * np.sin(a), len(zs)),
                            np.tile(zs, len(a))])
    g = np.arange(-radius, radius, step)
    gx, gy = np.meshgrid(g, g)
    inside = gx ** 2 + gy ** 2 < radius ** 2
    cap = np.column_stack([gx[inside] + centre_xy[0], gy[inside] + centre_xy[1],
                           np.full(inside.sum(), TABLE.z + height)])
    P = np.vstack([side, cap])
    return P + rng.normal(0.0, 0.001, P.shape)


def test_edge_distance_inside_and_outside():
    d = edge_distance(np.array([[0.0, 0.0], [0.09, 0.0], [0.12, 0.0], [0.13, 0.06]]),
                      np.zeros(2), np.array([1.0, 0.0]), (0.1, 0.05))
    assert np.allclose(d, [0.05, 0.01, 0.02, np.hypot(0.03, 0.01)])


@pytest.mark.parametrize("yaw_deg", [0.0, 17.0, -35.0, 80.0])
def test_a_box_is_fitted_and_a_cylinder_stays_a_cylinder(yaw_deg):
    rng = np.random.default_rng(int(yaw_deg) + 100)
    yaw = np.radians(yaw_deg)
    pts = box_points(np.array([0.6, -0.1]), yaw, (0.11, 0.06), 0.14, rng)
    box = fit_box(pts, TABLE, FreeObjectParams())
    assert isinstance(box, BoxEstimate), box
    assert np.linalg.norm(box.base[:2] - [0.6, -0.1]) < 0.004, box.base
    assert axis_error_deg(box.u, yaw) < 2.0, box.u                 # u along the longer side
    assert abs(box.half[0] - 0.055) < 0.003 and abs(box.half[1] - 0.03) < 0.003, box.half
    assert abs(box.height - 0.14) < 0.003 and box.base[2] == TABLE.z
    assert isinstance(_upright(pts, TABLE, FreeObjectParams()), BoxEstimate)
    cyl = cylinder_points(np.array([0.6, 0.1]), 0.03, 0.10, rng)
    assert isinstance(_upright(cyl, TABLE, FreeObjectParams()), CylinderEstimate)


def test_box_grasps_close_across_the_narrow_side_with_the_palm_clear():
    box = BoxEstimate(np.array([0.6, -0.1, 0.55]), np.array([1.0, 0.0, 0.0]), (0.055, 0.03),
                      0.14, TABLE)
    cands = box_candidates(box, np.array([0.0, 0.0, 0.6]), PickParams())
    T, a = cands[0]
    assert np.allclose(a, [1.0, 0.0, 0.0])                 # from the robot, along the box
    assert abs(abs(T[:3, 1] @ [0.0, 1.0, 0.0]) - 1.0) < 1e-9   # fingers across its 6 cm
    assert np.isclose(T[0, 3], 0.6 - 0.055 + PickParams().box_grip_depth_m)
    assert all(abs(T[:3, 1] @ [1.0, 0.0, 0.0]) < 1e-9 for T, _ in cands)


def test_a_pose_lying_askew_is_no_upright_box():
    T = np.eye(4)
    T[:3, :3] = np.array(p.getMatrixFromQuaternion(
        p.getQuaternionFromEuler([0.4, 0.0, 0.0]))).reshape(3, 3)
    T[:3, 3] = [0.6, 0.0, 0.62]
    out = box_on_surface(T, np.array([0.11, 0.06, 0.14]), [TABLE])
    assert isinstance(out, str) and "from upright" in out
    T[:3, :3] = np.eye(3)
    assert isinstance(box_on_surface(T, np.array([0.11, 0.06, 0.14]), [TABLE]), BoxEstimate)


@pytest.mark.parametrize("seed", [0, 13])   # 13: a packet top big enough to be a "surface"
def test_the_box_is_found_in_depth(seed):
    backend, ctx = make_backend(seed, world("shelf_box.yaml"))
    try:
        backend.advance(0.3)
        truth = backend.entities["box"]
        res = run_skill(DetectBox, ctx, select="nearest")
        assert res.status.name == "SUCCESS", res.reason
        box = res.outputs["obj"]
        assert np.linalg.norm(box.base[:2] - truth.base_centre()[:2]) < 0.008, box.to_log()
        assert axis_error_deg(box.u, yaw_of(truth.body, truth.client)) < 3.0, box.to_log()
        assert np.allclose(sorted(box.half), sorted(np.array(truth.size) / 2), atol=0.004)
        base = ctx.model.T_world_base[:3, 3]
        frame = ctx.camera.capture()
        found, _ = detect_upright(frame, base, detect_surfaces(frame, base))
        assert sum(isinstance(o, CylinderEstimate) for o in found) == 1      # the bottle
    finally:
        backend.close()


def test_the_packets_model_comes_from_the_world_file_and_finds_it(tmp_path, monkeypatch):
    monkeypatch.setenv("ADL_EXEC_CACHE", str(tmp_path))
    backend, ctx = make_backend(5, world("shelf_packet.yaml"))
    try:
        assert list(ctx.object_models) == ["packet"]
        assert np.allclose(ctx.object_models["packet"].size, [0.11, 0.06, 0.14])
        assert list(tmp_path.glob("object_models/box_*.npz"))              # cached
        backend.advance(0.3)
        truth = backend.entities["packet"]
        res = run_skill(DetectObject, ctx, object="packet")
        assert res.status.name == "SUCCESS", res.reason
        box = res.outputs["obj"]
        assert np.linalg.norm(box.base - truth.base_centre()) < 0.01, box.to_log()
        assert axis_error_deg(box.u, yaw_of(truth.body, truth.client)) < 3.0, box.to_log()
        assert run_skill(DetectObject, ctx, object="mug").status.name == "FAILURE"
    finally:
        backend.close()


def bad_world(tmp_path, **packet) -> subprocess.CompletedProcess:
    """The packet's section with ``packet``'s keys changed (None: left out)."""
    w = world("shelf_packet.yaml")
    section = entity(w, "packet")
    section.update(packet)
    for key in [k for k, v in packet.items() if v is None]:
        del section[key]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(w, sort_keys=False))
    return subprocess.run([sys.executable, "-m", "adl_exec.cli", "validate", str(path)],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)


@pytest.mark.parametrize("change, expected", [
    ({"size": [{"nominal": 0.11, "range": 0.01}, 0.06]}, "a model is of one size"),
    ({"texture_seed": None}, "a box with a texture_seed"),
    ({"size": None}, "size: [x, y]"),
    ({"radius": 0.03}, "radius for a cylinder or bowl"),
])
def test_a_modelled_or_box_entity_that_cannot_be_is_refused_with_its_place(tmp_path, change,
                                                                            expected):
    proc = bad_world(tmp_path, **change)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    out = proc.stdout + proc.stderr
    assert "bad.yaml:" in out and expected in out and "Traceback" not in out, out


@pytest.mark.parametrize("phrase, name", [("put the box on the shelf", "box"),
                                          ("put the packet on the shelf", "packet")])
def test_the_box_and_the_packet_go_on_the_shelf_upright(tmp_path, phrase, name):
    s = run_task(phrase, 2, tmp_path)
    m = s["measures"]
    assert m["placed"] is True and m["target_error_m"] < 0.03 and m["tilt_deg"] < 10, m
    assert m["released"] is True and m["knocked_over"] == [], m
    assert m[f"{name}_max_lift_m"] > 0.05, m
