"""Spoon-in-bowl detection on rendered tabletop scenes, checked against ground truth."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from adl_exec.skill import SkillContext, Status
from skills.perception.spoon import DetectSpoonInBowl, detect_spoon_in_bowl
from skills.perception.types import BowlEstimate, SpoonEstimate

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("perception_bench",
                                               ROOT / "benchmarks" / "perception.py")
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4, 5])
def test_spoon_pose_within_1cm_5deg_with_distractors(seed):
    sc = bench.spoon_scene(seed)
    assert len(sc["truth"]["distractors"]) >= 2
    out = detect_spoon_in_bowl(sc["frame"])
    assert not isinstance(out, str), out
    spoon, bowl = out
    e = bench.score_spoon(out, sc["truth"])
    assert e["pos_mm"] < 10.0 and e["ori_deg"] < 5.0, e
    # the grasp approach is parallel to the table and normal to the spoon's axis (sec. 4.4)
    assert abs(spoon.approach[2]) < 0.02 and abs(spoon.approach @ spoon.axis) < 0.05
    assert abs(np.linalg.norm(spoon.closing) - 1) < 1e-6
    gt_bowl = sc["truth"]["bowl"]
    assert np.linalg.norm((bowl.centre - gt_bowl["centre"])[:2]) < 0.01
    assert abs(bowl.radius - gt_bowl["radius"]) < 0.012
    assert 0 < spoon.confidence <= 1 and len(spoon.to_log()["point"]) == 3


def test_distractors_outside_the_bowl_are_rejected():
    rejected = 0
    for seed in (1, 3, 5):  # three distractors each
        sc = bench.spoon_scene(seed)
        spoon, _ = detect_spoon_in_bowl(sc["frame"])
        rejected += spoon.rejected
        for rod in sc["truth"]["distractors"]:  # the estimate is not on a pen or a marker
            assert np.linalg.norm(spoon.point - rod["centre"]) > 0.05
    assert rejected >= 3  # rod-like candidates were seen and turned down


def test_no_spoon_reports_nothing_found():
    for seed in (100_000, 100_001):
        out = detect_spoon_in_bowl(bench.spoon_scene(seed, absent=True)["frame"])
        assert isinstance(out, str) and "spoon" in out, out


def test_skill_outputs_typed_values():
    sc = bench.spoon_scene(2)
    camera = SimpleNamespace(capture=lambda: sc["frame"])
    res = DetectSpoonInBowl(SkillContext(camera=camera)).start({})  # type: ignore[arg-type]
    assert res.status is Status.SUCCESS, res.reason
    assert isinstance(res.outputs["spoon"], SpoonEstimate)
    assert isinstance(res.outputs["bowl"], BowlEstimate)
    assert [p.type for p in DetectSpoonInBowl.outputs()] == ["SpoonEstimate", "BowlEstimate"]
