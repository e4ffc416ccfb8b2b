"""The world schema (adl_exec/worlds): clearly invalid worlds end in exit 2 with a positioned
message before any simulator starts; the shipped worlds (and the variants tests build) validate
and build what they say, with the builders' own defaults."""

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
from adl_exec.worlds import validate_world
from adl_exec.worlds.scenes import Door, Feeding
from adl_exec.worlds.sections import Camera
from adl_exec.yamlpos import Doc

ROOT = Path(__file__).resolve().parents[1]
WORLDS = {name: (ROOT / "worlds" / f"{name}.yaml").read_text() for name in ("door", "feeding")}
POSITIONED = re.compile(r"^(\S+):(\d+):(\d+): error: ")


def validate(path: Path, capsys: pytest.CaptureFixture) -> tuple[int, list[str]]:
    rc = main(["validate", str(path)])
    return rc, capsys.readouterr().err.splitlines()


def test_shipped_worlds_validate(capsys):
    paths = [ROOT / "worlds" / "door.yaml", ROOT / "worlds" / "feeding.yaml",
             ROOT / "tests" / "fixtures" / "world.yaml"]
    assert main(["validate", *map(str, paths)]) == 0
    assert capsys.readouterr().out.count("(world)") == 3


# (world, text replaced, replacement, the text on the line the error must point at, message)
CASES = [
    ("door", "door:\n", "doro:\n", "doro:", r"unknown top-level key 'doro'.*did you mean 'door'"),
    ("door", "  width: 0.80\n", "  widht: 0.80\n", "widht", r"unknown key 'widht' in door.*"
     r"did you mean 'width'"),
    ("door", "  rate_hz: 240\n", "  rate_hs: 240\n", "rate_hs", r"did you mean 'rate_hz'"),
    ("door", "  rate_hz: 240\n", "  rate_hz: .nan\n", "rate_hz", r"finite"),
    ("door", "  hinge_friction: 0.8 ", "  hinge_friction: -.inf ", "hinge_friction", r"finite"),
    ("door", "hinge_side: left ", "hinge_side: upward ", "hinge_side",
     r"found 'upward', expected 'left' or 'right'"),
    ("door", "  width: 0.80\n", "  width: wide\n", "width: wide",
     r"found 'wide', expected a number"),
    ("door", "  width: 0.80\n", "  width: true\n", "width: true", r"found true"),
    ("door", "  width: 0.80\n", "  width:\n", "width:", r"found nothing \(null\)"),
    ("feeding", "count: 72", "count: -5", "count: -5", r"found -5, expected a non-negative number "
     r"for count in feeding.food"),
    ("feeding", "count: 72", "count: 5000", "count: 5000", r"<= 1000 for count"),
    ("feeding", "count: 72", "count: 7.5", "count: 7.5", r"expected an integer for count"),
    ("door", "home: [0.0, -1.0, 0.0, -2.7, 0.0, 1.75, 0.785]", "home: [0.0]", "home: [0.0]",
     r"1 joint value\(s\), expected 7 values, one per joint of franka_panda"),
    ("door", "home: [0.0, -1.0, 0.0, -2.7,", "home: [0.0, -1.0, 0.0, 2.7,", "home:",
     r"2.7 rad for joint 4, expected a value in \[-3.1416, 0\]"),
    ("door", "  width: 640\n", "  width: 1000000000\n", "width: 1000000000",
     r"found 1000000000, expected a number <= 4096 for width in camera"),
    ("door", "  near: 0.3\n", "  near: 5.0\n", "far:",
     r"far 4 not beyond near 5, expected near < far"),
    ("door", "vertical_fov_deg: 45.0", "vertical_fov_deg: 200", "vertical_fov_deg", r"< 180"),
    ("door", "    home: [", "    hoem: [", "hoem", r"named configs without 'home'.*did you mean "
     r"'home'"),
    ("door", "position: [-0.35, 0.0, 1.55]", "position: [-0.35, 0.0]", "position:",
     r"a list of 2 numbers, expected a list of 3 numbers"),
    ("door", "position: [-0.35, 0.0, 1.55]", "position: [0.75, 0.0, 0.95]", "look_at:",
     r"look_at at the camera's position"),
    ("door", "distance: {nominal: 0.75, range: 0.10}", "distance: {nominal: 0.75, range: 0.9}",
     "distance:", r"draws from -0.15 to 1.65, expected every draw > 0"),
    ("door", "distance: {nominal: 0.75, range: 0.10}", "distance: {nominal: 0.75, range: -0.1}",
     "distance:", r"expected a non-negative number for range in door.distance"),
    ("door", "distance: {nominal: 0.75, range: 0.10}", "distance: {nominal: 0.75, rnage: 0.1}",
     "distance:", r"unknown key 'rnage'.*did you mean 'range'"),
    ("door", "latch_threshold_deg: 25", "latch_threshold_deg: 70", "latch_threshold_deg",
     r"latch_threshold_deg 70 not below max_angle_deg 60"),
    ("door", "    type: lever", "    type: knob", "type: knob", r"expected 'lever'"),
    ("door", "world: door\n", "world: door\nfeeding: {}\n", "feeding:", r"both door and feeding"),
    ("door", "physics:\n", "objects: {}\nphysics:\n", "objects:",
     r"unknown top-level key 'objects'"),
    ("feeding", "kind: marker", "kind: markr", "markr",
     r"'pen' or 'marker'.*did you mean 'marker'"),
    ("feeding", "radius: 0.0075", "radius: 0.019", "radius: 0.019",
     r"food radius 0.019 m, expected at most 0.0132 m"),
    ("feeding", "x: {nominal: 0.52, range: 0.06}", "x: {nominal: 0.85, range: 0.06}", "x: {",
     r"expected a bowl on the table top \(0.32 to 0.92 m along x\)"),
    ("feeding", "says_done: true", "says_done: maybe", "says_done", r"expected true or false"),
    ("feeding", "    home: [", "    my home: [", "my home", r"key 'my home', expected a name"),
    ("feeding", "  rate_hz: 240\n", "  rate_hz: '240'\n", "rate_hz", r"found '240', expected a "
     r"number for rate_hz in physics"),
    ("feeding", "  user:\n", "  usr:\n", "usr:",
     r"unknown key 'usr' in feeding.*did you mean 'user'"),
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


def test_a_typo_is_reported_once_not_also_as_missing(tmp_path, capsys):
    path = tmp_path / "w.yaml"
    path.write_text(WORLDS["feeding"].replace("  user:\n", "  usr:\n"))
    rc, lines = validate(path, capsys)
    assert rc == 2 and len(lines) == 1 and "did you mean 'user'?" in lines[0]


def test_a_door_world_without_its_door_is_refused(tmp_path, capsys):
    data = yaml.safe_load(WORLDS["door"])
    del data["door"]
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    rc, lines = validate(path, capsys)
    assert rc == 2 and "world 'door' without a 'door:' section" in lines[0]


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
    for section, key in (("physics", "rate_hz"), ("camera", "far"), ("door", "width")):
        bad = copy.deepcopy(data)
        bad[section][key] = math.nan
        assert any("finite" in e for e in errors_of(bad)), (section, key)
    bad = copy.deepcopy(data)
    bad["door"]["yaw_deg"]["range"] = math.inf
    assert any("finite number for range in door.yaw_deg" in e for e in errors_of(bad))


def test_variants_the_tests_and_benchmarks_build_still_validate():
    door, feeding = yaml.safe_load(WORLDS["door"]), yaml.safe_load(WORLDS["feeding"])
    variants = []
    for change in ({"hinge_side": "right"}, {"with_handle": False},
                   {"distance": {"nominal": 0.78, "range": 0.14},
                    "yaw_deg": {"nominal": 0.0, "range": 20.0}}):
        w = copy.deepcopy(door)
        w["door"].update(change)
        variants.append(w)
    w = copy.deepcopy(feeding)
    w["feeding"]["food"]["count"] = 0         # tests/test_feeding_task.py: an empty bowl
    variants.append(w)
    for w in variants:
        assert errors_of(w) == [], w


def test_a_world_fault_section_is_refused_with_where_faults_go():
    """Nothing reads a world's faults (runs take --faults FILE): refused, not ignored."""
    data = yaml.safe_load(WORLDS["door"])
    data["faults"] = [{"fault": "none"}]
    problems = errors_of(data)
    assert len(problems) == 1 and "unknown top-level key 'faults'" in problems[0]
    assert "--faults FILE" in problems[0]


@settings(max_examples=200, deadline=None, derandomize=True)
@given(nominal=st.floats(-1.0, 4.0), spread=st.floats(-0.5, 2.0))
def test_a_randomised_number_is_bounded_over_its_whole_interval(nominal, spread):
    """door.width is > 0 and <= 3 m: every draw nominal +- range must be."""
    data = yaml.safe_load(WORLDS["door"])
    data["door"]["width"] = {"nominal": nominal, "range": spread}
    ok = spread >= 0 and nominal - spread > 0 and nominal + spread <= 3.0
    ok = ok and 0.08 + 0.12 < nominal - spread     # the lever (inset + length) fits across
    problems = errors_of(data)
    assert (problems == []) == ok, (nominal, spread, problems)


# ------------------------------------------------------------------ the builders' defaults
def test_door_defaults_are_the_builders():
    from skills.sim.door import sample_door_spec

    built = sample_door_spec({}, np.random.default_rng(0))
    d = Door()
    deg = math.pi / 180
    assert (built.width, built.height, built.thickness, built.distance, built.lateral) == \
        (d.width, d.height, d.thickness, d.distance, d.lateral)
    assert (built.hinge_side, built.handle_type, built.with_handle) == \
        (d.hinge_side, d.handle.type, d.with_handle)
    assert built.yaw == pytest.approx(d.yaw_deg * deg)
    assert built.handle_height == d.handle_height and built.hinge_friction == d.hinge_friction
    h = d.handle
    assert (built.handle_length, built.handle_radius, built.handle_standoff, built.handle_inset,
            built.spring_stiffness) == (h.length, h.radius, h.standoff, h.inset,
                                        h.spring_stiffness)
    assert built.max_angle == pytest.approx(h.max_angle_deg * deg)
    assert built.latch_threshold == pytest.approx(h.latch_threshold_deg * deg)


def test_feeding_defaults_are_the_builders():
    from skills.sim.feeding import sample_feeding_spec

    minimal = {"bowl": {"x": 0.6, "y": 0.0},
               "user": {"head_x": 0.4, "head_y": 0.5, "mouth_height": 1.15}}
    built = sample_feeding_spec(minimal, np.random.default_rng(0))
    f = Feeding.model_validate(minimal)
    assert built.table_centre.tolist() == f.table.centre
    assert list(built.table_size) == f.table.size and built.table_height == f.table.height
    assert (built.bowl_radius, built.bowl_height) == (f.bowl.radius, f.bowl.height)
    assert (built.food_count, built.food_radius, built.food_mass) == \
        (f.food.count, f.food.radius, f.food.mass)
    assert built.spoon_azimuth == pytest.approx(math.radians(f.spoon.azimuth_deg))
    assert (built.spoon_handle_length, built.spoon_handle_radius) == \
        (f.spoon.handle_length, f.spoon.handle_radius)
    u = f.user
    assert built.head_centre[2] == pytest.approx(1.15 + u.mouth_below_centre)
    assert built.face_yaw == pytest.approx(math.radians(u.face_yaw_deg))
    assert (built.head_radius, built.bite_delay_s, built.done_delay_s, built.says_done) == \
        (u.head_radius, u.bite_delay_s, u.done_delay_s, u.says_done)


def test_camera_defaults_are_the_builders():
    import pybullet as p

    from skills.sim.camera import NOISE_DEFAULTS, RGBDCamera

    client = p.connect(p.DIRECT)
    try:
        cam = RGBDCamera(client, {}, np.random.default_rng(0))
    finally:
        p.disconnect(client)
    c = Camera.model_validate({"width": 640, "height": 480})
    assert (cam.name, cam.width, cam.height, cam.vfov_deg, cam.near, cam.far) == \
        (c.name, c.width, c.height, c.vertical_fov_deg, c.near, c.far)
    assert cam.position.tolist() == c.position and cam.look_at.tolist() == c.look_at
    from adl_exec.worlds.sections import Noise
    assert Noise().model_dump() == NOISE_DEFAULTS


def test_a_minimal_door_world_builds_a_door_and_nothing_else():
    """The schema's defaults are buildable: a door world that sets only what it must."""
    from skills.sim.backend import PybulletBackend

    data = {"world": "door", "backend": "pybullet", "physics": {},
            "robot": {"model": "franka_panda", "base": {"position": [0.0, 0.0, 0.6]},
                      "named_configs": {"home": [0.0, -1.0, 0.0, -2.7, 0.0, 1.75, 0.785]}},
            "camera": {"width": 64, "height": 48}, "door": {}}
    assert errors_of(data) == []
    backend = PybulletBackend(data, seed=0)
    try:
        assert "door" in backend._truth and backend.feeding is None
        assert backend._truth["door"].spec.distance == Door().distance
    finally:
        backend.close()


def test_every_missing_section_is_named(tmp_path, capsys):
    path = tmp_path / "w.yaml"
    path.write_text("world: test\nbackend: fake\n")
    rc, lines = validate(path, capsys)
    assert rc == 2 and len(lines) == 1
    assert "a world without 'physics', 'robot', 'camera'" in lines[0]
