"""Primitive plans (``adl-exec run --plan``): the strict grammar, the vocabulary, the whole-plan
symbolic check (refusals with positions, exit 2) and the generated tree, which validates."""

import json
from pathlib import Path

import pytest
import yaml

from adl_exec import cli
from adl_exec.errors import SpecErrors
from adl_exec.primitives.check import check_plan
from adl_exec.primitives.commands import primitive_plan_tree
from adl_exec.primitives.plan_text import parse_plan
from adl_exec.primitives.vocabulary import load_vocabulary
from adl_exec.registry import SkillRegistry
from adl_exec.schema import load_task

ROOT = Path(__file__).resolve().parents[1]
FIG7 = "['Open_drawer()', 'grasp(mug)', 'move_to(shelf)', 'release()']"


def _error(fn, *args) -> str:
    with pytest.raises(SpecErrors) as err:
        fn(*args)
    assert len(err.value.errors) == 1
    return str(err.value.errors[0])


def test_the_grammar_keeps_positions():
    steps = parse_plan('[\n  "grasp(mug)",\n  "move_to(shelf)" ,\n  "release()",\n]', "p.json")
    assert [str(s) for s in steps] == ["grasp(mug)", "move_to(shelf)", "release()"]
    assert [(s.line, s.col) for s in steps] == [(2, 4), (3, 4), (4, 4)]
    assert [s.index for s in steps] == [1, 2, 3]


@pytest.mark.parametrize("text,where,what", [
    ("[grasp(mug)]", "--plan:1:2:", "a quoted call or ']'"),
    ("['grasp(mug)' 'release()']", "--plan:1:15:", "',' or ']'"),
    ("['grasp(mug', 'release()']", "--plan:1:12:", "a call such as grasp(mug)"),
    ("__import__('os').system('ls')", "--plan:1:1:", "a list of quoted calls"),
    ("['not grasp(mug)']", "--plan:1:3:", "a primitive call"),
    ("['grasp(mug)'] x", "--plan:1:16:", "nothing after ']'"),
    ("[]", "--plan:1:1:", "at least one primitive call"),
    ("['grasp(mug)", "--plan:1:2:", "a closing '"),
])
def test_bad_plan_text_is_a_positioned_error(text, where, what):
    msg = _error(parse_plan, text)
    assert msg.startswith(where) and what in msg, msg


@pytest.fixture(scope="module")
def vocab():
    return load_vocabulary()


@pytest.mark.parametrize("text,col,what", [
    ("['release()']", 3, "nothing is in the hand"),
    ("['grasp(mug)', 'release()']", 17, "nothing says where the object goes"),
    ("['grasp(mug)', 'grasp(bowl)']", 17, "Empty(gripper) does not hold"),
    ("['move_to(shelf)']", 3, "nothing is in the hand"),
    ("['grasp(mug)', 'move_to(shelf)', 'relase()']", 35, "did you mean 'release'"),
    ("['grasp(cup)']", 3, "an object the vocabulary names: bottle, bowl, mug"),
    ("['grasp(mug, shelf)']", 3, "expected grasp(obj)"),
    ("['grasp(mug)', 'move_to(mug)']", 17, "a surface the vocabulary names"),
    ("['grasp(mug)', 'Open_drawer()']", 17, "Empty(gripper) does not hold"),
])
def test_a_plan_that_cannot_hold_is_refused_before_anything_moves(vocab, text, col, what):
    msg = _error(check_plan, parse_plan(text), vocab)
    assert msg.startswith(f"--plan:1:{col}:") and what in msg, msg


def test_a_good_plan_resolves_names_and_registers(vocab):
    checked = check_plan(parse_plan(FIG7), vocab)
    assert [c.primitive.name for c in checked] == ["Open_drawer", "grasp", "move_to", "release"]
    assert checked[1].names["obj"] == "mug" and checked[1].next_target == "shelf"
    assert checked[3].names["held"] == "mug" and checked[3].names["target"] == "shelf"


def test_the_generated_tree_validates_and_keeps_the_safety_scope(vocab):
    tree = primitive_plan_tree(FIG7, None)
    data = yaml.safe_load(tree.read_text())
    scope = data["tree"]["cleanup"]
    names = [c["include"]["name"] for c in scope["child"]["sequence"]["children"]]
    assert names == ["1 Open_drawer()", "2 grasp(mug)", "4 release()"]   # move_to binds only
    pick = scope["child"]["sequence"]["children"][1]["include"]["params"]
    assert pick == {"obj": "mug", "select": "'nearest'", "surface": "shelf",
                    "where": "'highest'"}
    assert [s.get("skill") for s in scope["finally"]["sequence"]["children"]] == [
        "openGripper", "forgetHeld", "clearAllowedContacts"]
    spec = load_task(tree, SkillRegistry())       # the whole tree checks, ports and all
    assert spec.task == "primitive_plan"
    assert str(vocab.world).endswith("worlds/kitchen.yaml")


def test_a_grasp_with_nowhere_to_go_is_refused(vocab):
    msg = _error(primitive_plan_tree, "['grasp(mug)']", None)
    assert msg.startswith("--plan:1:3:") and "a later move_to(surface)" in msg


def test_the_command_line_exits_2_with_the_position(tmp_path, capsys):
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(["grasp(mug)", "move_to(shelf)", "release()", "release()"]))
    code = cli.main(["run", "--plan", str(plan), "--allow", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert f"{plan}:1:" in err and "step 4 release() cannot run" in err
    assert "Traceback" not in err
    code = cli.main(["run", "open the door", "--plan", "['release()']"])
    assert code == 2


@pytest.mark.slow
def test_the_plan_puts_the_mug_on_the_shelf(tmp_path):
    """End to end in pybullet (about 30 s): the primitive plan, shelf world seed 1."""
    from adl_exec.runner import run_task
    tree = primitive_plan_tree("['grasp(mug)', 'move_to(shelf)', 'release()']",
                               str(ROOT / "worlds/shelf.yaml"))
    s = run_task(tree, seed=1, out_dir=tmp_path / "run", registry=SkillRegistry())
    assert s["success"], s["reason"]
    m = s["measures"]
    assert m["released"] and m["target_error_m"] <= 0.03 and m["tilt_deg"] <= 10


@pytest.mark.slow
def test_fig7_opens_the_drawer_from_memory_and_shelves_the_mug(tmp_path):
    """The seed's Fig. 7 plan in the kitchen world (about 40 s): Open_drawer() through the
    shipped affordance memory, then the mug onto the shelf."""
    from adl_exec.runner import run_task
    tree = primitive_plan_tree(FIG7, None)
    s = run_task(tree, seed=2, out_dir=tmp_path / "run", registry=SkillRegistry())
    assert s["success"], s["reason"]
    m = s["measures"]
    opened = m["travel_fraction"]
    assert opened["top_drawer"] >= 0.75 and opened["bottom_drawer"] < 0.05
    assert m["released"] and m["target_error_m"] <= 0.03 and m["tilt_deg"] <= 10
    log = (tmp_path / "run" / "events.jsonl").read_text()
    assert '"skill": "retrieveAffordance"' in log and '"status": "success"' in log


def test_validate_knows_a_primitive_vocabulary(tmp_path, capsys):
    """`adl-exec validate` checks the shipped vocabulary as one (not as a domain missing its
    actions), and a bad key in a copy is exit 2 with file:line:col and what was expected."""
    assert cli.main(["validate", str(ROOT / "domains" / "primitives.yaml")]) == 0
    assert "(primitives)" in capsys.readouterr().out
    text = (ROOT / "domains" / "primitives.yaml").read_text()
    bad = tmp_path / "primitives.yaml"
    bad.write_text(text.replace("robot_init:", "robot_inits:"))
    (tmp_path / "adl.yaml").write_text((ROOT / "domains" / "adl.yaml").read_text())
    assert cli.main(["validate", str(bad)]) == 2
    err = capsys.readouterr()
    assert f"{bad}:12:1" in err.out + err.err and "robot_inits" in err.out + err.err, err
