"""The world schema (adl_exec/worlds + each kind's schema in skills/sim/kinds): clearly invalid
worlds end in exit 2 with a positioned message before any simulator starts; every kind refuses
unknown keys and wrong types at their line; the shipped worlds (and the variants tests build)
validate."""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from adl_exec.cli import main
from adl_exec.worlds import entity, validate_world, world_kinds
from adl_exec.yamlpos import Doc

ROOT = Path(__file__).resolve().parents[1]
WORLDS = {name: (ROOT / "worlds" / f"{name}.yaml").read_text()
          for name in ("door", "feeding", "chest")}
POSITIONED = re.compile(r"^(\S+):(\d+):(\d+): error: ")


def validate(path: Path, capsys: pytest.CaptureFixture) -> tuple[int, list[str]]:
    rc = main(["validate", str(path)])
    return rc, capsys.readouterr().err.splitlines()


def test_shipped_worlds_validate(capsys):
    paths = [ROOT / "worlds" / f"{n}.yaml" for n in WORLDS] + [
        ROOT / "tests" / "fixtures" / "world.yaml"]
    assert main(["validate", *map(str, paths)]) == 0
    assert capsys.readouterr().out.count("(world)") == len(paths)


# (world, text replaced, replacement, the text on the line the error must point at, message)
CASES = [
    ("door", "kind: articulated\n", "kind: articulatd\n", "articulatd",
     r"unknown world kind 'articulatd'.*did you mean 'articulated'"),
    ("door", "    body:", "    bdoy:", "bdoy", r"unknown key 'bdoy' in door.*did you mean 'body'"),
    ("door", "  rate_hz: 240\n", "  rate_hs: 240\n", "rate_hs", r"did you mean 'rate_hz'"),
    ("door", "  rate_hz: 240\n", "  rate_hz: .nan\n", "rate_hz", r"finite"),
    ("door", "friction: 0.8 ", "friction: -.inf ", "friction", r"finite"),
    ("door", "joint: revolute\n", "joint: hinge\n", "joint: hinge",
     r"found 'hinge', expected 'revolute' or 'prismatic' for joint in door.parts\[0\]"),
    ("door", "length: 0.12 ", "length: long ", "length: long", r"found 'long', expected a number"),
    ("door", "length: 0.12 ", "length: true ", "length: true", r"found true"),
    ("door", "length: 0.12 ", "length: ", "length:", r"found nothing \(null\)"),
    ("door", "mass: 8.0\n", "mass: -8\n", "mass: -8",
     r"expected a positive number for mass in door.parts\[0\]"),
    ("door", "home: [0.0, -1.0, 0.0, -2.7, 0.0, 1.75, 0.785]", "home: [0.0]", "home: [0.0]",
     r"1 joint value\(s\), expected 7 values, one per joint of franka_panda"),
    ("door", "home: [0.0, -1.0, 0.0, -2.7,", "home: [0.0, -1.0, 0.0, 2.7,", "home:",
     r"2.7 rad for joint 4, expected a value in \[-3.1416, 0\]"),
    ("door", "    width: 640\n", "    width: 1000000000\n", "width: 1000000000",
     r"found 1000000000, expected a number <= 4096 for width in head"),
    ("door", "    near: 0.3\n", "    near: 5.0\n", "far:",
     r"far 4 not beyond near 5, expected near < far"),
    ("door", "vertical_fov_deg: 45.0", "vertical_fov_deg: 200", "vertical_fov_deg", r"< 180"),
    ("door", "      home: [", "      hoem: [", "hoem",
     r"named configs without 'home'.*did you mean 'home'"),
    ("door", "position: [-0.35, 0.0, 1.55]", "position: [-0.35, 0.0]", "position:",
     r"a list of 2 numbers, expected a list of 3 numbers"),
    ("door", "position: [-0.35, 0.0, 1.55]", "position: [0.75, 0.0, 0.95]", "look_at:",
     r"look_at at the camera's position"),
    ("door", "{nominal: 0.75, range: 0.10}", "{nominal: 0.75, range: -0.1}", "range: -0.1",
     r"expected a non-negative number for range in door.base.position\[0\]"),
    ("door", "{nominal: 0.75, range: 0.10}", "{nominal: 0.75, rnage: 0.1}", "rnage",
     r"unknown key 'rnage'.*did you mean 'range'"),
    ("door", "release_deg: 25,", "release_deg: 70,", "release_deg",
     r"release_deg 70 not below the handle's upper limit 60"),
    ("door", "type: lever\n", "type: knbo\n", "type: knbo",
     r"'lever', 'bar' or 'knob'.*did you mean 'knob'"),
    ("door", "latch: {handle: handle,", "latch: {handle: lever,", "handle: lever",
     r"handle 'lever', expected a handle of this object on a joint of its own"),
    ("door", "- {box: [0.04, 0.80, 1.99],", "- {sphere: 0.1, box: [0.04, 0.80, 1.99],",
     "- {sphere", r"a shape with box and sphere, expected exactly one of box, cylinder, sphere"),
    ("door", "    name: head\n    model", "    name: door\n    model", "door\n    model",
     r"a second entity 'door'"),
    ("door", "physics:\n", "objects: {}\nphysics:\n", "objects:",
     r"unknown top-level key 'objects'"),
    ("feeding", "count: 72", "count: -5", "count: -5",
     r"found -5, expected a non-negative number for count in food"),
    ("feeding", "count: 72", "count: 5000", "count: 5000", r"<= 1000 for count"),
    ("feeding", "count: 72", "count: 7.5", "count: 7.5", r"expected an integer for count"),
    ("feeding", "rod: marker", "rod: markr", "markr", r"'pen' or 'marker'.*did you mean 'marker'"),
    ("feeding", "says_done: true", "says_done: maybe", "says_done", r"expected true or false"),
    ("feeding", "      home: [", "      my home: [", "my home", r"key 'my home', expected a name"),
    ("feeding", "  rate_hz: 240\n", "  rate_hz: '240'\n", "rate_hz",
     r"found '240', expected a number for rate_hz in physics"),
    ("feeding", "    food: food\n", "    food: fod\n", "fod",
     r"food 'fod', no entity listed before user.*did you mean 'food'"),
    ("feeding", "    spoon: spoon\n", "    spoon: bowl\n", "spoon: bowl",
     r"spoon 'bowl' is a bowl, expected a spoon entity"),
    ("feeding", "radius: 0.0075", "radius: 0.019", "radius: 0.019",
     r"food radius 0.019 m, expected at most 0.0132 m"),
    ("feeding", "x: {nominal: 0.52, range: 0.06}", "x: {nominal: 0.85, range: 0.06}", "x: {",
     r"expected a bowl on the table top \(0.32 to 0.92 m along x\)"),
    ("chest", "joint: prismatic", "joint: prismatc", "prismatc", r"did you mean 'prismatic'"),
]


@pytest.mark.parametrize("world,old,new,at,message", CASES,
                         ids=[f"{i:02d}-{c[2].strip()[:24]}" for i, c in enumerate(CASES)])
def test_invalid_world_exits_2_positioned(tmp_path, capsys, world, old, new, at, message):
    text = WORLDS[world]
    assert text.count(old) >= 1, "the shipped world changed: update the case"
    bad = text.replace(old, new, 1)
    path = tmp_path / f"{world}.yaml"
    path.write_text(bad)
    rc, lines = validate(path, capsys)
    assert rc == 2
    assert lines and all(POSITIONED.match(line) for line in lines), lines
    hits = [line for line in lines if re.search(message, line)]
    assert hits, lines
    start = bad.index(new) + new.index(at) if at in new else bad.index(at, bad.index(new))
    want_line = bad[:start].count("\n") + 1
    assert int(POSITIONED.match(hits[0]).group(2)) == want_line, (hits[0], want_line)


# ------------------------------------------------------------------ every kind on its own
MINIMAL = {   # a valid section of each kind, with the entities it names listed before it
    "robot": "{kind: robot, name: r, description: franka_panda, base: {position: [0, 0, 0.6]},"
             " named_configs: {home: [0, -1, 0, -2.7, 0, 1.75, 0.785]}}",
    "camera": "{kind: camera, name: c, width: 64, height: 48}",
    "primitive": "{kind: primitive, name: p, shape: {box: [0.1, 0.1, 0.1]},"
                 " pose: {position: [1, 0, 0.05]}}",
    "urdf": "{kind: urdf, name: u, file: cube.urdf, pose: {position: [1, 0, 0.5]}}",
    "articulated": "{kind: articulated, name: a, base: {position: [1, 0, 0]},"
                   " body: [{box: [0.5, 0.5, 0.5], at: [0.25, 0, 0.25]}],"
                   " parts: [{name: lid, joint: revolute, axis: [0, 1, 0], limits: [0, 90],"
                   " shapes: [{box: [0.5, 0.5, 0.02]}]}]}",
    "table": "{kind: table, name: t}",
    "bowl": "{kind: bowl, name: b, table: t, x: 0.6, y: 0.0}",
    "spoon": "{kind: spoon, name: s, bowl: b}",
    "food": "{kind: food, name: f, container: b}",
    "user": "{kind: user, name: u2, spoon: s, food: f, head_x: 0.4, head_y: 0.5,"
            " mouth_height: 1.15}",
    "distractor": "{kind: distractor, name: d, table: t, bowl: b, spoon: s}",
    "bite_scorer": "{kind: bite_scorer, name: sc, bowl: b, spoon: s, food: f, user: u2}",
    "placeable": "{kind: placeable, name: m, radius: 0.03, height: 0.1,"
                 " pose: {position: [0.6, 0, 0.5]}}",
}
NUMERIC = {"robot": None, "camera": "width", "primitive": "mass", "urdf": "scale",
           "articulated": "body_mass", "table": "height", "bowl": "x", "spoon": "azimuth_deg",
           "food": "radius", "user": "head_x", "distractor": "length", "bite_scorer": None,
           "placeable": "mass"}


DEPS = {"bowl": ["table"], "spoon": ["table", "bowl"], "food": ["table", "bowl"],
        "user": ["table", "bowl", "spoon", "food"], "distractor": ["table", "bowl", "spoon"],
        "bite_scorer": ["table", "bowl", "spoon", "food", "user"]}


def world_with(kind: str, extra: str = "") -> str:
    """A world of the robot, the entities ``kind`` names, and one ``kind`` entity."""
    entries = [MINIMAL["robot"]] if kind != "robot" else []
    entries += [MINIMAL[k] for k in DEPS.get(kind, [])]
    section = MINIMAL[kind]
    if extra:
        section = section[:-1] + ", " + extra + "}"
    lines = "\n".join(f"  - {e}" for e in entries)
    return (f"world: t\nbackend: pybullet\nphysics: {{}}\nentities:\n{lines}\n"
            f"  - {section}\n")


def test_every_registered_kind_is_tested():
    assert set(world_kinds()) == set(MINIMAL)


@pytest.mark.parametrize("kind", sorted(MINIMAL))
def test_each_kind_validates_and_refuses_unknown_keys_and_wrong_types(tmp_path, capsys, kind):
    path = tmp_path / "w.yaml"
    path.write_text(world_with(kind))
    assert validate(path, capsys) == (0, [])
    path.write_text(world_with(kind, "bogus_key: 1"))
    rc, lines = validate(path, capsys)
    last = path.read_text().count("\n")
    assert rc == 2 and len(lines) == 1, lines
    assert "unknown key 'bogus_key'" in lines[0] and f":{last}:" in lines[0], lines
    key = NUMERIC[kind]
    if key is None:
        return
    section = MINIMAL[kind]
    set_already = re.search(rf"\b{key}: [^,}}]+", section)
    bad = (section.replace(set_already.group(0), f"{key}: soon") if set_already
           else section[:-1] + f", {key}: soon}}")
    path.write_text(world_with(kind).replace(section, bad))
    rc, lines = validate(path, capsys)
    wrong = re.compile(rf"found 'soon', expected (a number|an integer).* for {key}")
    assert rc == 2 and any(wrong.search(e) for e in lines), lines
    assert all(f":{last}:" in e for e in lines), lines


@pytest.mark.parametrize("file", ["/etc/passwd.urdf", "../../x.urdf", "a/../../b.urdf",
                                  "cube.obj"])
def test_a_urdf_entity_reads_only_urdf_files_below_the_world(tmp_path, capsys, file):
    path = tmp_path / "w.yaml"
    path.write_text(world_with("urdf").replace("file: cube.urdf", f"file: '{file}'"))
    rc, lines = validate(path, capsys)
    assert rc == 2 and "a .urdf path relative to the world's folder" in lines[0], lines


def test_a_typo_is_reported_once_not_also_as_missing(tmp_path, capsys):
    path = tmp_path / "w.yaml"
    path.write_text(WORLDS["feeding"].replace("    table: table\n", "    tabel: table\n", 1))
    rc, lines = validate(path, capsys)
    assert rc == 2 and len(lines) == 1 and "did you mean 'table'?" in lines[0], lines


def test_a_world_needs_one_robot(tmp_path, capsys):
    data = yaml.safe_load(WORLDS["door"])
    data["entities"] = [e for e in data["entities"] if e["kind"] != "robot"]
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    rc, lines = validate(path, capsys)
    assert rc == 2 and "a world without a robot entity" in lines[0]


def test_an_old_style_world_is_told_where_its_sections_went(tmp_path, capsys):
    path = tmp_path / "w.yaml"
    path.write_text("world: w\nbackend: pybullet\nphysics: {}\nrobot: {model: franka_panda}\n"
                    "entities: [{kind: camera, name: c, width: 64, height: 48}]\n")
    rc, lines = validate(path, capsys)
    assert rc == 2 and ":4:1:" in lines[0] and "'- kind: robot' under entities" in lines[0]


def test_run_refuses_an_invalid_world_before_the_simulator(tmp_path, capsys):
    path = tmp_path / "w.yaml"
    path.write_text(WORLDS["door"].replace("  rate_hz: 240\n", "  rate_hz: .nan\n"))
    out = tmp_path / "out"
    assert main(["run", "open the door", "--world", str(path), "--out", str(out)]) == 2
    assert POSITIONED.match(capsys.readouterr().err)
    assert not (out / "summary.json").exists()


# ------------------------------------------------------------------ the schema on its own
def errors_of(data: object) -> list[str]:
    return [str(e) for e in validate_world(Doc("w.yaml", data))]


def test_non_finite_numbers_are_refused_by_the_schema_itself():
    """Even when the YAML loader lets one through (a dict built in code)."""
    data = yaml.safe_load(WORLDS["door"])
    for name, key in (("head", "far"), ("door", "body_mass")):
        bad = copy.deepcopy(data)
        entity(bad, name)[key] = math.nan
        assert any("finite" in e for e in errors_of(bad)), (name, key)
    bad = copy.deepcopy(data)
    bad["physics"]["rate_hz"] = math.inf
    assert any("finite" in e for e in errors_of(bad))
    bad = copy.deepcopy(data)
    entity(bad, "door")["base"]["yaw_deg"]["range"] = math.inf
    assert any("finite number for range in door.base.yaw_deg" in e for e in errors_of(bad))


def test_variants_the_tests_and_benchmarks_build_still_validate():
    from skills.sim.door import DoorSpec, door_entity

    door, feeding = yaml.safe_load(WORLDS["door"]), yaml.safe_load(WORLDS["feeding"])
    for spec in (DoorSpec(hinge_side="right"), DoorSpec(with_handle=False), DoorSpec()):
        w = copy.deepcopy(door)
        w["entities"][1] = door_entity(spec)
        assert errors_of(w) == [], spec
    entity(feeding, "food")["count"] = 0      # tests/test_feeding_task.py: an empty bowl
    assert errors_of(feeding) == []


def test_a_world_fault_section_is_refused_with_where_faults_go():
    """Nothing reads a world's faults (runs take --faults FILE): refused, not ignored."""
    data = yaml.safe_load(WORLDS["door"])
    data["faults"] = [{"fault": "none"}]
    problems = errors_of(data)
    assert len(problems) == 1 and "unknown top-level key 'faults'" in problems[0]
    assert "--faults FILE" in problems[0]


@settings(max_examples=200, deadline=None, derandomize=True)
@given(nominal=st.floats(-1.0, 2.0), spread=st.floats(-0.5, 2.0))
def test_a_randomised_number_is_bounded_over_its_whole_interval(nominal, spread):
    """A handle's length is > 0 and <= 1 m: every draw nominal +- range must be."""
    data = yaml.safe_load(WORLDS["door"])
    entity(data, "door")["parts"][0]["handles"][0]["length"] = {"nominal": nominal,
                                                                 "range": spread}
    ok = spread >= 0 and nominal - spread > 0 and nominal + spread <= 1.0
    problems = errors_of(data)
    assert (problems == []) == ok, (nominal, spread, problems)


# ------------------------------------------------------------------ defaults stated once
def test_camera_defaults_are_the_builders():
    import pybullet as p

    from adl_exec.worlds.sections import Noise
    from skills.sim.camera import NOISE_DEFAULTS, RGBDCamera
    from skills.sim.kinds.camera import CameraSection

    client = p.connect(p.DIRECT)
    try:
        cam = RGBDCamera(client, {}, np.random.default_rng(0))
    finally:
        p.disconnect(client)
    c = CameraSection.model_validate({"kind": "camera", "name": "camera", "width": 640,
                                      "height": 480})
    assert (cam.name, cam.width, cam.height, cam.vfov_deg, cam.near, cam.far) == \
        (c.name, c.width, c.height, c.vertical_fov_deg, c.near, c.far)
    assert cam.position.tolist() == c.position and cam.look_at.tolist() == c.look_at
    assert Noise().model_dump() == NOISE_DEFAULTS


def test_a_minimal_world_builds_what_it_lists_and_nothing_else():
    """The schema's defaults are buildable: a world that sets only what it must."""
    from skills.sim.backend import PybulletBackend

    data = yaml.safe_load(world_with("articulated"))
    assert errors_of(data) == []
    backend = PybulletBackend(data, seed=0)
    try:
        assert list(backend.entities) == ["r", "a"] and backend.camera is None
        m = backend.a.measures()
        assert m.pop("handles_start") == {}       # the evaluator's truth: no handle here
        assert m == {"lid_angle_deg": 0.0, "lid_max_angle_deg": 0.0,
                     "lid_travel_fraction": 0.0, "lid_at_rest": False,
                     "travel_fraction": {"lid": 0.0}, "at_rest": False}
    finally:
        backend.close()


def test_every_missing_section_is_named(tmp_path, capsys):
    path = tmp_path / "w.yaml"
    path.write_text("world: test\nbackend: fake\n")
    rc, lines = validate(path, capsys)
    assert rc == 2 and len(lines) == 1
    assert "a world without 'physics', 'entities'" in lines[0]
