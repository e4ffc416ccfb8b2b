"""Malformed, hostile and oversized spec files end as positioned errors (exit 2), never as a
traceback or a hang, and files load only from the allowed folders (issue 13, items 2 and 3)."""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path

import pytest
from core_fakes import *  # noqa: F403  (pytest fixtures: backend, fixtures, registry, script)

from adl_exec import confine
from adl_exec.cli import main
from adl_exec.confine import AllowedRoots, active_roots, current_roots, default_roots
from adl_exec.errors import SpecErrors
from adl_exec.faultspec import load_faults, parse_fault_arg
from adl_exec.schema import MAX_INCLUDE_DEPTH, MAX_INCLUDES, load_subtree, load_task
from adl_exec.yamlpos import MAX_DEPTH, MAX_NODES, load_yaml, parse_yaml

ROOT = Path(__file__).resolve().parent.parent
SECRET = "s3cret-line-that-must-never-be-echoed"


def _only_error(text: str) -> str:
    with pytest.raises(SpecErrors) as info:
        parse_yaml(text, "f.yaml")
    (err,) = info.value.errors
    return str(err)


@pytest.mark.parametrize("text, where, words", [
    ("a: 1\nb: x\x01y\n", "f.yaml:2:5:", "control character U+0001"),
    ("a: 1\n# \x7f in a comment\n", "f.yaml:2:3:", "control character U+007F"),
    ("a: !!timestamp soon\n", "f.yaml:1:4:", "not a valid timestamp"),
    ("a: 2001-13-45\n", "f.yaml:1:4:", "month must be in 1..12"),
    ("a: " + "1" * 5000 + "\n", "f.yaml:1:4:", "not a valid int"),
    ("a: 100000000000000000000000\n", "f.yaml:1:4:", "an integer of 24 digits"),
    ("a: [1, .nan]\n", "f.yaml:1:8:", "non-finite number nan"),
    ("a:\n  b: -.inf\n", "f.yaml:2:6:", "non-finite number -inf"),
    ("a: 1.0e+999\n", "f.yaml:1:4:", "non-finite number inf"),
    ("? !!set {a}\n: 1\n", "f.yaml:1:3:", "a mapping as a mapping key"),
    ("? [a, b]\n: 1\n", "f.yaml:1:3:", "a list as a mapping key"),
    ("a: 1\nb: 2\na: 3\n", "f.yaml:3:1:", "duplicate key 'a' (first at line 1)"),
    ("a: &x [1, *x]\n", "f.yaml:1:4:", "an alias inside its own anchor"),
    ("a: !!bool maybe\n", "f.yaml:1:4:", "not a valid bool"),
    ("a: !!python/object:os.system ls\n", "f.yaml:1:4:", "could not determine a constructor"),
])
def test_bad_values_are_positioned(text, where, words):
    msg = _only_error(text)
    assert msg.startswith(where + " error: "), msg
    assert words in msg


@pytest.mark.parametrize("n", [MAX_DEPTH + 1, 3000, 50_000])
def test_deep_nesting_is_bounded_not_a_recursion_error(n):
    for text in ("a: " + "[" * n + "]" * n, "a: " + "{b: " * n + "1" + "}" * n):
        assert f"nesting deeper than {MAX_DEPTH} levels" in _only_error(text)
    ok = parse_yaml("a: " + "[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1), "f.yaml")
    assert isinstance(ok.data["a"], list)


def test_alias_bomb_stops_at_the_node_bound_and_small_aliases_still_work():
    rows = ["l0: &l0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    rows += [f"l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * 9)}]" for k in range(1, 9)]
    msg = _only_error("bomb:\n" + "\n".join("  " + r for r in rows) + "\n")
    assert f"more than {MAX_NODES} values (aliases expanded)" in msg
    doc = parse_yaml("base: &b {x: 1, y: [2, 3]}\nuse: *b\nmore: [*b, *b]\n", "f.yaml")
    assert doc.data["use"] == doc.data["more"][1] == {"x": 1, "y": [2, 3]}
    assert doc.mark(("use", "y", 1)).line == 1   # positions inside an alias point at its anchor


def test_bytes_that_are_not_utf8_are_positioned(tmp_path):
    p = tmp_path / "w.yaml"
    p.write_bytes(b"world: w\nname: caf\xe9\n")
    with pytest.raises(SpecErrors) as info:
        load_yaml(p)
    assert str(info.value) == f"{p}:2:10: error: found a byte that is not UTF-8 (0xe9), " \
                              "expected UTF-8 text"


def test_size_fifo_and_devices_are_refused_without_reading(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_text("a: 1\n" + "#" * confine.MAX_FILE_BYTES)
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    for path, words in ((big, "expected at most"), (fifo, "not a regular file"),
                        (Path("/dev/zero"), "not a regular file"), (tmp_path, "not a regular")):
        with pytest.raises(confine.UnreadableFile) as info:
            load_yaml(path, AllowedRoots([tmp_path, "/dev"]))
        assert str(info.value).startswith(f"{path}:1:1: error: ") and words in str(info.value)


def _write(folder: Path, name: str, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_text(text)
    return folder / name


def test_includes_outside_the_roots_a_fifo_or_a_nul_are_refused_at_the_include(tmp_path,
                                                                                 registry):
    outside = _write(tmp_path / "outside", "secret.yaml", f"subtree: s\ntree: {{wait: 0}}\n"
                                                          f"# {SECRET}\n")
    here = tmp_path / "here"
    os.makedirs(here)
    os.mkfifo(here / "fifo.yaml")
    roots = AllowedRoots([here])
    for ref, words in ((str(outside), "outside the allowed folders"),
                       ("../outside/secret.yaml", "outside the allowed folders"),
                       ("fifo.yaml", "not a regular file"),
                       ('"a\\0b.yaml"', "a file path with a NUL character"),
                       ("/dev/zero", "outside the allowed folders")):
        sub = _write(here, "s.yaml", f"subtree: s\ntree:\n  sequence:\n    - wait: 0\n"
                                     f"    - include: {{file: {ref}}}\n")
        with pytest.raises(SpecErrors) as info:
            load_subtree(sub, registry, roots)
        msg = str(info.value)
        assert msg.startswith(f"{sub}:5:") and words in msg, msg
        assert SECRET not in msg


def test_a_tree_cannot_name_files_outside_the_roots_and_errors_do_not_quote_them(tmp_path,
                                                                                  registry):
    secret = _write(tmp_path / "etc", "passwd", f"root:x:0:0:{SECRET}\n")
    tree = _write(tmp_path / "trees", "t.yaml", f"task: t\ndomain: {secret}\nworld: {secret}\n"
                                                "tree: {wait: 0}\n")
    with pytest.raises(SpecErrors) as info:
        load_task(tree, registry)
    msg = str(info.value)
    assert f"{tree}:2:9: error: found domain file '{secret}' outside the allowed folders" in msg
    assert f"{tree}:3:8: error: found world file" in msg and SECRET not in msg


def test_include_fan_out_and_nesting_are_bounded(tmp_path, registry):
    fan = tmp_path / "fan"
    for k in range(18):
        body = (f"  sequence:\n    - include: {{file: f{k + 1}.yaml}}\n"
                f"    - include: {{file: f{k + 1}.yaml}}\n" if k < 17 else "  wait: 0\n")
        _write(fan, f"f{k}.yaml", f"subtree: f{k}\ntree:\n{body}")
    with pytest.raises(SpecErrors) as info:
        load_subtree(fan / "f0.yaml", registry)
    assert f"includes nested more than {MAX_INCLUDE_DEPTH} deep" in str(info.value)
    _write(tmp_path / "wide", "leaf.yaml", "subtree: leaf\ntree: {wait: 0}\n")
    wide = _write(tmp_path / "wide", "w.yaml", "subtree: w\ntree:\n  sequence:\n" + (
        "    - include: {file: leaf.yaml}\n" * (MAX_INCLUDES + 5)))
    with pytest.raises(SpecErrors) as info:
        load_subtree(wide, registry)
    assert f"more than {MAX_INCLUDES} includes in one task" in str(info.value)


def _validate(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["validate", *argv])
    return rc, out.getvalue(), err.getvalue()


def test_validate_reports_every_file_and_exits_2(tmp_path):
    bad1 = _write(tmp_path, "b1.yaml", "world: w\nbackend: x\x02\n")
    bad2 = _write(tmp_path, "b2.yaml", "a: &x [*x]\n")
    rc, out, err = _validate(str(bad1), str(ROOT / "worlds" / "door.yaml"), str(bad2))
    assert rc == 2
    assert f"ok: {ROOT / 'worlds' / 'door.yaml'} (world)" in out
    lines = err.splitlines()
    assert len(lines) == 2 and lines[0].startswith(f"{bad1}:2:11: error: ")
    assert lines[1].startswith(f"{bad2}:1:4: error: ")   # at the anchor the alias re-enters


def test_validate_allow_names_further_folders(tmp_path):
    dom = _write(tmp_path / "elsewhere", "d.yaml", (ROOT / "domains" / "adl.yaml").read_text())
    tree_text = (ROOT / "trees" / "open_door.yaml").read_text()
    tree_text = tree_text.replace("domain: ../domains/adl.yaml", f"domain: {dom}")
    tree_text = tree_text.replace("world: ../worlds/door.yaml",
                                  f"world: {ROOT / 'worlds' / 'door.yaml'}")
    tree_text = tree_text.replace("subtrees/", f"{ROOT / 'trees' / 'subtrees'}/")
    tree = _write(tmp_path / "mine", "t.yaml", tree_text)
    rc, _, err = _validate(str(tree))
    assert rc == 2 and "outside the allowed folders" in err and "--allow DIR" in err
    rc, out, err = _validate("--allow", str(tmp_path / "elsewhere"), str(tree))
    assert rc == 0 and out.strip() == f"ok: {tree} (tree)", err


def test_shipped_files_validate():
    files = [*sorted(ROOT.glob("trees/*.yaml")), *sorted(ROOT.glob("trees/subtrees/*.yaml")),
             ROOT / "domains/adl.yaml", *sorted(ROOT.glob("worlds/*.yaml")),
             ROOT / "faults/standard.yaml"]
    rc, out, err = _validate(*map(str, files))
    assert rc == 0, err
    assert out.count("ok: ") == len(files)


def test_fault_numbers_are_bounded(tmp_path):
    f = _write(tmp_path, "f.yaml", "faults:\n  - fault: planning.failure\n    times: 1000000000\n"
                                   "  - fault: execution.stall\n    joint: -2\n"
                                   "  - fault: perception.noise\n    weight: 0.0\n"
                                   "    at: {sim_time: 1.0e+12}\n")
    with pytest.raises(SpecErrors) as info:
        load_faults(f)
    msg = str(info.value)
    assert f"{f}:3:12: error: found 1000000000, expected a whole number from 1 to" in msg
    assert f"{f}:5:12: error: found -2, expected a whole number >= 0 for joint" in msg
    assert f"{f}:7:13: error: found 0.0, expected a positive number" in msg
    assert f"{f}:8:20: error: found 1000000000000.0, expected a sim time" in msg
    for spec, words in (("planning.failure times=100000000000000000000000", "times"),
                        ("planning.failure@p=.nan", "a probability"),
                        ("perception.noise sigma=.inf", "sigma"),
                        ("perception.noise sigma=" + "9" * 5000, "sigma")):
        with pytest.raises(SpecErrors) as info:
            parse_fault_arg(spec)
        assert str(info.value).startswith("--fault:1:") and words in str(info.value)


def test_roots_api(tmp_path):
    d = default_roots([tmp_path / "x.yaml"], [tmp_path / "more"])
    assert d.allows(ROOT / "trees" / "open_door.yaml") and d.allows(tmp_path / "x.yaml")
    assert d.allows(tmp_path / "more" / "sub" / "y.yaml")
    assert not d.allows("/etc/passwd") and not d.allows("a\0b")
    link = tmp_path / "link.yaml"
    link.symlink_to("/etc/passwd")
    assert not d.allows(link)            # symlinks are followed before the check
    narrow = AllowedRoots([tmp_path / "more"])
    with active_roots(narrow):
        assert current_roots([tmp_path / "x.yaml"]) is narrow
        with pytest.raises(SpecErrors) as info:
            load_yaml(tmp_path / "x.yaml", current_roots())
        assert "outside the allowed folders" in str(info.value)
    assert current_roots([tmp_path / "x.yaml"]).allows(tmp_path / "x.yaml")
