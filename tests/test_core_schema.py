"""Validation of tree, domain and world files: one positioned message per bad fixture."""

import subprocess
import sys

import pytest
from core_fakes import *  # noqa: F403  (pytest fixtures: backend, fixtures, registry, script)

from adl_exec.cli import main
from adl_exec.errors import SpecErrors
from adl_exec.schema import load_domain, load_subtree, load_task, load_world

BAD = {
    "misspelled_skill.yaml": (7, 14, "unknown skill 'detect_handel'",
                              "did you mean 'detect_handle'?"),
    "bad_indent.yaml": (6, 6, "invalid YAML", ""),
    "unknown_predicate.yaml": (8, 18, "unknown predicate 'Holds'", ""),
    "wrong_arity.yaml": (8, 15, "with 4 argument(s), expected 5 for grasp", ""),
    "unknown_key.yaml": (8, 9, "unknown key 'tiems' in retry", "did you mean 'times'?"),
    "type_mismatch.yaml": (9, 18, "symbol 'home' of type JointConfig, expected Trajectory", ""),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_tree_gives_one_positioned_error(name, fixtures, registry, capsys):
    line, col, words, hint = BAD[name]
    path = fixtures / "bad" / name
    with pytest.raises(SpecErrors) as info:
        load_task(path, registry)
    assert len(info.value.errors) == 1, str(info.value)
    (err,) = info.value.errors
    assert (err.file, err.line, err.col) == (str(path), line, col)
    text = str(err)
    assert text.startswith(f"{path}:{line}:{col}: error: ")
    assert words in text and hint in text
    assert main(["validate", str(path)], registry=registry) == 2
    out = capsys.readouterr()
    assert out.err.strip() == text and "Traceback" not in out.err + out.out


def test_good_files_validate(fixtures, registry, capsys):
    files = [fixtures / f for f in ("door_task.yaml", "include_task.yaml", "sub_grasp.yaml",
                                    "domain.yaml", "world.yaml")]
    assert main(["validate", *map(str, files)], registry=registry) == 0
    out = capsys.readouterr().out
    assert "(tree)" in out and "(subtree)" in out and "(domain)" in out and "(world)" in out


def test_task_spec_contents(fixtures, registry):
    spec = load_task(fixtures / "door_task.yaml", registry)
    assert spec.task == "test_door" and spec.triggers == ["open the door", "open door"]
    assert [str(c) for c in spec.init] == ["Empty(gripper)", "At(gripper, home)"]
    assert spec.root.kind == "sequence" and spec.root.name == "open door"
    assert [c.kind for c in spec.root.children] == ["retry", "action", "action"]
    assert spec.root.children[0].opts["times"] == 3
    assert spec.world is not None and spec.world.named_configs["home"][1] == -0.6


def test_include_renames_symbols(fixtures, registry):
    spec = load_task(fixtures / "include_task.yaml", registry)
    inc = spec.root.children[1]
    assert inc.kind == "include" and inc.name == "grasp_it(thing=handle, start=home)"
    action = inc.children[0].children[0]
    assert str(action.opts["call"]) == "grasp(handle, gripper, home, gpose, gtraj)"
    assert str(inc.children[0].children[1].opts["call"]) == "In(handle, gripper)"


def test_bad_domain_reports_all_errors(fixtures, registry):
    with pytest.raises(SpecErrors) as info:
        load_domain(fixtures / "bad" / "bad_domain.yaml", registry)
    lines = str(info.value).splitlines()
    assert len(lines) == 2
    assert ":7:27: error: found unknown predicate 'Emty'" in lines[0] and "'Empty'" in lines[0]
    assert ":8:23: error: found symbol 'grip'" in lines[1] and "'gripper'" in lines[1]


def test_bad_world_reports_all_errors(fixtures):
    with pytest.raises(SpecErrors) as info:
        load_world(fixtures / "bad" / "bad_world.yaml")
    text = str(info.value)
    assert ":5:1: error: found unknown top-level key 'camra'" in text
    assert "did you mean 'camera'?" in text
    assert "expected a non-negative number for range" in text
    assert "without 'camera'" not in text  # the misspelling is reported once, not twice


def test_real_door_world_validates():
    from pathlib import Path
    world = Path(__file__).parents[1] / "worlds" / "door.yaml"   # shipped: no skip if gone
    assert load_world(world).backend == "pybullet"


def test_tree_node_type_errors(tmp_path, fixtures, registry):
    bad = tmp_path / "t.yaml"
    bad.write_text(f"""task: t
domain: {fixtures / 'domain.yaml'}
world: {fixtures / 'world.yaml'}
tree:
  sequence:
    - retry: {{times: 0, child: {{skill: detect_handle}}}}
    - timeout: {{seconds: -1, child: {{wait: {{seconds: 1}}}}}}
    - parallel: {{policy: some, children: [{{wait: 1}}]}}
    - guard: {{condition: "In(handle,", child: {{wait: 1}}}}
    - sequenze: []
""")
    with pytest.raises(SpecErrors) as info:
        load_task(bad, registry)
    text = str(info.value)
    assert ":6:22: error: found 0, expected a positive integer for retry times" in text
    assert ":7:26: error: found -1, expected a positive number for timeout seconds" in text
    assert "expected policy 'all' or 'one'" in text
    # the column is inside the quoted string
    assert ":9:37: error: expected an argument, found end of text in an atom 'In(handle,'" in text
    assert "unknown node kind 'sequenze'" in text and "did you mean 'sequence'?" in text


def test_subtree_alone_and_include_param_errors(tmp_path, fixtures, registry):
    assert load_subtree(fixtures / "sub_grasp.yaml", registry).kind == "include"
    t = tmp_path / "t.yaml"
    (tmp_path / "sub.yaml").write_text((fixtures / "sub_grasp.yaml").read_text())
    t.write_text(f"""task: t
domain: {fixtures / 'domain.yaml'}
world: {fixtures / 'world.yaml'}
tree:
  include: {{file: sub.yaml, params: {{thang: handle}}}}
""")
    with pytest.raises(SpecErrors) as info:
        load_task(t, registry)
    text = str(info.value)
    assert "unknown parameter 'thang'" in text and "did you mean 'thing'?" in text


def test_cli_subprocess_no_traceback(fixtures):
    path = fixtures / "bad" / "bad_indent.yaml"
    proc = subprocess.run([sys.executable, "-m", "adl_exec.cli", "validate", str(path)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert f"{path}:6:6: error: invalid YAML" in proc.stderr
    assert "Traceback" not in proc.stderr
    proc = subprocess.run([sys.executable, "-m", "adl_exec.cli", "validate", "/nonexistent.yaml"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "cannot read file" in proc.stderr
    assert "Traceback" not in proc.stderr


def _param_tree(tmp_path, fixtures, params: str, times: str):
    path = tmp_path / "p.yaml"
    path.write_text(f"""task: t
domain: {fixtures / 'domain.yaml'}
world: {fixtures / 'world.yaml'}
params: {params}
tree:
  repeat: {{times: {times}, child: {{wait: 0}}}}
""")
    return path


def test_task_parameters_default_and_override(tmp_path, fixtures, registry):
    path = _param_tree(tmp_path, fixtures, "{bites: 3}", "$bites")
    assert load_task(path, registry).root.opts["times"] == 3
    assert load_task(path, registry, overrides={"bites": "2"}).root.opts["times"] == 2


def test_task_parameter_errors_say_where_and_what(tmp_path, fixtures, registry):
    path = _param_tree(tmp_path, fixtures, "{bites: 3}", "$bite")
    with pytest.raises(SpecErrors) as info:
        load_task(path, registry)
    assert ":6:19: error: found unknown task parameter '$bite', expected one of $bites " \
           "(did you mean 'bites'?)" in str(info.value)
    good = _param_tree(tmp_path, fixtures, "{bites: 3}", "$bites")
    for overrides, words in (({"bitez": "2"}, "no task parameter 'bitez'"),
                             ({"bites": "two"}, "expected a number for bites"),
                             ({"bites": "0"}, "expected a positive integer for repeat times")):
        with pytest.raises(SpecErrors) as info:
            load_task(good, registry, overrides=overrides)
        assert words in str(info.value), str(info.value)
    bad_default = _param_tree(tmp_path, fixtures, "{bites: many}", "$bites")
    with pytest.raises(SpecErrors) as info:
        load_task(bad_default, registry)
    assert "expected a number as the default of bites" in str(info.value)


# ------------------------------------------------------------------ world-model entries

ENTRY_DOMAIN = """domain: d
predicates:
  FoodOn: {params: [obj], sensor: isFoodOn}
actions:
  hold:
    params: [obj]
    run: [holdThing(obj)]
  look:
    params: [obj]
    verify: [FoodOn(obj)]
"""


def _entry_tree(tmp_path, *leaves: str, domain: str = "domain: d\npredicates: {}\nactions: {}\n"):
    """A task whose sequence has the given leaves (one YAML line each); skill leaves only need
    the empty domain, actions ENTRY_DOMAIN."""
    (tmp_path / "d.yaml").write_text(domain)
    path = tmp_path / "t.yaml"
    path.write_text("task: t\ndomain: d.yaml\ntree:\n  sequence:\n" +
                    "".join(f"    - {leaf}\n" for leaf in leaves))
    return path


def _entry_errors(path, *skills: str) -> list[str]:
    from core_fakes import make_entry_skills

    from adl_exec.registry import SkillRegistry
    try:
        load_task(path, SkillRegistry(make_entry_skills(*skills), discover=False))
    except SpecErrors as exc:
        return [str(e) for e in exc.errors]
    return []


def test_a_read_entry_nobody_writes_is_an_error_at_the_first_read(tmp_path):
    path = _entry_tree(tmp_path, "skill: peekHeld", "skill: isFoodOn", "skill: isFoodOn")
    assert _entry_errors(path, "isFoodOn", "peekHeld", "holdThing") == [
        f"{path}:6:7: error: skill 'isFoodOn' reads world-model entry 'held' "
        "(HeldObject) that no skill in this tree writes (written by holdThing, not called here)"]
    assert _entry_errors(path, "isFoodOn", "peekHeld") == [
        f"{path}:6:7: error: skill 'isFoodOn' reads world-model entry 'held' "
        "that no skill in this tree writes (no registered skill writes it)"]


def test_a_writer_anywhere_in_the_tree_satisfies_the_reader(tmp_path):
    leaf = _entry_tree(tmp_path, "skill: isFoodOn", "skill: holdThing")
    assert _entry_errors(leaf) == []
    action = _entry_tree(tmp_path, "action: look(spoon)", "action: hold(spoon)",
                         domain=ENTRY_DOMAIN)
    assert _entry_errors(action, "isFoodOn", "holdThing") == []
    optional = _entry_tree(tmp_path, "skill: peekHeld")        # reads_optional: may be unset
    assert _entry_errors(optional) == []


def test_a_verify_sensor_reading_is_positioned_at_the_action_call(tmp_path):
    path = _entry_tree(tmp_path, "wait: 0", "action: look(spoon)", domain=ENTRY_DOMAIN)
    (err,) = _entry_errors(path, "isFoodOn", "holdThing")
    assert err.startswith(f"{path}:6:15: error: skill 'isFoodOn' reads world-model entry "
                          "'held' (HeldObject) that no skill in this tree writes")
    assert err.endswith("(written by holdThing, not called here; in verify FoodOn(obj) of "
                        "action look)")


def test_two_writers_of_one_entry_disagree_on_its_type(tmp_path):
    path = _entry_tree(tmp_path, "action: hold(spoon)", "skill: holdAsPose", domain=ENTRY_DOMAIN)
    assert _entry_errors(path, "holdThing", "holdAsPose", "isFoodOn") == [
        f"{path}:6:7: error: found skill 'holdAsPose' writes world-model entry 'held' as Pose, "
        f"expected HeldObject, as skill 'holdThing' writes it ({path}:5:15)"]


def test_an_entry_of_an_unregistered_type_is_an_error(tmp_path, capsys):
    from core_fakes import make_entry_skills

    from adl_exec.registry import SkillRegistry
    path = _entry_tree(tmp_path, "skill: writeOdd")
    registry = SkillRegistry(make_entry_skills("writeOdd"), discover=False)
    assert main(["validate", str(path)], registry=registry) == 2
    assert capsys.readouterr().err.strip() == (
        f"{path}:5:7: error: found skill 'writeOdd' writes world-model entry 'odd' of the "
        "unregistered value type 'Oddity', expected a value type of the core or of a plug-in "
        "(entry-point group adl_exec.value_types)")


def test_shipped_trees_declare_every_entry_they_read():
    """The real skills' reads/writes in the shipped trees: nothing read that is never written."""
    from pathlib import Path

    from adl_exec.registry import SkillRegistry
    from adl_exec.schema import skill_calls
    root = Path(__file__).parents[1] / "trees"
    registry = SkillRegistry()
    for name in ("open_door.yaml", "self_feeding.yaml"):
        spec = load_task(root / name, registry)
        calls = skill_calls(spec.root, spec.domain, registry)
        reads = {r for c in calls for r in c.cls.reads}
        writes = {e.name for c in calls for e in c.cls.writes}
        assert reads and reads <= writes, (name, reads - writes)
