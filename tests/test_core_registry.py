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
    reg = SkillRegistry()
    if "detect_handle" not in reg:
        pytest.skip("skills/ not importable here: " + "; ".join(map(str, reg.problems)))
    for name in ("detect_handle", "isMotionPossible", "execute", "graspHeld"):
        assert name in reg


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
