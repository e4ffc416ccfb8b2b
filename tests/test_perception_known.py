"""MOPED-style known-object detection on rendered scenes (occlusion, two instances)."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from adl_exec.skill import SkillContext, Status
from skills.perception.known_object import DetectObject, detect_objects
from skills.perception.object_model import mean_shift
from skills.perception.types import ObjectPose
from skills.sim import objects as ob

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("perception_bench",
                                               ROOT / "benchmarks" / "perception.py")
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


@pytest.fixture(scope="module")
def assets():
    return ob.AssetDir()


@pytest.fixture(scope="module")
def model(assets):
    return bench.known_model(assets)


def test_model_has_3d_keypoints_on_the_object(model):
    assert len(model.points) > 1000 and model.descriptors.shape == (len(model.points), 128)
    assert np.all(np.abs(model.points) <= np.asarray(bench.KNOWN_SIZE) / 2 + 0.005)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_pose_within_1cm_5deg_partly_occluded(seed, assets, model):
    sc = bench.known_scene(seed, assets)
    out = detect_objects(sc["frame"], model)
    assert not isinstance(out, str), out
    e = bench.score_known(out, sc["truth"])
    assert e["pos_mm"] < 10.0 and e["ori_deg"] < 5.0 and e["extra"] == 0, e
    assert all(0 < o.confidence <= 1 and o.reprojection_px < 3 for o in out)


def test_two_instances_are_both_found(assets, model):
    sc = bench.known_scene(0, assets)  # seed % 3 == 0: two instances
    assert len(sc["truth"]["instances"]) == 2
    out = detect_objects(sc["frame"], model)
    assert not isinstance(out, str), out
    e = bench.score_known(out, sc["truth"])
    assert len(out) == 2 and e["pos_mm"] < 10.0 and e["ori_deg"] < 5.0, e


@pytest.mark.parametrize("seed", [57, 82])
def test_former_failures_lying_second_instance_and_flat_face(seed, assets, model):
    """57: a second instance lying on its side (few matches) was missed; 82: RANSAC PnP on one
    small face gave a pose 6 cm off in depth, rejected, so nothing was found.  The 3-D/3-D
    RANSAC on the keypoints' depth and the sequential search over unexplained matches find
    both."""
    sc = bench.known_scene(seed, assets)
    out = detect_objects(sc["frame"], model)
    assert not isinstance(out, str), out
    e = bench.score_known(out, sc["truth"])
    assert len(out) == len(sc["truth"]["instances"]), e
    assert e["pos_mm"] < 10.0 and e["ori_deg"] < 5.0 and e["extra"] == 0, e


def test_absent_object_reports_a_reason(assets, model):
    out = detect_objects(bench.known_scene(100_000, assets, absent=True)["frame"], model)
    assert isinstance(out, str) and out


def test_mean_shift_separates_clusters():
    rng = np.random.default_rng(0)
    xy = np.vstack([rng.normal([100, 100], 10, (30, 2)), rng.normal([400, 300], 10, (30, 2))])
    labels = mean_shift(xy, 60.0)
    assert len(set(labels[:30])) == 1 and len(set(labels[30:])) == 1
    assert labels[0] != labels[30]


def test_skill_uses_the_contexts_object_models(assets, model):
    """The skill finds the box by its model and reports it as an upright box on the table
    (its footprint and height the model's, its base on the table's top)."""
    sc = bench.known_scene(2, assets)
    camera = SimpleNamespace(capture=lambda: sc["frame"])
    robot = SimpleNamespace(T_world_base=np.eye(4))
    ctx = SkillContext(camera=camera, model=robot,    # type: ignore[arg-type]
                       object_models={"textured_box": model})
    skill = DetectObject(ctx)
    res = skill.start({"object": "textured_box"})
    assert res.status is Status.SUCCESS, res.reason
    assert isinstance(res.outputs["pose"], ObjectPose)
    box, truth = res.outputs["obj"], sc["truth"]["instances"][0]
    assert abs(box.height * box.half[0] * box.half[1] * 4 - np.prod(bench.KNOWN_SIZE)) < 1e-6
    assert np.linalg.norm(box.base[:2] - truth[:2, 3]) < 0.01
    assert skill.start({"object": "mug"}).status is Status.FAILURE
