"""Pick-and-place, "put the mug on the shelf" (issue 16): free-object perception on rendered
depth frames against the world's truth (which only the test reads), the domain and tree
validating, one seeded run end to end (the evaluator's measures: on target, upright,
released, nothing knocked over -- the bottle beside it stands) and a mug out of reach, which
fails safe with the reason."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml
from sim_helpers import ROOT, entity, make_backend, run_skill

from adl_exec.cli import main as cli_main
from skills.perception.free_object import (
    detect_cylinders,
    detect_surfaces,
    select_object,
    select_surface,
)
from skills.pick.grasp import IsPickPossible
from skills.pick.scene import UpdatePickScene
from skills.pick.sensing import ObjectPlaced

CENTRE_MM = 2.0        # the mug's base centre, horizontally
RADIUS_MM = 2.0
HEIGHT_MM = 6.0        # its top is noisy depth at a depth edge
SPOT_MM = 10.0         # the shelf top's centre (the place spot)


def shelf_world() -> dict:
    return yaml.safe_load((ROOT / "worlds" / "shelf.yaml").read_text())


def perceive(seed: int, world: dict | None = None):
    backend, ctx = make_backend(seed, world or shelf_world())
    backend.advance(0.3)
    frame = ctx.camera.capture()
    base = ctx.model.T_world_base[:3, 3]
    surfaces = detect_surfaces(frame, base)
    objs, rejected = detect_cylinders(frame, base, surfaces)
    return backend, ctx, surfaces, objs, rejected


# seed 179: a RANSAC plane tilted within the level bound had no level band: detect_surfaces
# raised on an empty patch (benchmark 150-199, before the guard)
@pytest.mark.parametrize("seed", [0, 5, 11, 179])
def test_the_mug_and_the_shelf_are_found_in_depth(seed):
    backend, _, surfaces, objs, rejected = perceive(seed)
    try:
        mug, bottle = backend.entities["mug"], backend.entities["bottle"]
        assert len(surfaces) == 2, [s.to_log() for s in surfaces]   # table and shelf tops
        assert len(objs) == 2, (objs, rejected)
        picked = select_object(objs, "nearest", backend.base.position)
        assert picked is min(objs, key=lambda c: np.linalg.norm(c.base - mug.base_centre()))
        other = next(c for c in objs if c is not picked)
        for o, truth in ((picked, mug), (other, bottle)):
            base = truth.base_centre()
            assert np.linalg.norm(o.base[:2] - base[:2]) * 1000 < CENTRE_MM, (o.base, base)
            assert abs(o.radius - truth.radius) * 1000 < RADIUS_MM, (o.radius, truth.radius)
            assert abs(o.height - truth.height) * 1000 < HEIGHT_MM, (o.height, truth.height)
            assert abs(o.support.z - base[2]) < 0.005          # it stands on the table
        shelf = select_surface(surfaces, "highest", objs)
        assert np.linalg.norm(shelf.centre - mug.target) * 1000 < SPOT_MM, (shelf, mug.target)
    finally:
        backend.close()


def test_the_domain_tree_and_world_validate(capsys):
    files = [ROOT / "domains" / "adl.yaml", ROOT / "trees" / "put_mug_on_shelf.yaml",
             ROOT / "worlds" / "shelf.yaml"]
    assert cli_main(["validate", *map(str, files)]) == 0, capsys.readouterr()


def run(command: str, seed: int, tmp_path, *extra: str) -> dict:
    out = tmp_path / f"seed{seed}"
    cmd = [sys.executable, "-m", "adl_exec.cli", "run", command, "--seed", str(seed),
           "--out", str(out), "--quiet", "--json", *extra]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert (out / "summary.json").exists(), f"{' '.join(cmd)}\n{proc.stderr[-2000:]}"
    return json.loads((out / "summary.json").read_text())


def test_the_mug_goes_on_the_shelf_upright(tmp_path):
    s = run("put the mug on the shelf", 1, tmp_path)
    assert s["success"], s["reason"]
    m = s["measures"]
    assert m["target_error_m"] <= 0.03 and m["tilt_deg"] <= 10.0, m
    assert m["released"] is True and m["knocked_over"] == [] and m["placed"] is True, m
    names = [a["name"].split("(")[0] for a in s["actions"]]
    assert names == ["pick", "place", "moveTo"], names
    assert s["safety"]["violations"] == []


def test_a_grasp_the_pads_do_not_feel_is_no_pick_and_the_mug_is_grasped_again(tmp_path):
    s = run("put the mug on the shelf", 2, tmp_path, "--fault",
            "execution.gripper_no_close@call=1")           # the first close does nothing
    assert s["success"], s["reason"]
    first, *rest = s["actions"]
    assert first["status"] == "failure" and "graspHeld" in first["reason"], first
    assert "no grip force on the pads" in first["reason"], first
    assert [a["name"].split("(")[0] for a in rest] == ["pick", "place", "moveTo"], rest
    assert s["measures"]["placed"] is True, s["measures"]


def test_the_placed_sensor_sees_a_mug_still_on_the_table_as_not_placed():
    backend, ctx, surfaces, objs, _ = perceive(4)
    try:
        mug = select_object(objs, "nearest", backend.base.position)
        shelf = select_surface(surfaces, "highest", objs)
        res = run_skill(ObjectPlaced, ctx, obj=mug, surface=shelf)
        assert res.status.name == "FAILURE"
        assert "no upright object of its size seen on the surface" in res.reason, res.reason
        table = select_surface(surfaces, "lowest", objs)    # on the table, but off its centre
        res = run_skill(ObjectPlaced, ctx, obj=mug, surface=table)
        assert res.status.name == "FAILURE" and "from the spot" in res.reason, res.reason
    finally:
        backend.close()


def far_mug_world() -> dict:
    """The mug at the table's far edge, and no bottle (nearer the robot, it would be picked)."""
    world = shelf_world()
    world["entities"].remove(entity(world, "bottle"))
    entity(world, "mug")["pose"] = {"position": [0.94, -0.2, 0.55]}   # 0.96 m from the base
    return world


def test_a_mug_out_of_reach_is_no_grasp_and_says_why():
    backend, ctx, surfaces, objs, _ = perceive(3, far_mug_world())
    try:
        assert len(objs) == 1
        shelf = select_surface(surfaces, "highest", objs)
        run_skill(UpdatePickScene, ctx, obj=objs[0], surface=shelf)
        res = run_skill(IsPickPossible, ctx, obj=objs[0], start=None)
        assert res.status.name == "FAILURE"
        assert "beyond reach" in res.reason, res.reason
    finally:
        backend.close()


def test_the_task_with_the_mug_out_of_reach_fails_safe(tmp_path):
    world = tmp_path / "far.yaml"
    world.write_text(yaml.safe_dump(far_mug_world()))
    s = run("put the mug on the shelf", 3, tmp_path, "--world", str(world),
            "--allow", str(tmp_path))
    assert not s["success"]
    assert "the mug could not be picked up" in s["reason"], s["reason"]
    assert "beyond reach" in json.dumps(s["actions"]), s["actions"]
    assert s["reason"].startswith("infeasible from here"), s["reason"]
    assert s["infeasible_from_here"]["skill"] == "isPickPossible", s["infeasible_from_here"]
    m = s["measures"]
    assert m["mug_tilt_deg"] < 2.0 and m["released"] is True, m      # never touched
    assert s["safety"]["violations"] == []
