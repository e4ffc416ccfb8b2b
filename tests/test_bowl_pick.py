"""Pick-and-place of an open bowl wider than the hand opens, "put the bowl on the shelf" (issue
16): the bowl found in depth as an open container against the world's truth (which only the
test reads), the rim pinches the pick check plans, and one seeded run end to end (the
evaluator's measures: on target, upright, released, the bottle still standing)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from sim_helpers import ROOT, make_backend, run_task

from skills.perception.free_object import detect_cylinders, detect_surfaces, select_object
from skills.perception.free_object_types import CylinderEstimate, SurfaceEstimate
from skills.pick.grasp import PickParams, rim_candidates

CENTRE_MM = 4.0        # the bowl's base centre, horizontally
RIM_MM = 5.0           # the rim radius (the fit runs through the rim's 6 mm top)
HEIGHT_MM = 6.0


def bowl_world() -> dict:
    return yaml.safe_load((ROOT / "worlds" / "shelf_bowl.yaml").read_text())


@pytest.mark.parametrize("seed", [3, 8])
def test_the_bowl_is_found_as_an_open_container_and_the_bottle_as_a_cylinder(seed):
    backend, ctx = make_backend(seed, bowl_world())
    try:
        backend.advance(0.3)
        frame = ctx.camera.capture()
        base = ctx.model.T_world_base[:3, 3]
        objs, rejected = detect_cylinders(frame, base, detect_surfaces(frame, base))
        bowl, bottle = backend.entities["bowl"], backend.entities["bottle"]
        assert len(objs) == 2, (objs, rejected)
        seen = select_object(objs, "nearest", base)
        other = next(o for o in objs if o is not seen)
        assert seen.open_top and not other.open_top
        assert np.linalg.norm(other.base[:2] - bottle.base_centre()[:2]) < 0.005
        assert abs(other.radius - bottle.radius) < 0.002
        truth = bowl.base_centre()
        assert np.linalg.norm(seen.base[:2] - truth[:2]) * 1000 < CENTRE_MM, (seen.base, truth)
        assert abs(seen.radius - bowl.radius) * 1000 < RIM_MM, (seen.radius, bowl.radius)
        assert abs(seen.height - bowl.height) * 1000 < HEIGHT_MM, (seen.height, bowl.height)
        assert 2 * seen.radius > ctx.gripper.max_width     # no side grasp fits it
    finally:
        backend.close()


def test_rim_pinches_sit_on_the_rim_with_the_fingers_across_the_wall():
    """Every rim candidate: a rotation; the TCP on the rim's circle, ``rim_depth_m`` below its
    top; the approach downward (tilted at most the largest tilt, in over the rim); the finger
    axis in the radial plane, perpendicular to the approach (it closes across the wall); the
    first candidate on the side facing the robot."""
    top = SurfaceEstimate(np.array([0.6, 0.0, 0.55]), np.array([1.0, 0.0, 0.0]), (0.3, 0.4))
    bowl = CylinderEstimate(np.array([0.6, -0.2, 0.55]), 0.065, 0.055, top, open_top=True)
    p, base = PickParams(), np.array([0.0, 0.0, 0.6])
    poses = rim_candidates(bowl, base, p)
    assert len(poses) == len(p.rim_turns_deg) * len(p.rim_tilts_deg) * 2
    for T, approach in poses:
        R = T[:3, :3]
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0.999
        assert np.allclose(approach, R[:, 2])
        radial = (T[:3, 3] - bowl.base) * np.array([1.0, 1.0, 0.0])
        assert np.linalg.norm(radial) == pytest.approx(bowl.radius, abs=1e-9)
        assert T[2, 3] == pytest.approx(0.55 + 0.055 - p.rim_depth_m, abs=1e-9)
        assert approach[2] <= -np.cos(np.radians(max(p.rim_tilts_deg))) + 1e-9
        along_rim = np.cross([0.0, 0.0, 1.0], radial / bowl.radius)
        assert abs(R[:, 1] @ along_rim) < 1e-9      # the fingers close across the wall, in
        tilt = np.degrees(np.arccos(-approach[2]))  # the radial plane (level, untilted)
        assert abs(R[2, 1]) == pytest.approx(np.sin(np.radians(tilt)), abs=1e-9)
        assert approach @ radial <= 1e-9            # leaning in, toward the axis
    first = poses[0][0][:3, 3] - bowl.base
    assert first @ (base - bowl.base) > 0.9 * bowl.radius * np.linalg.norm(
        (base - bowl.base)[:2])


def test_the_bowl_goes_on_the_shelf_upright(tmp_path):
    """trees/put_bowl_on_shelf.yaml on one seed: the rim is pinched from above, the bowl set
    down on the shelf's perceived centre within 3 cm of the target, upright within 10 deg,
    released, the bottle still standing."""
    summary = run_task("put the bowl on the shelf", 100, tmp_path / "run")
    m = summary["measures"]
    assert m["placed"] and m["target_error_m"] < 0.03 and m["tilt_deg"] < 10.0, m
    assert m["released"] and not m["knocked_over"], m
    assert not summary["safety"]["violations"], summary["safety"]
