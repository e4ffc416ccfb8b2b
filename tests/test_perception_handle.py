"""Handle and hinge detection from the simulated depth camera, checked against ground truth.

The tests may read the door's ground truth; the detector only sees the Frame.
"""

from __future__ import annotations

import copy
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pybullet as p
import pybullet_data
import pytest
import yaml
from sim_helpers import entity

from adl_exec.geometry import Pose
from adl_exec.skill import SkillContext, Status
from skills.perception.handle import DetectHandle, detect_handle
from skills.perception.types import DoorEstimate, HandleEstimate
from skills.sim.camera import RGBDCamera
from skills.sim.door import Door, door_params, sample_door_spec

WORLD = yaml.safe_load((Path(__file__).resolve().parents[1] / "worlds" / "door.yaml").read_text())


def angle_deg(a, b) -> float:
    c = np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b)
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


class Scene:
    """A DIRECT client with floor, pedestal, the Panda at home, a sampled door and the camera."""

    def __init__(self, seed: int, door_overrides: dict | None = None, with_door=True,
                 with_robot=True):
        world = copy.deepcopy(WORLD)
        door_cfg = {**door_params(entity(world, "door")), **(door_overrides or {})}
        arm = entity(world, "arm")
        self.client = c = p.connect(p.DIRECT)
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=c)
        p.loadURDF("plane.urdf", physicsClientId=c)
        rng = np.random.default_rng(seed)
        self.door = Door(c, sample_door_spec(door_cfg, rng)) if with_door else None
        if with_robot:
            half = [v / 2 for v in arm["mount"]["pedestal"]["size"]]
            p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=half,
                                                        physicsClientId=c),
                              p.createVisualShape(p.GEOM_BOX, halfExtents=half,
                                                  physicsClientId=c),
                              [0, 0, half[2]], physicsClientId=c)
            robot = p.loadURDF("franka_panda/panda.urdf", arm["base"]["position"],
                               useFixedBase=True, physicsClientId=c)
            for j, q in enumerate(arm["named_configs"]["home"]):
                p.resetJointState(robot, j, q, physicsClientId=c)
        self.camera = RGBDCamera(c, entity(world, "head"), rng)
        self.time = 0.0

    def close(self):
        p.disconnect(self.client)


def errors(handle: HandleEstimate, door_est: DoorEstimate, door: Door) -> dict:
    gt = door.true_handle_pose()
    hinge = door.true_hinge()
    off = door_est.hinge_point - hinge["point"]
    return {
        "pivot_mm": 1000 * float(np.linalg.norm(handle.pivot - gt["pivot"])),
        "axis_deg": angle_deg(handle.axis, gt["axis"]),
        "bar_deg": angle_deg(handle.bar_dir, gt["bar_dir"]),
        "hinge_mm": 1000 * float(np.linalg.norm(off[:2])),  # horizontal distance to the axis
        "length_mm": 1000 * abs(handle.length - gt["length"]),
    }


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_detects_handle_and_hinge(seed):
    scene = Scene(seed)
    try:
        out = detect_handle(scene.camera.capture())
        assert not isinstance(out, str), out
        handle, door_est = out
        e = errors(handle, door_est, scene.door)
        assert e["pivot_mm"] < 20.0, e
        assert e["axis_deg"] < 5.0 and e["bar_deg"] < 5.0, e
        assert e["hinge_mm"] < 50.0, e
        assert e["length_mm"] < 15.0, e
        assert abs(door_est.width - scene.door.spec.width) < 0.03
        assert angle_deg(door_est.normal, scene.door.outward_normal()) < 3.0
        assert angle_deg(door_est.hinge_axis, [0, 0, 1]) < 3.0
        assert handle.confidence > 0.5 and handle.n_points > 100
        log = handle.to_log()
        assert len(log["pivot"]) == 3 and isinstance(log["n_points"], int)
        assert len(door_est.to_log()["hinge_point"]) == 3
    finally:
        scene.close()


def test_right_hinged_door():
    scene = Scene(11, {"hinge_side": "right"})
    try:
        out = detect_handle(scene.camera.capture())
        assert not isinstance(out, str), out
        e = errors(*out, scene.door)
        assert e["pivot_mm"] < 20.0 and e["bar_deg"] < 5.0 and e["hinge_mm"] < 50.0, e
        assert out[0].bar_dir[1] < -0.9  # toward the hinge at -y
    finally:
        scene.close()


def test_no_handle_gives_a_reason():
    scene = Scene(0, {"with_handle": False})
    try:
        out = detect_handle(scene.camera.capture())
        assert isinstance(out, str) and "handle" in out
    finally:
        scene.close()


def test_no_door_gives_a_reason():
    scene = Scene(0, with_door=False)
    try:
        out = detect_handle(scene.camera.capture())
        assert isinstance(out, str)
    finally:
        scene.close()


def context_of(camera: RGBDCamera) -> SkillContext:
    """A skill context with only a camera (captures at t = 1.25 s) and the robot's base."""
    T_world_base = Pose(np.array([0.0, 0.0, 0.6]), np.array([0, 0, 0, 1.0])).matrix()
    model = SimpleNamespace(T_world_base=T_world_base)
    head = SimpleNamespace(capture=lambda: camera.capture(1.25))
    return SkillContext(camera=head, model=model)  # type: ignore[arg-type]


def test_detect_handle_skill_with_stand_in_devices():
    scene = Scene(3)
    try:
        skill = DetectHandle(context_of(scene.camera))
        assert DetectHandle.name == "detect_handle"
        assert [pr.name for pr in DetectHandle.outputs()] == ["handle", "door"]
        assert DetectHandle.inputs() == ()
        res = skill.start({})
        assert res.status is Status.SUCCESS, res.reason
        assert isinstance(res.outputs["handle"], HandleEstimate)
        assert isinstance(res.outputs["door"], DoorEstimate)
        assert errors(res.outputs["handle"], res.outputs["door"], scene.door)["pivot_mm"] < 20
        assert "detect_s" in res.info
    finally:
        scene.close()
    empty = Scene(0, with_door=False, with_robot=False)
    try:
        res = DetectHandle(context_of(empty.camera)).start({})
        assert res.status is Status.FAILURE and res.reason
    finally:
        empty.close()


def test_partly_turned_handle_direction_follows():
    scene = Scene(5)
    try:
        door = scene.door
        p.resetJointState(door.body, door.handle_joint, np.radians(15.0),
                          physicsClientId=scene.client)
        out = detect_handle(scene.camera.capture())
        assert not isinstance(out, str), out
        e = errors(*out, door)
        assert e["bar_deg"] < 5.0 and e["pivot_mm"] < 20.0, e
        assert out[0].bar_dir[2] < -0.2  # the free end points down
    finally:
        scene.close()


# ---------------------------------------------------------------------- knobs and 3-D edges
def _knob_scene(seed: int, hinge_side: str):
    from skills.sim.objects import add_knob_door

    scene = Scene(seed, with_door=False)
    world = copy.deepcopy(WORLD)
    door_cfg = {**door_params(entity(world, "door")), "hinge_side": hinge_side}
    spec = sample_door_spec(door_cfg, np.random.default_rng(seed))
    return scene, add_knob_door(scene.client, spec)


@pytest.mark.parametrize("seed,side", [(0, "left"), (1, "right"), (2, "left")])
def test_knob_centre_within_1cm(seed, side):
    scene, truth = _knob_scene(seed, side)
    try:
        out = detect_handle(scene.camera.capture())
        assert not isinstance(out, str), out
        handle, door_est = out
        assert handle.kind == "knob"
        assert 1000 * np.linalg.norm(handle.pivot - truth["pivot"]) < 10.0
        assert angle_deg(handle.axis, truth["axis"]) < 5.0
        assert abs(handle.radius - truth["radius"]) < 0.006
        hinge = truth["door"].true_hinge()
        assert np.linalg.norm((door_est.hinge_point - hinge["point"])[:2]) < 0.05
    finally:
        scene.close()


@pytest.mark.parametrize("seed", [0, 2])
def test_lever_within_1cm_5deg(seed):
    scene = Scene(seed)
    try:
        out = detect_handle(scene.camera.capture())
        assert not isinstance(out, str), out
        e = errors(*out, scene.door)
        assert out[0].kind == "lever"
        assert e["pivot_mm"] < 10.0 and e["axis_deg"] < 5.0 and e["bar_deg"] < 5.0, e
    finally:
        scene.close()


def test_hough_finds_the_bar_as_a_parallel_line_pair():
    from skills.perception.handle_shapes import _parallel_pairs

    # two 60 px segments 12 px apart, one long door edge, one crossing segment
    segs = np.array([[100, 100, 160, 101], [100, 112, 158, 113], [50, 20, 50, 400],
                     [120, 80, 125, 140]], float)
    pairs = _parallel_pairs(segs, (5, 30))
    assert len(pairs) == 1
    overlap, mid = pairs[0]
    assert overlap > 50 and abs(mid[1] - 106.5) < 1.0


def test_curvature_edges_fire_on_a_crease_not_on_a_plane():
    from skills.perception.cloud import curvature_edges, organized_normals

    H, W = 60, 80
    u = np.arange(W)[None, :].repeat(H, 0) * 0.002
    v = np.arange(H)[:, None].repeat(W, 1) * 0.002
    z = 1.0 + np.where(u < 0.08, 0.0, (u - 0.08) * 1.0)  # a 45-degree crease at u = 0.08
    P = np.dstack([u, v, z]).astype(np.float32)
    edges = curvature_edges(organized_normals(P))
    cols = 3 + np.flatnonzero(edges[10:-10, 3:-3].any(axis=0))  # (image borders aside)
    assert len(cols) and np.all(np.abs(cols - 40) <= 2)


def _bench():
    import importlib.util

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("perception_bench",
                                                  root / "benchmarks" / "perception.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_lever_with_its_bar_hidden_is_not_reported_as_a_knob():
    """Benchmark scene 40, second head pose: the arm hides the bar, the visible stem stub is
    round.  The detector must say "not found" (a tree then asks for another view), not report
    a knob; from the first head pose the lever is found."""
    bench = _bench()
    sc = bench.handle_scene(40)
    out2 = detect_handle(sc["frame2"])
    assert isinstance(out2, str) or out2[0].kind == "lever", out2
    out1 = detect_handle(sc["frame"])
    assert not isinstance(out1, str), out1
    e = bench.score_handle(out1, sc["truth"])
    assert e["kind_ok"] and e["pos_mm"] < 10 and e["ori_deg"] < 5, e


def test_handle_hidden_by_the_arm_says_occluded():
    """Benchmark scene 46: from the first head pose the arm hides the lever completely; the
    reason says so, and the second view finds it."""
    bench = _bench()
    sc = bench.handle_scene(46)
    assert sc["truth"]["visible_fraction"] < bench.OCCLUDED_BELOW
    out = detect_handle(sc["frame"])
    assert isinstance(out, str) and "occluded" in out, out
    e = bench.score_handle(detect_handle(sc["frame2"]), sc["truth"])
    assert e["detected"] and e["pos_mm"] < 10 and e["ori_deg"] < 5, e
