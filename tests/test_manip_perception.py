"""Articulated-part perception on real simulated depth frames (pybullet, DIRECT) against the
world file's truth, which only the test reads: the face, the handle (bar or knob) and the
joint hypothesis of detect_part; the opening and the corrected joint of sense_part after the
part has moved (a door taken for a drawer, a hinge put on the wrong side)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pybullet as p
import pytest
import yaml
from sim_helpers import ROOT, make_backend

from skills.perception.articulated import detect_parts, select_part
from skills.perception.articulated_sense import sense_part

HANDLE_MM = 12.0       # handle centre (a bar's axis at its middle, a knob's centre)
AXIS_DEG = 2.0         # a drawer's axis / a hinge's direction
HINGE_M = 0.035        # the hinge line's distance from the true one, at the handle's height
OPENING_M = 0.01       # a drawer's sensed opening
ANGLE_DEG = 1.5        # a door's sensed angle


def world(name: str) -> dict:
    return yaml.safe_load((ROOT / "worlds" / f"{name}.yaml").read_text())


def perceive(name: str, seed: int):
    backend, ctx = make_backend(seed, world(name))
    backend.advance(0.3)
    obj = next(e for e in backend.entities.values() if e.kind == "articulated")
    base = ctx.model.T_world_base[:3, 3]
    return backend, ctx, obj, base


def hinge_distance(point: np.ndarray, truth: dict) -> float:
    """Distance (m) of ``point`` from the true joint line, horizontally."""
    a = truth["axis"] / np.linalg.norm(truth["axis"])
    d = point - truth["point"]
    return float(np.linalg.norm(d - a * (a @ d)))


@pytest.mark.parametrize("seed", [0, 1])       # seed 0: knobs; seed 1: a knob and a bar
def test_drawers_face_handle_and_prismatic_joint(seed):
    backend, ctx, chest, base = perceive("drawer", seed)
    try:
        parts = detect_parts(ctx.camera.capture(), base)
        assert not isinstance(parts, str), parts
        assert len(parts) == 2
        for name, part in (("top_pull", select_part(parts, "top", base)),
                           ("bottom_pull", select_part(parts, "bottom", base))):
            gt = chest.handle_truth(name)
            assert part.handle_kind == gt["type"], name
            err = np.linalg.norm(part.handle_centre - gt["pivot"]) * 1000
            assert err < HANDLE_MM, (name, err)
            assert part.joint == "prismatic" and part.q == 0.0
            axis = chest.part_axis(chest.handle_part[name])["axis"]
            assert np.degrees(np.arccos(part.joint_axis @ axis)) < AXIS_DEG
            assert part.normal[0] < -0.95                       # the front faces the robot
            assert 0.3 < part.width < 0.6 and part.height > 0.25
    finally:
        backend.close()


def test_an_open_drawer_is_seen_open_by_its_travel():
    backend, ctx, chest, base = perceive("drawer_open", 3)
    try:
        parts = detect_parts(ctx.camera.capture(), base)
        assert not isinstance(parts, str), parts
        part = select_part(parts, "top", base)
        travel = chest.joint("top_drawer")[0]
        assert travel > 0.1
        assert part.joint == "prismatic"
        assert abs(part.q - travel) < OPENING_M, (part.q, travel)
        now = part.handle_now()[0]
        assert np.linalg.norm(now - chest.handle_truth("top_pull")["pivot"]) * 1000 < HANDLE_MM
    finally:
        backend.close()


@pytest.mark.parametrize("seed", [1, 5])        # hinged on the left (1) and on the right (5)
def test_cabinet_door_is_revolute_about_its_far_edge(seed):
    backend, ctx, cab, base = perceive("cabinet", seed)
    try:
        assert cab.mirrored == (seed == 5)
        parts = detect_parts(ctx.camera.capture(), base)
        assert not isinstance(parts, str), parts
        part = select_part(parts, "any", base)
        gt = cab.handle_truth("pull")
        assert np.linalg.norm(part.handle_centre - gt["pivot"]) * 1000 < HANDLE_MM
        assert part.joint == "revolute"
        truth = cab.part_axis("door")
        assert hinge_distance(part.joint_point, truth) < HINGE_M
        # signed alike: a positive angle opens the door toward the robot in both
        assert part.joint_axis @ truth["axis"] > np.cos(np.radians(AXIS_DEG))
    finally:
        backend.close()


def _swing(backend, cab, deg: float) -> None:
    p.resetJointState(cab.body, cab.index["door"], np.radians(deg), 0.0,
                      physicsClientId=backend.client)
    backend.advance(0.1)


def test_a_door_taken_for_a_drawer_is_seen_turning_and_its_hinge_found():
    backend, ctx, cab, base = perceive("cabinet", 1)
    try:
        found = detect_parts(ctx.camera.capture(), base, joint="prismatic")
        assert not isinstance(found, str), found
        part = select_part(found, "any", base)
        assert part.joint == "prismatic"                     # the wrong hypothesis
        _swing(backend, cab, 12.0)
        sensed = sense_part(ctx.camera.capture(), part, 0.03)
        assert not isinstance(sensed, str), sensed
        assert sensed.part.joint == "revolute" and "hinged" in sensed.switched
        true = np.degrees(cab.joint("door")[0])
        assert abs(np.degrees(sensed.part.q) - true) < ANGLE_DEG, (sensed.part.q, true)
        assert hinge_distance(sensed.part.joint_point, cab.part_axis("door")) < HINGE_M
    finally:
        backend.close()


def test_a_hinge_put_on_the_wrong_side_is_moved_to_the_right_one():
    backend, ctx, cab, base = perceive("cabinet", 1)
    try:
        found = detect_parts(ctx.camera.capture(), base)
        assert not isinstance(found, str), found
        part = select_part(found, "any", base)
        # the other vertical edge of the face, axis signed to swing the handle out from there
        other = 2 * part.point - part.joint_point
        other[2] = part.joint_point[2]
        wrong = dataclasses.replace(part, joint_point=other, joint_axis=-part.joint_axis)
        assert hinge_distance(wrong.joint_point, cab.part_axis("door")) > 0.3
        _swing(backend, cab, 10.0)      # the first push: the door turned about its own hinge
        sensed = sense_part(ctx.camera.capture(), wrong, np.radians(3.0))
        assert not isinstance(sensed, str), sensed
        assert "hinge" in sensed.switched
        assert hinge_distance(sensed.part.joint_point, cab.part_axis("door")) < HINGE_M
        assert abs(np.degrees(sensed.part.q) - 10.0) < ANGLE_DEG
    finally:
        backend.close()
