"""Per-skill parameter dataclasses overridden from ``ctx.params`` (adl_exec/skillparams.py)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import pytest

from adl_exec.skillparams import BadSkillParam, UnknownSkillParam, params_for


@dataclass(frozen=True)
class Inner:
    margin_m: float = 0.006


@dataclass(frozen=True)
class Params:
    depth_m: float = 0.005
    steps: int = 8
    yaws_deg: tuple[float, ...] = (0.0, 28.0)
    located: bool = False
    inner: Inner = field(default_factory=Inner)


def ctx(**table):
    return SimpleNamespace(params=table)


def test_defaults_without_overrides():
    assert params_for(Params, ctx(), "scoop") == Params()
    assert params_for(Params, SimpleNamespace(), "scoop") == Params()   # no params at all
    assert params_for(Params, ctx(other={"x": 1}), "scoop") == Params()


def test_overrides_apply_per_skill_and_keep_kinds():
    p = params_for(Params, ctx(scoop={"depth_m": 1, "steps": 4, "yaws_deg": [5, -5],
                                      "inner": {"margin_m": 0.01}}), "scoop")
    assert p.depth_m == 1.0 and isinstance(p.depth_m, float)
    assert p.steps == 4 and p.yaws_deg == (5.0, -5.0) and p.inner.margin_m == 0.01
    assert p.located is False


def test_unknown_field_names_skill_field_and_the_near_one():
    with pytest.raises(UnknownSkillParam) as err:
        params_for(Params, ctx(scoop={"depht_m": 0.01}), "scoop")
    msg = str(err.value)
    assert "skill_params.scoop.depht_m" in msg and "'depth_m'" in msg, msg
    assert err.value.skill == "scoop" and err.value.field == "depht_m"
    with pytest.raises(UnknownSkillParam, match=r"skill_params\.scoop\.inner\.wall"):
        params_for(Params, ctx(scoop={"inner": {"wall": 1.0}}), "scoop")


@pytest.mark.parametrize("override", [{"depth_m": "deep"}, {"steps": 2.5}, {"steps": True},
                                      {"yaws_deg": 3.0}, {"yaws_deg": ["a"]},
                                      {"located": 1}, {"inner": 0.3}])
def test_wrong_kinds_are_refused(override):
    with pytest.raises(BadSkillParam, match="skill_params.scoop"):
        params_for(Params, ctx(scoop=override), "scoop")


def test_feeding_skills_parameters_are_overridable():
    """Every feeding and food-perception skill builds its parameters from ctx.params."""
    from skills.feeding.feed import FeedParams
    from skills.feeding.grasp import SPOON_GRASP_KEY, SpoonGraspParams
    from skills.feeding.held import RefineParams
    from skills.feeding.scene import SceneParams
    from skills.feeding.scoop import ScoopParams
    from skills.feeding.traceback import TraceBackParams
    from skills.perception.food import FoodCheckParams

    table = {"isFeedPossible": {"standoff_m": 0.05, "servo": {"speed_frac": 0.05}},
             SPOON_GRASP_KEY: {"pre_grasp_m": 0.12},
             "refineHeldSpoon": {"min_seen": 0.6},
             "updateFeedingScene": {"bowl": {"floor_fraction": 0.5}},
             "isScoopPossible": {"pitch_deg": 20.0},
             "isTraceBackPossible": {"retreat_m": 0.08},
             "isFoodOnSpoon": {"min_points": 20}}
    c = ctx(**table)
    assert params_for(FeedParams, c, "isFeedPossible").servo.speed_frac == 0.05
    assert params_for(SpoonGraspParams, c, SPOON_GRASP_KEY).pre_grasp_m == 0.12
    assert params_for(RefineParams, c, "refineHeldSpoon").min_seen == 0.6
    assert params_for(SceneParams, c, "updateFeedingScene").bowl.floor_fraction == 0.5
    assert params_for(ScoopParams, c, "isScoopPossible").pitch_deg == 20.0
    assert params_for(TraceBackParams, c, "isTraceBackPossible").retreat_m == 0.08
    assert params_for(FoodCheckParams, c, "isFoodOnSpoon").min_points == 20


def test_a_whole_table_is_checked_from_the_skills_declared_tuning():
    """check_params_table: the registry's skill classes declare their parameter dataclass
    (``tuning``); a table naming a skill without one, or a wrong field, is refused up front."""
    from adl_exec.registry import SkillRegistry
    from adl_exec.skillparams import check_params_table, tuning_of
    from skills.feeding.grasp import TUNING

    registry = SkillRegistry()
    classes = {name: t for name in registry.names()
               if (t := tuning_of(registry.get(name))) is not None}
    classes.update(TUNING)
    assert {"isScoopPossible", "isFeedPossible", "isTraceBackPossible", "refineHeldSpoon",
            "updateFeedingScene", "isFoodOnSpoon", "isGraspPossible.spoon"} <= set(classes)
    check_params_table({"isScoopPossible": {"pitch_deg": 20}, "isFoodOnSpoon": {}}, classes)
    with pytest.raises(UnknownSkillParam, match="did you mean 'isScoopPossible'"):
        check_params_table({"isScoopPosible": {"pitch_deg": 20}}, classes)
    with pytest.raises(UnknownSkillParam, match="skill_params.isFeedPossible.standof_m"):
        check_params_table({"isFeedPossible": {"standof_m": 0.04}}, classes)


def test_a_worlds_skill_params_are_checked_at_load_and_reach_the_skill(tmp_path):
    """Validation names the line of a misspelt skill or parameter; good overrides reach the
    skill through its context (adl_exec/schema/tuning.py, adl_exec/rundevices.py)."""
    from core_fakes import FakeBackend

    from adl_exec.errors import SpecErrors
    from adl_exec.registry import SkillRegistry
    from adl_exec.rundevices import skill_context
    from adl_exec.schema import load_task
    from adl_exec.skill import NullEvents
    from adl_exec.skillparams import params_for
    from skills.perception.handle import HandleDetectParams

    root = Path(__file__).resolve().parents[1]
    door = (root / "worlds" / "door.yaml").read_text().rstrip()
    registry = SkillRegistry()
    bad = tmp_path / "bad.yaml"
    bad.write_text(door + "\nskill_params:\n  detect_handle: {voxel: 0.02, roi_ahaed: [0.3, 1]}"
                   "\n  isGraspPossible.spoon: {}\n  detect_handel: {}\n")
    n = door.count("\n") + 1
    with pytest.raises(SpecErrors) as err:
        load_task(root / "trees" / "open_door.yaml", registry, bad)
    text = str(err.value)
    assert f"bad.yaml:{n + 2}:" in text and "did you mean 'roi_ahead'" in text
    assert f"bad.yaml:{n + 4}:" in text and "did you mean 'detect_handle'" in text
    assert f"bad.yaml:{n + 3}:" not in text           # a strategy's set is a known key
    good = tmp_path / "good.yaml"
    good.write_text(door + "\nskill_params:\n  detect_handle: {voxel: 0.02}\n")
    spec = load_task(root / "trees" / "open_door.yaml", registry, good)
    ctx = skill_context(FakeBackend(), spec.world.data, 0, NullEvents())
    assert params_for(HandleDetectParams, ctx, "detect_handle").voxel == 0.02
    assert params_for(HandleDetectParams, ctx, "detect_handle").min_height == 0.3


def test_validate_checks_a_world_files_skill_params(tmp_path, capsys):
    """`adl-exec validate WORLD` checks skill_params as a run does: a misspelt field is exit 2
    with file:line:col and the fields the skill's tuning has; the shipped world passes."""
    from adl_exec import cli

    src = Path(__file__).resolve().parents[1] / "worlds" / "cabinet.yaml"
    assert cli.main(["validate", str(src)]) == 0
    bad = tmp_path / "cabinet.yaml"
    bad.write_text(src.read_text().replace("lookahead_revolute_deg", "lookahead_revolute_dg"))
    assert cli.main(["validate", str(bad), "--allow", str(tmp_path)]) == 2
    out = capsys.readouterr()
    text = out.out + out.err
    line = next(i for i, t in enumerate(bad.read_text().splitlines(), 1)
                if "lookahead_revolute_dg" in t)
    assert f"{bad}:{line}:" in text and "lookahead_revolute_deg" in text, text
