"""The articulated kind's new fields and measures, for the drawer/cabinet worlds: a bad entry
is an exit-2 error at its file:line:col; drawn hinge sides and handle types; a part's
``initial`` opening; ``travel_fraction`` and ``at_rest`` in the measures."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pybullet as p
import pytest
import yaml
from sim_helpers import ROOT

from skills.sim.backend import PybulletBackend

DRAWER = (ROOT / "worlds" / "drawer.yaml").read_text()
LIMITS = "        limits: [0.0, 0.35]                # m of travel (scaled with the chest)\n"


def validate(paths: list) -> tuple[int, str]:
    """``adl-exec validate`` on the files (one process): exit code and what it printed."""
    proc = subprocess.run([sys.executable, "-m", "adl_exec.cli", "validate",
                           *[str(x) for x in paths]],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)
    return proc.returncode, proc.stdout + proc.stderr


def line_of(text: str, needle: str) -> int:
    return next(i for i, ln in enumerate(text.splitlines(), start=1) if needle in ln)


BAD = [  # (edit of worlds/drawer.yaml, a text on the line at fault, what the error expects)
    (lambda s: s.replace(LIMITS, LIMITS + "        initial: {nominal: 0.3, range: 0.1}\n", 1),
     "initial:", "every draw within the limits"),
    (lambda s: s.replace("type: {one_of: [bar, knob]}", "type: {one_of: [bar, nob]}", 1),
     "[bar, nob]", "'lever', 'bar' or 'knob'"),
    (lambda s: s.replace("    scale: {nominal: 1.0, range: 0.06}\n",
                         "    scale: {nominal: 1.0, range: 0.06}\n    mirror: sometimes\n"),
     "mirror:", "true or false"),
]


def test_bad_articulated_entries_are_errors_at_their_positions_and_the_worlds_valid(tmp_path):
    files, expect = [], []
    for i, (edit, needle, expected) in enumerate(BAD):
        text = edit(DRAWER)
        assert text != DRAWER
        path = tmp_path / f"bad{i}.yaml"
        path.write_text(text)
        files.append(path)
        expect.append((f"bad{i}.yaml:{line_of(text, needle)}:", expected))
    shipped = [ROOT / "worlds" / f"{n}.yaml" for n in ("drawer", "drawer_open", "cabinet")]
    code, out = validate(files + shipped)
    assert code == 2, out
    lines = out.splitlines()
    for where, expected in expect:
        assert any(where in ln and expected in ln for ln in lines), (where, expected, out)
    for path in shipped:
        assert f"ok: {path}" in out or f"ok: worlds/{path.name}" in out, out


def test_hinge_sides_and_handle_types_are_drawn_per_seed():
    data = yaml.safe_load((ROOT / "worlds" / "cabinet.yaml").read_text())
    seen_mirror, seen_type = set(), set()
    for seed in (1, 2, 5, 8):      # both hinge sides, both handle types
        b = PybulletBackend(data, seed=seed)
        try:
            cab = b.cabinet
            seen_mirror.add(cab.mirrored)
            seen_type.add(cab.handles["pull"].type)
            hinge_y = cab.part_axis("door")["point"][1] - cab.pose.position[1]
            handle_y = cab.handle_truth("pull")["pivot"][1] - cab.pose.position[1]
            assert np.sign(hinge_y) == (-1 if cab.mirrored else 1)   # left unless mirrored
            assert np.sign(handle_y) == -np.sign(hinge_y)             # the handle far from it
        finally:
            b.close()
    assert seen_mirror == {False, True} and seen_type == {"bar", "knob"}


def test_an_initial_opening_and_the_travel_measures():
    data = yaml.safe_load((ROOT / "worlds" / "drawer_open.yaml").read_text())
    b = PybulletBackend(data, seed=2)
    try:
        chest = b.chest
        q0 = chest.joint("top_drawer")[0]
        lo, hi = chest.limits["top_drawer"]
        assert 0.15 * chest.scale - 1e-9 <= q0 <= 0.29 * chest.scale + 1e-9
        b.advance(0.6)
        m = b.measures()
        assert m["top_drawer_travel_fraction"] == pytest.approx((q0 - lo) / (hi - lo), abs=2e-3)
        assert m["travel_fraction"]["bottom_drawer"] == 0.0 and m["at_rest"] is True
        p.resetJointState(chest.body, chest.index["top_drawer"], q0, 0.3,
                          physicsClientId=b.client)          # set it sliding
        b.advance(0.05)
        assert b.measures()["top_drawer_at_rest"] is False
    finally:
        b.close()
