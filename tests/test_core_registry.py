"""Skill discovery through real entry points (a throwaway installed distribution)."""

import importlib
import sys

import pytest
from core_fakes import *  # noqa: F403  (pytest fixtures: backend, fixtures, registry, script)

from adl_exec.registry import SkillRegistry, load_backend_factory, signature


@pytest.fixture
def third_party(tmp_path, monkeypatch):
    """Install a fake third-party plug-in (module + dist-info) on sys.path."""
    (tmp_path / "acme_skills.py").write_text(
        "from adl_exec.skill import Param, Skill, SkillResult\n"
        "class Wave(Skill):\n"
        "    name = 'wave'\n"
        "    description = 'Wave at the user.'\n"
        "    params = (Param('times', 'int'), Param('done', 'bool', 'out'))\n"
        "    def start(self, inputs):\n"
        "        return SkillResult.success(done=True)\n"
        "class Misnamed(Wave):\n"
        "    name = 'other'\n")
    info = tmp_path / "acme_skills-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: acme-skills\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(
        "[adl_exec.skills]\nwave = acme_skills:Wave\nmisnamed = acme_skills:Misnamed\n"
        "broken = acme_missing_module:Thing\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    yield
    sys.modules.pop("acme_skills", None)


def test_third_party_skill_is_discovered(third_party):
    reg = SkillRegistry()
    assert "wave" in reg and reg.get("wave").description == "Wave at the user."
    assert signature(reg.get("wave")) == "wave(in times: int, out done: bool) — Wave at the user."
    problems = {p.name: p.problem for p in reg.problems}
    assert "misnamed" not in reg and "differs from the class's name" in problems["misnamed"]
    assert "failed to import" in problems["broken"]


def test_real_group_has_door_skills():
    """Every built-in plug-in imports (no skip when they break: that is the failure)."""
    reg = SkillRegistry()
    assert reg.problems == [], "\n".join(map(str, reg.problems))
    for name in ("detect_handle", "isMotionPossible", "execute", "graspHeld", "isFoodOnSpoon"):
        assert name in reg, name


def test_extra_classes_and_bad_class(registry):
    from adl_exec.skill import Param, Skill
    assert "execute" in registry and registry.names()[0] == "closeGripper"

    class Bad(Skill):
        name = "bad"
        params = (Param("x", "NoSuchType"),)

    with pytest.raises(ValueError, match="unknown type"):
        SkillRegistry([Bad], discover=False)


def test_unknown_backend():
    with pytest.raises(LookupError, match="no backend named 'nope'"):
        load_backend_factory("nope")


# ------------------------------------------------------------------ value types of plug-ins


@pytest.fixture
def acme_types(tmp_path, monkeypatch):
    """A third-party distribution bringing value types (a mapping, a callable, a broken one, a
    clash with a core type) and a skill using one; the process-wide registry is swapped for a
    fresh one that discovers them."""
    from adl_exec import values
    (tmp_path / "acme_types.py").write_text(
        "from adl_exec.skill import Param, Skill, SkillResult\n"
        "TYPES = {'DrawerEstimate': 'a perceived drawer'}\n"
        "def more():\n"
        "    return {'CupPose': 'a perceived cup'}\n"
        "CLASH = {'Pose': 'something else'}\n"
        "class OpenDrawer(Skill):\n"
        "    name = 'openDrawer'\n"
        "    params = (Param('drawer', 'DrawerEstimate'),)\n"
        "class Pour(Skill):\n"
        "    name = 'pour'\n"
        "    params = (Param('cup', 'CupPose|KettlePose'),)\n")
    info = tmp_path / "acme_types-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: acme-types\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(
        "[adl_exec.value_types]\ndrawers = acme_types:TYPES\ncups = acme_types:more\n"
        "clash = acme_types:CLASH\nbroken = acme_types_missing:TYPES\n"
        "[adl_exec.skills]\nopenDrawer = acme_types:OpenDrawer\npour = acme_types:Pour\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    monkeypatch.setattr(values, "VALUE_TYPES", values.ValueTypes())
    yield values.VALUE_TYPES
    sys.modules.pop("acme_types", None)


def test_plugin_value_types_are_discovered(acme_types):
    from adl_exec.values import known_type
    assert acme_types["DrawerEstimate"] == "a perceived drawer"
    assert acme_types.source("CupPose") == "acme_types:more"       # a callable's mapping
    assert acme_types["Pose"].startswith("an end-effector")         # the core's stays
    problems = {p.name: p.problem for p in acme_types.problems}
    assert "already registered by adl_exec" in problems["clash"]
    assert "failed to load: ModuleNotFoundError" in problems["broken"]
    assert known_type("DrawerEstimate|Pose") and not known_type("DrawerEstimate|Kettle")
    reg = SkillRegistry()
    assert "openDrawer" in reg                  # its parameter type came from a plug-in
    bad = reg.problem("pour")
    assert bad is not None and bad.unknown_type == "KettlePose"
    assert "parameter 'cup' has unknown type 'KettlePose'" in bad.problem


def test_built_in_skill_types_come_from_the_skills_entry_point():
    from adl_exec.values import VALUE_TYPES, ValueTypes
    core_only = ValueTypes(discover=False)
    assert "Pose" in core_only and "HandleEstimate" not in core_only
    for name in ("HandleEstimate", "Trajectory", "Grasp", "HeldObject"):
        assert VALUE_TYPES.source(name) == "skills.value_types:VALUE_TYPES", name
    assert VALUE_TYPES.problems == []


def test_register_refuses_clashes_and_bad_names():
    from adl_exec.values import ValueTypes
    types = ValueTypes(discover=False)
    types.register("Spoon", "a spoon")
    types.register("Spoon", "a spoon")            # the same again is harmless
    with pytest.raises(ValueError, match="already registered by programmatic"):
        types.register("Spoon", "a ladle")
    with pytest.raises(ValueError, match="not an identifier"):
        types.register("A|B", "a union is not a type")


def test_tree_calling_a_skill_of_an_unregistered_type_is_a_positioned_error(
        acme_types, tmp_path, capsys):
    from adl_exec.cli import main
    (tmp_path / "d.yaml").write_text("domain: d\npredicates: {}\nactions: {}\n")
    tree = tmp_path / "t.yaml"
    tree.write_text("task: t\ndomain: d.yaml\ntree:\n  sequence:\n"
                    "    - skill: openDrawer\n      in: {drawer: d1}\n"
                    "    - skill: pour\n      in: {cup: c1}\n")
    assert main(["validate", str(tree)], registry=SkillRegistry()) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"{tree}:7:14: error: found skill 'pour' whose parameter 'cup' has the "
                   "unregistered value type 'KettlePose', expected a value type of the core "
                   "or of a plug-in (entry-point group adl_exec.value_types) (did you mean "
                   "'ObjectPose'?)"]
