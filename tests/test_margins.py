"""Free-motion margins: the fixed base does not count, a margin relaxed only near an end that
is itself inside it, and a rest goal something has moved into."""

import numpy as np
import pytest

from adl_exec.geometry import Pose
from skills.motion.displaced_goal import displace_goal
from skills.motion.kinematics import PandaKinematics
from skills.motion.margin import EscapeMargin, margin_at, shrink
from skills.motion.planner import plan_joint_path
from skills.motion.scene import PlanningScene

BASE = Pose(np.array([0.0, 0.0, 0.6]), np.array([0.0, 0.0, 0.0, 1.0]))
HOME = np.array([0.0, -1.0, 0.0, -2.7, 0.0, 1.75, 0.785])
IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
MARGIN = 0.01


def sphere_at_gap(scene, name, q, centre, radius, gap):
    """A sphere ``gap`` (m) from the nearest robot link at ``q``: moved along the contact
    normal until the measured distance is ``gap``."""
    centre = np.asarray(centre, float)
    for _ in range(4):
        scene.add_sphere(name, centre, radius)
        near = [c for c in scene.closest(q, distance=2.0)]
        link, sd, normal, _ = min(near, key=lambda c: c[1])
        centre = centre + np.asarray(normal) * (sd - gap)
    scene.add_sphere(name, centre, radius)
    return min(c[1] for c in scene.closest(q, distance=2.0))


@pytest.fixture
def scene():
    """The robot on a pedestal whose top is 3 mm below its base, as the worlds mount it."""
    s = PlanningScene(BASE)
    s.add_box("pedestal", Pose(np.array([0.0, 0.0, 0.297]), IDENTITY),
              np.array([0.15, 0.15, 0.3]))
    yield s
    s.close()


def test_the_fixed_base_beside_its_pedestal_is_not_inside_the_margin(scene):
    assert 0 in scene.idx.arm_joints and -1 in scene.idx.static_links
    assert not scene.idx.static_links & set(scene.idx.arm_joints)
    assert scene.is_free(HOME, margin=MARGIN, exact_margin=True)
    assert all(link not in scene.idx.static_links for link, *_ in scene.closest(HOME))
    # a sphere 5 mm from the moving hand is inside the margin
    kin = PandaKinematics(BASE)
    scene.remove("pedestal")
    gap = sphere_at_gap(scene, "near", HOME, kin.fk(HOME)[:3, 3] + [0.3, 0.0, 0.0], 0.02,
                        0.005)
    assert gap == pytest.approx(0.005, abs=1e-3)
    hits = scene.collisions(HOME, margin=MARGIN, exact_margin=True)
    assert hits and hits[0].link not in scene.idx.static_links


def test_escape_margin_ramps_from_zero_at_its_end():
    end = np.zeros(7)
    m = EscapeMargin(MARGIN, (end,), ramp_rad=0.2)
    assert margin_at(m, end) == 0.0
    assert margin_at(m, end + 0.1) == pytest.approx(MARGIN / 2)
    assert margin_at(m, end + np.array([0.5, 0, 0, 0, 0, 0, 0])) == MARGIN
    assert margin_at(EscapeMargin(MARGIN), end) == MARGIN
    assert margin_at(shrink(m, 0.003), end + 0.5) == pytest.approx(0.007)
    assert shrink(0.002, 0.003) == 0.0


def test_a_path_from_inside_the_margin_keeps_it_once_away_from_the_start(scene):
    kin = PandaKinematics(BASE)
    start = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
    goal = np.array([1.2, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
    # a post 4 mm above the hand at the start
    gap = sphere_at_gap(scene, "post", start, kin.fk(start)[:3, 3] + [0.0, 0.0, 0.15], 0.05,
                        0.004)
    assert gap == pytest.approx(0.004, abs=1e-3)
    assert not scene.is_free(start, margin=MARGIN, exact_margin=True)
    assert scene.is_free(start)
    margin = EscapeMargin(MARGIN, (start,))
    res = plan_joint_path(scene, start, goal, kin.lower, kin.upper, margin=margin,
                          exact_margin=True, budget_s=2.0)
    assert res.path is not None, res.reason
    assert scene.first_collision_on_path(res.path, margin=margin, exact_margin=True) is None
    # every configuration past the ramp keeps the whole margin
    far = [q for a, b in zip(res.path[:-1], res.path[1:], strict=True)
           for q in np.linspace(a, b, 20) if np.max(np.abs(q - start)) > margin.ramp_rad]
    assert far and all(scene.is_free(q, margin=MARGIN, exact_margin=True) for q in far)


def test_a_blocked_rest_goal_is_displaced_to_the_nearest_free_configuration(scene):
    kin = PandaKinematics(BASE)
    tcp = kin.fk(HOME)[:3, 3]
    scene.add_sphere("handle", tcp + np.array([0.03, 0.0, 0.0]), 0.03)
    assert not scene.is_free(HOME)
    rng = np.random.default_rng(0)
    moved = displace_goal(scene, HOME, kin.lower, kin.upper, MARGIN, rng)
    assert moved is not None
    assert moved.blocked_by.other == "handle"
    assert scene.is_free(moved.q, margin=MARGIN, exact_margin=True)
    assert 0.0 < moved.offset_rad <= 0.6
    assert moved.offset_rad == pytest.approx(float(np.max(np.abs(moved.q - HOME))))
    # a free goal is not displaced
    scene.remove("handle")
    assert displace_goal(scene, HOME, kin.lower, kin.upper, MARGIN, rng) is None


def test_a_goal_blocked_beyond_reach_of_the_search_is_not_displaced(scene):
    kin = PandaKinematics(BASE)
    scene.add_sphere("boulder", kin.fk(HOME)[:3, 3], 0.6)
    assert displace_goal(scene, HOME, kin.lower, kin.upper, MARGIN,
                         np.random.default_rng(0), max_rad=0.1) is None


def test_a_cartesian_retreat_keeps_the_arm_clear_of_the_mount(scene):
    """check_arm_clearance: the arm (not the hand) keeps 1 cm, or what it starts with."""
    from skills.motion.service import MotionError, MotionService
    from skills.motion.skills import arm_gap, check_arm_clearance

    kin = PandaKinematics(BASE)
    motion = MotionService(kin, scene, 1 / 240)
    q_far = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
    q_low = np.array([0.0, 0.3, 0.0, -2.2, 0.0, 1.9, 0.785])    # the elbow moves forward/down
    path = np.linspace(q_far, q_low, 30)
    link, gap_far = arm_gap(motion, q_far, frozenset())
    assert gap_far > MARGIN, "the arm starts clear of the pedestal"
    check_arm_clearance(motion, path, frozenset(), "retreat")          # nothing near: fine
    # an obstacle 4 mm from the arm at the path's end: refused, naming the link
    elbow = kin.fk(q_low, frame="panda_link4")[:3, 3]
    sphere_at_gap(scene, "post", q_low, elbow + [0.1, 0.0, -0.2], 0.03, 0.004)
    link, gap = arm_gap(motion, q_low, frozenset())
    assert gap == pytest.approx(0.004, abs=1.5e-3) and link not in scene.idx.gripper_links
    with pytest.raises(MotionError, match=r"retreat: robot link \d+ would pass"):
        check_arm_clearance(motion, path, frozenset(), "retreat")
    # starting that near and moving away is allowed: the arm keeps what it starts with
    check_arm_clearance(motion, path[::-1], frozenset(), "retreat")
