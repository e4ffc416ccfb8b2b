import pytest
from core_fakes import *  # noqa: F403  (pytest fixtures: backend, fixtures, registry, script)

from adl_exec.grammar import Call, GrammarError, Lit, Sym, parse_arg, parse_call


def test_atoms_and_calls():
    assert parse_call("In(handle, gripper)") == Call("In", (Sym("handle"), Sym("gripper")))
    c = parse_call("not Empty(gripper)")
    assert c.negated and c.name == "Empty" and c.args == (Sym("gripper"),)
    c = parse_call("turn(handle, gripper, pose2, pose3, traj2, 45)")
    assert c.args[-1] == Lit(45) and isinstance(c.args[-1].value, int)
    c = parse_call("f(-1.5, 'a b', \"c\", 2e3, x_1)")
    assert c.args == (Lit(-1.5), Lit("a b"), Lit("c"), Lit(2000.0), Sym("x_1"))
    assert parse_call("Empty") == Call("Empty", ())
    assert parse_call("Empty()") == Call("Empty", ())
    assert str(parse_call("not In(a,b)")) == "not In(a, b)"


def test_columns_of_args():
    c = parse_call("isMotionPossible(traj1, pose1, pose2)")
    assert c.cols == (17, 24, 31)


@pytest.mark.parametrize("text, col, words", [
    ("In(handle,", 10, "expected an argument"),
    ("In(a b)", 5, "expected ',' or ')'"),
    ("In(a, $)", 6, "unexpected character"),
    ("In(a) extra", 6, "after the call"),
    ("(a)", 0, "expected a name"),
    ("not", 3, "expected a name"),
    ("f('abc)", 2, "unterminated string"),
])
def test_bad_strings_give_columns(text, col, words):
    with pytest.raises(GrammarError) as info:
        parse_call(text)
    assert info.value.col == col
    assert words in info.value.message


def test_parse_arg():
    assert parse_arg("pose2") == Sym("pose2")
    assert parse_arg("0.1") == Lit(0.1)
    assert parse_arg("'x y'") == Lit("x y")
    with pytest.raises(GrammarError):
        parse_arg("a b")


def test_substitute():
    c = parse_call("At(gripper, p1)").substitute({"p1": Sym("home"), "gripper": Lit("g")})
    assert c.args == (Lit("g"), Sym("home"))
