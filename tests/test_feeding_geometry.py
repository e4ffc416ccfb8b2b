"""The self-feeding geometry without a simulator: where the scoop goes, where the spoon waits
between scoops, which way the next scoop drags (skills/feeding/)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from adl_exec.geometry import rotation_about
from skills.feeding.bowl import bowl_wall_radius
from skills.feeding.frames import level_frame, pitched_frame
from skills.feeding.scene import SceneParams, clear_of_column, torso_zone
from skills.feeding.scoop import ScoopParams, scoop_order, scoop_spoon_frames
from skills.feeding.traceback import descent_goal
from skills.spoon_model import SCOOP_LEN, SCOOP_W, SCOOP_WALL

SCOOP = ScoopParams()
SCOOP_YAWS_DEG = SCOOP.yaws_deg
SCOOP_NEAR_BEST = SCOOP.near_best_frac
WALL_MARGIN, WALL_MARGIN_LOCATED = SCOOP.wall_margin_m, SCOOP.wall_margin_located_m

BOWL = SimpleNamespace(centre=np.array([0.5, -0.1, 0.77]), radius=0.075)
FLOOR = 0.726
U_REST = np.array([-1.0, 0.0, 0.0])   # the handle points from the bowl toward the robot


def _rest() -> np.ndarray:
    """The spoon leaning in the bowl: scoop near the centre, tipped 20 deg, handle up over
    the rim toward the robot."""
    c = BOWL.centre
    return pitched_frame(np.array([c[0] + 0.01, c[1], FLOOR + 0.012]), U_REST, -np.radians(20))


def _lane(yaw_deg: float, n: int = 300, seed: int = 0) -> np.ndarray:
    """Food points along the drag of the scoop turned ``yaw_deg`` from the rest direction."""
    rng = np.random.default_rng(seed)
    u = (rotation_about(np.array([0.0, 0.0, 1.0]), np.radians(yaw_deg)) @ U_REST)[:2]
    along = rng.uniform(0.3 * BOWL.radius, 0.9 * BOWL.radius, n)   # where the drag collects
    across = rng.uniform(-SCOOP_W / 4, SCOOP_W / 4, n)
    xy = BOWL.centre[:2] - np.outer(along, u) + np.outer(across, [-u[1], u[0]])
    return np.column_stack([xy, FLOOR + rng.uniform(0.005, 0.02, n)])


def test_scoop_order_goes_for_the_food():
    food = _lane(-28.0)
    order, scores = scoop_order(food, BOWL, U_REST, done=0, recent=[])
    assert order[0] == -28.0, scores
    assert scores[-28.0] > 2 * scores[28.0]


def test_scoop_order_keeps_the_turns_when_the_bowl_is_even_or_unseen():
    even = np.vstack([_lane(y, seed=k) for k, y in enumerate(SCOOP_YAWS_DEG)])
    order, scores = scoop_order(even, BOWL, U_REST, done=2, recent=[])
    best = max(scores.values())
    fixed = list(SCOOP_YAWS_DEG[2:] + SCOOP_YAWS_DEG[:2])
    near = [y for y in fixed if scores[y] >= SCOOP_NEAR_BEST * best]
    assert order[:len(near)] == near and len(near) >= 3, scores
    order, scores = scoop_order(np.zeros((5, 3)), BOWL, U_REST, done=2, recent=[])
    assert order == fixed and scores == {}


def test_scoop_order_halves_the_direction_just_scooped():
    food = _lane(-28.0)
    _, before = scoop_order(food, BOWL, U_REST, done=0, recent=[])
    again, after = scoop_order(food, BOWL, U_REST, done=1, recent=[-28.0])
    assert before[-28.0] == max(before.values()) and again[0] != -28.0, after
    assert after[-28.0] == pytest.approx(before[-28.0] / 2)


def test_the_wait_pose_is_level_above_the_food_and_maps_to_itself():
    rest = _rest()
    goal = descent_goal(rest, BOWL, FLOOR)
    assert np.allclose(goal[:3, 2], [0, 0, 1], atol=1e-9)                 # level
    assert np.allclose(goal[:2, 3], rest[:2, 3])                         # over the rest
    assert goal[2, 3] >= BOWL.centre[2] - 1e-9                           # at the rim or above
    x = rest[:3, 0] * [1, 1, 0]
    assert np.allclose(goal[:3, 0], x / np.linalg.norm(x))               # the rest's heading
    again = descent_goal(goal, BOWL, FLOOR)
    assert np.allclose(again, goal, atol=1e-9)                           # a wait pose is fixed


@pytest.mark.parametrize("yaw_deg, margin", [(0.0, WALL_MARGIN), (28.0, WALL_MARGIN),
                                             (-40.0, WALL_MARGIN), (0.0, WALL_MARGIN_LOCATED)])
def test_the_roll_rises_straight_up_off_the_far_wall(yaw_deg, margin):
    """The front edge does not move outward while the scoop rolls (following the wall up
    shovelled food over the rim), and stays ``margin`` inside the wall prior."""
    (_, scoop), lifted = scoop_spoon_frames(_rest(), BOWL, FLOOR, np.radians(yaw_deg), margin)
    c, R = BOWL.centre, BOWL.radius
    lip = SCOOP_LEN / 2 + SCOOP_WALL
    edges = np.array([T[:3, 3] - T[:3, 0] * lip for T in scoop])
    rho = np.linalg.norm(edges[:, :2] - c[:2], axis=1)
    drag_end = float(np.max(rho[: len(rho) // 2]))
    assert np.max(rho) <= drag_end + 0.004
    for e, r in zip(edges, rho, strict=True):
        if c[2] - 0.002 > e[2] > FLOOR:                   # below the rim: inside the wall prior
            assert r <= bowl_wall_radius(R, c[2] - FLOOR, e[2] - FLOOR) - margin + 0.004
    wall = bowl_wall_radius(R, c[2] - FLOOR, float(np.min(edges[:, 2])) - FLOOR)
    assert drag_end > wall - margin - 0.004     # the drag does reach out to the margin
    assert np.allclose(lifted[:3, 2], [0, 0, 1]) and lifted[2, 3] > c[2] + 0.05
    assert np.allclose(level_frame(lifted[:3, 3], lifted[:3, 0]), lifted)


def test_locating_the_held_spoon_moves_it_along_its_own_axes_and_nears_the_mouth():
    """``located`` gives a new estimate shifted in the spoon's own axes (x along the handle),
    marked located, and leaves the old one as it was; the feeding standoff then shrinks from
    4.5 to 3.5 cm."""
    from skills.feeding.feed import FeedParams, feed_standoff
    from skills.feeding.held import located
    from skills.motion.values import HeldObject

    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # x -> TCP y
    held = HeldObject("spoon", T.copy())
    assert feed_standoff(held) == FeedParams().standoff_m == 0.045
    new = located(held, np.array([0.009, 0.0, -0.002]))
    assert np.allclose(new.T_tcp_obj[:3, 3], [0.0, 0.009, -0.002])
    assert np.allclose(new.T_tcp_obj[:3, :3], T[:3, :3]) and new.located
    assert np.allclose(held.T_tcp_obj, T) and not held.located      # not changed in place
    assert feed_standoff(new) == FeedParams().standoff_located_m == 0.035


def test_a_scoop_parameter_override_changes_the_scoop():
    """``skill_params: {isScoopPossible: {wall_margin_m: ...}}`` reaches the scoop's geometry:
    a wider wall margin stops the drag's front edge that much shorter."""
    from types import SimpleNamespace as NS

    from adl_exec.skillparams import params_for

    wide = params_for(ScoopParams, NS(params={"isScoopPossible": {"wall_margin_m": 0.03}}),
                      "isScoopPossible")
    assert wide.wall_margin_m == 0.03 and wide.pitch_deg == SCOOP.pitch_deg
    lip = SCOOP_LEN / 2 + SCOOP_WALL
    reach = []
    for params in (SCOOP, wide):
        (_, scoop), _ = scoop_spoon_frames(_rest(), BOWL, FLOOR, 0.0, params=params)
        edges = np.array([T[:3, 3] - T[:3, 0] * lip for T in scoop])
        edges = edges[edges[:, 2] < BOWL.centre[2] - 0.002]      # inside the bowl
        far = -U_REST[:2]            # the drag runs from the handle's side to the far wall
        reach.append(float(np.max((edges[:, :2] - BOWL.centre[:2]) @ far)))
    assert reach[0] - reach[1] == pytest.approx(0.03 - SCOOP.wall_margin_m, abs=0.004)


def test_food_perception_imports_no_feeding_skill():
    """The food check is perception: importing it (in a fresh process) loads nothing of the
    feeding skills, which import it (the old skills.feeding <-> perception.food cycle)."""
    import subprocess
    import sys

    code = ("import sys, skills.perception.food; "
            "print(sorted(m for m in sys.modules if m.startswith('skills.feeding')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_the_torso_prior_is_cut_back_to_the_arms_shoulder_column():
    mouth = SimpleNamespace(head_centre=np.array([0.0, 0.0, 1.2]), head_radius=0.1,
                            face_dir=np.array([1.0, 0.0, 0.0]))
    pose, half = torso_zone(mouth, SceneParams())
    # far from the arm: unchanged
    p2, h2 = torso_zone(mouth, SceneParams(), (np.array([0.0, -1.0, 0.7]), 0.08))
    assert np.allclose(h2, half) and np.allclose(p2.position, pose.position)
    # an arm base 0.25 m to the user's right (-y), shoulder radius 0.08: the box's right face
    # moves to 0.17 m from the centre line, its left face stays
    base = np.array([-0.04, -0.25, 0.7])
    p3, h3 = torso_zone(mouth, SceneParams(), (base, 0.08))
    right, left = p3.position[1] - h3[1], p3.position[1] + h3[1]
    assert right == pytest.approx(-0.25 + 0.08)
    assert left == pytest.approx(pose.position[1] + half[1])
    assert h3[0] == half[0] and h3[2] == half[2]
    # a column covering the box across leaves it as it is
    T, h = clear_of_column(pose.matrix(), half, pose.position, 1.0)
    assert np.allclose(h, half)


def _tray_low(T: np.ndarray) -> float:
    """The lowest point of the tray's underside (m), spoon frame ``T``."""
    from skills.spoon_model import SCOOP_PLATE
    lip = SCOOP_LEN / 2 + SCOOP_WALL
    pts = [T[:3, 3] + T[:3, 0] * s - T[:3, 2] * SCOOP_PLATE for s in (-lip, lip)]
    return float(min(p[2] for p in pts))


def test_later_scoops_are_steeper_and_a_located_spoon_drags_lower():
    """After the task's first scoop the tray is pitched ``later_pitch_deg``; once the spoon is
    located in the hand (4 mm along its axis, not 12) the drag's tray comes down to its 2 mm
    margin over the floor, where the unlocated one is held higher."""
    from skills.feeding.scoop import for_located, for_scoop

    assert for_scoop(SCOOP, 0).pitch_deg == SCOOP.pitch_deg
    later = for_scoop(SCOOP, 3)
    assert SCOOP.later_pitch_deg is not None and later.pitch_deg == SCOOP.later_pitch_deg
    lows = {}
    for located in (False, True):
        margin, P = for_located(later, located)
        (_, scoop), _ = scoop_spoon_frames(_rest(), BOWL, FLOOR, 0.0, margin, P)
        pitches = [float(np.degrees(np.arcsin(T[2, 0]))) for T in scoop]
        assert max(pitches) == pytest.approx(later.pitch_deg, abs=0.5)   # the drag's pitch
        lows[located] = min(_tray_low(T) for T in scoop)
    tray = SCOOP.clearance.tray_margin_m
    assert tray is not None
    assert lows[True] >= FLOOR + tray - 1e-4             # never under the margin
    # ... and down to it, but for the spoon up to 4 mm nearer the tip in the hand (the
    # clearance holds for it too): at a steep pitch that shift lowers the tray most
    doubt = SCOOP.located_axial_m * np.sin(np.radians(later.pitch_deg))
    assert lows[True] <= FLOOR + tray + doubt + 0.001
    assert lows[False] > lows[True] + 0.003              # 12 mm of axial doubt keeps it up
