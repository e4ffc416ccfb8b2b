"""The affordance memory's records: on-disk round trip, consistency checks, custom records,
the object mask on real frames and a real recorded drawer run (issue 17)."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from sim_helpers import ROOT, make_backend

from adl_exec.cli import main
from adl_exec.errors import SpecErrors
from adl_exec.yamlpos import load_yaml
from skills.affordance.custom import load_custom
from skills.affordance.demo import MAX_SIDE_PX, Demonstration, direction_of, load, save
from skills.affordance.image import ObjectImage, project
from skills.affordance.memory import Memory
from skills.affordance.segment import object_mask
from skills.perception.articulated import detect_parts, select_part
from skills.perception.frame import depth_to_points, look_at_pose


def synthetic(rng: np.random.Generator, h: int = 300, w: int = 400,
              demo_id: str = "synthetic-1") -> Demonstration:
    """A robot record of a 400 x 300 crop (downscaled on save) with a camera 1.5 m away."""
    mask = np.zeros((h, w), bool)
    mask[60:240, 80:330] = True
    depth = rng.uniform(1.0, 2.0, (h, w)).astype(np.float32)
    depth[:5, :5] = np.nan
    K = np.array([[500.0, 0, 190.0], [0, 500.0, 140.0], [0, 0, 1]])
    T_world_cam = look_at_pose([-1.0, 0.2, 1.4], [0.5, 0.0, 0.5])
    img = ObjectImage(rgb=rng.integers(0, 256, (h, w, 3), dtype=np.uint8), mask=mask,
                      depth=depth, K=K, T_world_cam=T_world_cam, origin_px=(30, 40))
    path_world = np.array([[0.5, 0.0, 0.5], [0.45, 0.0, 0.5], [0.4, 0.01, 0.5], [0.3, 0.0, 0.5]])
    traj_px = project(img, path_world)
    T_world_obj = np.eye(4)
    return Demonstration(id=demo_id, task="open the drawer", category="drawer", source="robot",
                         image=img, contact_px=traj_px[0], trajectory_px=traj_px,
                         direction_px=direction_of(traj_px), T_world_obj=T_world_obj,
                         contact_obj=path_world[0], trajectory_obj=path_world,
                         motion={"joint": "prismatic", "amount": 0.2},
                         provenance={"seed": 7})


def test_save_load_round_trip_scales_K_with_the_crop(tmp_path):
    demo = synthetic(np.random.default_rng(3))
    back = load(save(demo, tmp_path))
    s = MAX_SIDE_PX / 400
    assert back.image.shape == (round(300 * s), MAX_SIDE_PX)
    assert back.image.rgb.shape == (*back.image.shape, 3)
    assert back.image.mask.sum() > 0.9 * demo.image.mask.sum() * s * s
    # K scaled with the crop: a world point lands where the scaled original pixel is
    p = np.array([0.42, 0.05, 0.61])
    expected = (project(demo.image, p) + 0.5) * s - 0.5
    np.testing.assert_allclose(project(back.image, p), expected, atol=0.02)
    np.testing.assert_allclose(back.contact_px, (demo.contact_px + 0.5) * s - 0.5, atol=0.01)
    np.testing.assert_allclose(back.trajectory_px, (demo.trajectory_px + 0.5) * s - 0.5,
                               atol=0.01)
    np.testing.assert_allclose(back.direction_px, demo.direction_px, atol=1e-4)
    np.testing.assert_allclose(back.trajectory_obj, demo.trajectory_obj, atol=1e-4)
    np.testing.assert_array_equal(back.T_world_obj, demo.T_world_obj)
    np.testing.assert_allclose(back.image.T_world_cam, demo.image.T_world_cam, atol=1e-6)
    assert back.image.origin_px == (30, 40)
    assert np.isnan(back.image.depth[0, 0])                  # 0 mm = no return
    ok = np.isfinite(back.image.depth)
    small = cv2.resize(demo.image.depth, back.image.shape[::-1],
                       interpolation=cv2.INTER_NEAREST)
    np.testing.assert_allclose(back.image.depth[ok], small[ok], atol=6e-4)   # mm steps
    assert (back.task, back.category, back.source, back.motion) == \
        (demo.task, demo.category, demo.source, demo.motion)
    # saving the loaded record again changes nothing (no second downscale)
    again = load(save(back, tmp_path / "again"))
    np.testing.assert_array_equal(again.image.rgb, back.image.rgb)
    np.testing.assert_allclose(again.contact_px, back.contact_px, atol=0.01)
    assert Memory(tmp_path).check() == []


def test_check_finds_a_contact_off_the_mask_and_a_missing_file(tmp_path):
    rng = np.random.default_rng(5)
    good = synthetic(rng, demo_id="good")
    off = synthetic(rng, demo_id="off-mask")
    off.image.mask[:] = False
    off.image.mask[250:290, 10:40] = True          # far from the contact
    save(good, tmp_path)
    save(off, tmp_path)
    lost = synthetic(rng, demo_id="lost-rgb")
    (save(lost, tmp_path) / "rgb.png").unlink()
    mem = Memory(tmp_path)
    assert sorted(d.id for d in mem.demos) == ["good", "off-mask"]
    problems = [str(p) for p in mem.check()]
    assert any("off-mask" in p and "off the mask" in p for p in problems), problems
    assert any("lost-rgb" in p and "rgb.png missing" in p for p in problems), problems
    assert not any(p.split(":")[0].endswith("good") for p in problems), problems
    assert main(["memory", "check", "--memory", str(tmp_path)]) == 1
    assert main(["memory", "check", "--memory", str(tmp_path / "none")]) == 0   # empty


def test_a_bad_record_is_a_positioned_error(tmp_path):
    folder = save(synthetic(np.random.default_rng(9)), tmp_path)
    rec = folder / "record.yaml"
    text = rec.read_text()
    line = next(i for i, t in enumerate(text.splitlines(), 1) if t.startswith("direction_px"))
    rec.write_text(text.replace(
        next(t for t in text.splitlines() if t.startswith("direction_px")),
        "direction_px: [3.0, 4.0]"))
    with pytest.raises(SpecErrors) as err:
        load(folder)
    assert f"record.yaml:{line}:15: error: found a vector of length 5.0000, expected a unit" \
        in str(err.value)


def _custom(tmp_path: Path, **over) -> Path:
    rgb = np.full((120, 160, 3), 200, np.uint8)
    mask = np.zeros((120, 160), np.uint8)
    mask[20:100, 30:140] = 255
    cv2.imwrite(str(tmp_path / "img.png"), rgb)
    cv2.imwrite(str(tmp_path / "mask.png"), mask)
    fields = {"task": "open the drawer", "category": "drawer", "image": "img.png",
              "mask": "mask.png", "contact": "[60, 50]", "direction": "[0, 2]"}
    fields.update(over)
    f = tmp_path / "custom.yaml"
    f.write_text("".join(f"{k}: {v}\n" for k, v in fields.items()))
    return f


def test_custom_record_round_trip_and_its_positioned_errors(tmp_path, capsys):
    demo = load_custom(_custom(tmp_path))
    assert demo.source == "custom" and demo.image.K is None
    np.testing.assert_allclose(demo.direction_px, [0.0, 1.0])
    mem_dir = tmp_path / "mem"
    assert main(["memory", "add", str(tmp_path / "custom.yaml"), "--memory", str(mem_dir)]) == 0
    back = Memory(mem_dir).get("custom-custom")
    np.testing.assert_allclose(back.contact_px, [60, 50])
    assert Memory(mem_dir).check() == []
    capsys.readouterr()
    # a contact outside the 160 x 120 image: exit 2 at the contact's line and column
    f = _custom(tmp_path, contact="[60, 130]")
    assert main(["memory", "add", str(f), "--memory", str(mem_dir)]) == 2
    err = capsys.readouterr().err
    assert f"{f}:5:10: error: found pixel [60.0, 130.0], expected a pixel inside the " \
        f"160 x 120 image" in err
    assert "Traceback" not in err
    with pytest.raises(SpecErrors) as bad:
        load_custom(_custom(tmp_path, direction="[0, 0]", mask="nowhere.png"))
    text = str(bad.value)
    assert ":6:12: error: found a zero direction" in text
    assert ":4:7: error: found 'nowhere.png'" in text


@pytest.mark.parametrize("name", ["drawer", "cabinet"])
def test_object_mask_on_a_real_frame_is_the_object(name):
    world = load_yaml(ROOT / "worlds" / f"{name}.yaml").data
    backend, ctx = make_backend(1001, world)
    try:
        frame = ctx.camera.capture()
        T_world_base = np.asarray(ctx.model.T_world_base, float)
        parts = detect_parts(frame, T_world_base[:3, 3])
        assert not isinstance(parts, str), parts
        part = select_part(parts, "top" if name == "drawer" else "any", T_world_base[:3, 3])
        tcp = ctx.arm.tcp_pose()[:3, 3]
    finally:
        backend.close()
    mask = object_mask(frame, T_world_base, part=part)
    whole = ObjectImage(rgb=frame.rgb, mask=mask, K=frame.K, T_world_cam=frame.T_world_cam)
    u, v = np.round(project(whole, part.handle_centre)).astype(int)
    assert mask[v, u], "the handle is not in the mask"
    P = depth_to_points(frame)
    pts = P[mask & np.isfinite(frame.depth)]
    assert pts[:, 2].min() > 0.015, "floor pixels in the mask"
    extent = pts.max(axis=0) - pts.min(axis=0)
    assert extent[0] < 0.65 and extent[1] < 0.65 and pts[:, 2].max() < 0.95, extent
    # the face the part lies in is covered
    rel = P - part.point
    with np.errstate(invalid="ignore"):
        face = ((np.abs(rel @ part.normal) < 0.01) & (np.abs(rel @ part.u) < part.width / 2 - 0.02)
                & (np.abs(rel @ part.v) < part.height / 2 - 0.02))
    assert face.sum() > 2000
    assert (mask & face).sum() > 0.95 * face.sum()
    tu, tv = np.round(project(whole, tcp)).astype(int)
    if 0 <= tv < mask.shape[0] and 0 <= tu < mask.shape[1]:
        assert not mask[tv, tu], "the gripper is in the mask"
    # without the part, the component nearest its face is the same object
    near = object_mask(frame, T_world_base, near_world=part.point)
    assert (near & mask).sum() > 0.9 * mask.sum()


def test_object_mask_leaves_out_the_table_a_microwave_stands_on():
    world = load_yaml(ROOT / "worlds" / "microwave.yaml").data
    backend, ctx = make_backend(1000, world)
    try:
        frame = ctx.camera.capture()
        T_world_base = np.asarray(ctx.model.T_world_base, float)
        parts = detect_parts(frame, T_world_base[:3, 3])
        assert not isinstance(parts, str), parts
        part = select_part(parts, "any", T_world_base[:3, 3])
    finally:
        backend.close()
    mask = object_mask(frame, T_world_base, part=part)
    pts = depth_to_points(frame)[mask & np.isfinite(frame.depth)]
    bottom = float(part.body_point[2] - part.body_half[1])      # the front's lower edge
    assert np.mean(pts[:, 2] < bottom - 0.02) < 0.01, "the table top is in the mask"
    whole = ObjectImage(rgb=frame.rgb, mask=mask, K=frame.K, T_world_cam=frame.T_world_cam)
    u, v = np.round(project(whole, part.point)).astype(int)
    assert mask[v, u], "the door's face is not in the mask"
    assert 0.2 < np.ptp(pts[:, 2]) < 0.45, np.ptp(pts[:, 2])     # a microwave's height


def _segment_px(img: ObjectImage, a: np.ndarray, b: np.ndarray, p: np.ndarray) -> float:
    ua, ub = project(img, a), project(img, b)
    t = np.clip((p - ua) @ (ub - ua) / max(float((ub - ua) @ (ub - ua)), 1e-9), 0.0, 1.0)
    return float(np.linalg.norm(ua + t * (ub - ua) - p))


def test_a_recorded_drawer_run_puts_the_contact_on_the_perceived_handle(tmp_path, capsys):
    mem_dir = tmp_path / "mem"
    code = main(["memory", "record", "open the drawer", "--world", "worlds/drawer.yaml",
                 "--seeds", "1001", "--memory", str(mem_dir), "--runs", str(tmp_path / "runs")])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "seed 1001: success, record open_drawer-drawer-s1001" in out
    mem = Memory(mem_dir)
    assert mem.check() == []
    demo = mem.get("open_drawer-drawer-s1001")
    assert [d.id for d in mem.by_task("Open the drawer.")] == [demo.id]
    assert demo.category == "drawer" and demo.source == "robot"
    assert max(demo.image.shape) <= MAX_SIDE_PX
    (run,) = (tmp_path / "runs").iterdir()
    events = [json.loads(t) for t in (run / "events.jsonl").read_text().splitlines()]
    part = next(e["outputs"]["part"] for e in events
                if e.get("skill") == "detect_part" and e.get("status") == "success")
    c = np.asarray(part["handle_centre"], float)
    half = np.asarray(part["handle_dir"], float) * max(part["handle_length"], 0.0) / 2
    assert _segment_px(demo.image, c - half, c + half, demo.contact_px) < 4.0
    assert demo.motion["joint"] == "prismatic" and demo.motion["amount"] > 0.2
    # pulled toward the robot: along the object's x (its face normal)
    moved = demo.trajectory_obj[-1] - demo.trajectory_obj[0]
    assert moved[0] > 0.2 and abs(moved[1]) < 0.03 and abs(moved[2]) < 0.03
    assert demo.provenance["seed"] == 1001 and demo.provenance["outcome"] == "success"
    assert "measures" not in demo.provenance
