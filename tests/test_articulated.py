"""A new articulated object from one YAML file and no Python: the one-drawer chest of
worlds/chest.yaml slides open when its bar handle is pulled with 20 N, and stays shut under
less than its runners' friction (real pybullet, DIRECT, through the backend)."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest
import yaml
from sim_helpers import ROOT

from skills.sim.backend import PybulletBackend

WORLD = yaml.safe_load((ROOT / "worlds" / "chest.yaml").read_text())


@pytest.fixture(params=[0, 7])
def backend(request):
    b = PybulletBackend(WORLD, seed=request.param)
    yield b
    b.close()


def pull(backend: PybulletBackend, force_n: float, seconds: float) -> None:
    """Pull the bar handle along the front's outward normal with ``force_n`` N."""
    chest = backend.chest
    for _ in range(int(seconds / backend.dt)):
        gt = chest.handle_truth("pull")
        p.applyExternalForce(chest.body, chest.index["pull"], (gt["axis"] * force_n).tolist(),
                             gt["pivot"].tolist(), p.WORLD_FRAME, physicsClientId=backend.client)
        backend.step()


def test_the_drawer_slides_open_under_20_n(backend):
    friction = backend.chest.friction["drawer"]
    assert 2.0 <= friction <= 4.0                      # {nominal: 3, range: 1} N
    backend.advance(0.5)
    assert backend.measures()["drawer_travel_m"] == pytest.approx(0.0, abs=1e-3)
    pull(backend, 20.0, 0.25)
    m = backend.measures()
    assert m["drawer_travel_m"] > 0.10, m
    pull(backend, 20.0, 1.0)
    assert backend.measures()["drawer_travel_m"] == pytest.approx(0.35, abs=0.01)  # its stop


def test_less_than_the_friction_does_not_move_it(backend):
    pull(backend, 1.5, 1.0)
    assert abs(backend.measures()["drawer_travel_m"]) < 1e-3


def test_the_handle_sits_on_the_drawer_front_facing_the_robot(backend):
    gt = backend.chest.handle_truth("pull")
    assert gt["type"] == "bar" and gt["length"] == 0.12
    yaw = np.arctan2(-gt["axis"][1], -gt["axis"][0])
    assert abs(np.degrees(yaw)) <= 10.0 + 1e-6               # yaw_deg {nominal: 0, range: 10}
    assert gt["axis"][0] < -0.98                             # outward = toward the robot
    assert 0.35 < gt["pivot"][2] < 0.42                      # 0.29 + 0.095 m above the floor
    assert abs(gt["bar_dir"][2]) < 1e-9                      # a horizontal bar
