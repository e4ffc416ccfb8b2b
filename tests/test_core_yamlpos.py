import pytest
from core_fakes import *  # noqa: F403  (pytest fixtures: backend, fixtures, registry, script)

from adl_exec.errors import SpecErrors
from adl_exec.yamlpos import parse_yaml

TEXT = """\
a: 1
tree:
  sequence:
    - action: grasp(h, g)
    - skill: "detect"
list: [In(a, b), Empty(g), 'q(x, y)']
"""


def test_positions_of_keys_and_values():
    doc = parse_yaml(TEXT, "t.yaml")
    assert doc.data["tree"]["sequence"][0]["action"] == "grasp(h, g)"
    assert doc.mark(("a",)).line == 1 and doc.mark(("a",)).col == 4
    assert doc.mark(("tree", "sequence", 0, "action"), key=True) == (
        doc.keys[("tree", "sequence", 0, "action")])
    m = doc.mark(("tree", "sequence", 0, "action"))
    assert (m.line, m.col) == (4, 15)
    m = doc.mark(("tree", "sequence", 1, "skill"))
    assert m.quoted and (m.line, m.col) == (5, 14)
    # an error at offset 2 inside a quoted scalar points after the quote
    assert doc.error(("tree", "sequence", 1, "skill"), "x", offset=2).col == 17
    # a missing path falls back to its nearest ancestor
    assert doc.mark(("tree", "nothing")).line == 3


def test_calls_in_flow_lists_are_rejoined():
    doc = parse_yaml(TEXT, "t.yaml")
    assert doc.data["list"] == ["In(a, b)", "Empty(g)", "q(x, y)"]
    assert (doc.mark(("list", 1)).line, doc.mark(("list", 1)).col) == (6, 18)


def test_syntax_error_is_positioned():
    with pytest.raises(SpecErrors) as info:
        parse_yaml("a:\n  b: 1\n c: 2\n", "bad.yaml")
    (err,) = info.value.errors
    assert (err.file, err.line, err.col) == ("bad.yaml", 3, 2)
    assert str(err).startswith("bad.yaml:3:2: error: invalid YAML")
