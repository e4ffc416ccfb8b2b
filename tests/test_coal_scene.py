"""The coal checker (skills/motion/coal_scene.py) against the pybullet planning scene: the same
verdicts on seeded random configurations (obstacles, self-collision, margins), the same rules
for allowed names, held parts, static links and obstacle edits, and a plan made with coal
that pybullet's dense re-check accepts."""

import numpy as np
import pybullet as p
import pytest

from adl_exec.geometry import Pose
from skills.motion.coal_scene import CoalScene
from skills.motion.kinematics import PandaKinematics
from skills.motion.planner import plan_joint_path, seed_ompl
from skills.motion.scene import PlanningScene

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
BASE = Pose(np.array([0.1, 0.2, 0.6]), np.array([0.0, 0.0, 0.3826834, 0.9238795]))   # 45 deg
HOME = np.array([0.0, -1.0, 0.0, -2.7, 0.0, 1.75, 0.785])
GRAZE_M = 0.003     # m: how far a disagreement may be from the threshold it straddles


def furnish(scene) -> None:
    """Several named obstacles around the robot, one of them rotated, and its pedestal."""
    scene.add_box("door", Pose(np.array([0.7, 0.2, 1.0]), IDENTITY), np.array([0.02, 0.4, 0.5]))
    scene.add_box("table", Pose(np.array([0.5, 0.6, 0.35]),
                                np.array([0.0, 0.0, 0.2588, 0.9659])), np.array([0.2, 0.2, 0.35]))
    scene.add_cylinder("handle:bar", Pose(np.array([0.6, 0.0, 1.0]), IDENTITY), 0.015, 0.3)
    scene.add_sphere("ball", np.array([0.3, -0.3, 1.0]), 0.1)
    scene.add_box("pedestal", Pose(np.array([0.1, 0.2, 0.297]), IDENTITY),
                  np.array([0.15, 0.15, 0.3]))


@pytest.fixture(scope="module")
def scenes():
    pb, cs = PlanningScene(BASE), CoalScene(BASE)
    furnish(pb)
    furnish(cs)
    yield pb, cs
    pb.close()


@pytest.fixture(scope="module")
def configs():
    kin = PandaKinematics(BASE)
    return np.random.default_rng(7).uniform(kin.lower, kin.upper, (1200, 7))


def _nearest_threshold_gap(hits, margin: float) -> float:
    """How far the reported hits are from the threshold they were judged against: 0 (contact),
    ``margin`` or pybullet's few-mm report band, whichever is nearest."""
    return min(min(abs(h.distance), abs(h.distance - margin), max(0.0, h.distance - GRAZE_M))
               for h in hits)


@pytest.mark.parametrize("allowed,margin,exact", [
    (frozenset(), 0.0, False),
    (frozenset({"handle"}), 0.0, False),
    (frozenset(), 0.01, True),
    (frozenset({"handle"}), 0.01, True),
    (frozenset(), 0.005, False),
])
def test_coal_and_pybullet_agree_on_random_configurations(scenes, configs, allowed, margin,
                                                          exact):
    pb, cs = scenes
    a = np.array([pb.is_free(q, allowed, margin, exact) for q in configs])
    b = np.array([cs.is_free(q, allowed, margin, exact) for q in configs])
    assert 0.2 < a.mean() < 0.9          # both verdicts are common in this scene
    assert (a == b).mean() >= 0.995, f"agreement {(a == b).mean():.4f}"
    for k in np.nonzero(a != b)[0]:
        hits = pb.collisions(configs[k], allowed, margin, exact) or \
            cs.collisions(configs[k], allowed, margin, exact)
        assert hits and _nearest_threshold_gap(hits, margin) <= GRAZE_M, [str(h) for h in hits]
    # the hit lists agree with the verdicts
    for q in configs[:150]:
        assert cs.is_free(q, allowed, margin, exact) == (not cs.collisions(q, allowed, margin,
                                                                           exact))


def test_self_collision_is_found_alike():
    pb, cs = PlanningScene(BASE), CoalScene(BASE)
    qs = np.random.default_rng(3).uniform(cs.description.lower, cs.description.upper, (800, 7))
    a = np.array([pb.is_free(q) for q in qs])
    b = np.array([cs.is_free(q) for q in qs])
    pb.close()
    assert (~a).sum() > 40                     # plenty of self-collisions without obstacles
    assert (a == b).mean() >= 0.995
    hit = cs.collisions(qs[int(np.argmin(b))])
    assert hit and all(h.other == "robot" for h in hit)
    names = {cs.link_names[h.link] for h in hit} | {cs.link_names[h.other_link] for h in hit}
    assert names <= set(cs.link_names.values())


def _tcp_world(kin: PandaKinematics, q: np.ndarray) -> np.ndarray:
    return kin.fk(q)[:3, 3]


def test_allowed_names_let_only_the_gripper_touch():
    kin = PandaKinematics(BASE)
    for scene in (PlanningScene(BASE), CoalScene(BASE)):
        scene.add_sphere("handle:bar", _tcp_world(kin, HOME), 0.025)   # between the fingers
        assert not scene.is_free(HOME)
        assert not scene.is_free(HOME, frozenset({"door"}))
        assert scene.is_free(HOME, frozenset({"handle"}))           # the prefix rule
        assert scene.is_free(HOME, frozenset({"handle:bar"}))
        assert scene.is_free(HOME, frozenset({"handle"}), 0.01, True)
        # an arm link touching an allowed obstacle is still a collision
        scene.add_sphere("handle:stem", _link_origin(scene, HOME, "panda_link4"), 0.08)
        hits = scene.collisions(HOME, frozenset({"handle"}))
        assert hits and {h.other.split(" ")[0] for h in hits} == {"handle:stem"}
        scene.close()


def _link_origin(scene, q: np.ndarray, link: str) -> np.ndarray:
    """A link's origin in the world, from a pybullet scene or pinocchio for the coal one."""
    if isinstance(scene, PlanningScene):
        scene.set_arm(q)
        index = {n: i for i, n in scene.link_names.items()}[link]
        return np.array(p.getLinkState(scene.robot, index, computeForwardKinematics=True,
                                       physicsClientId=scene.client)[4])
    import pinocchio as pin
    rob = scene.robot
    pin.framesForwardKinematics(rob.model, scene.data, scene._full_q(q))
    T = scene.base.matrix() @ scene.data.oMf[rob.model.getFrameId(link)].homogeneous
    return T[:3, 3]


def _centre_at_gap(q: np.ndarray, guess: np.ndarray, radius: float, gap: float) -> np.ndarray:
    """A sphere centre ``gap`` (m) from the nearest moving link at ``q``, measured by pybullet
    (moved along the contact normal until the distance is ``gap``)."""
    scene, centre = PlanningScene(BASE), np.asarray(guess, float)
    for _ in range(4):
        scene.add_sphere("probe", centre, radius)
        _, sd, normal, _ = min(scene.closest(q, distance=2.0), key=lambda c: c[1])
        centre = centre + np.asarray(normal) * (sd - gap)
    scene.close()
    return centre


def test_margins_static_links_and_obstacle_edits():
    kin = PandaKinematics(BASE)
    tcp = _tcp_world(kin, HOME)
    ball = _centre_at_gap(HOME, tcp + [0.3, 0.0, 0.0], 0.02, 0.006)
    for scene in (PlanningScene(BASE), CoalScene(BASE)):
        # the pedestal 3 mm below the fixed base: no margin is asked of a static link
        scene.add_box("pedestal", Pose(BASE.position - [0, 0, 0.303], IDENTITY),
                      np.array([0.15, 0.15, 0.3]))
        assert scene.is_free(HOME, margin=0.01, exact_margin=True)
        scene.add_sphere("ball", ball, 0.02)                  # 6 mm from a moving link
        assert scene.is_free(HOME)
        assert scene.is_free(HOME, margin=0.004, exact_margin=True)
        assert not scene.is_free(HOME, margin=0.01, exact_margin=True)
        assert scene.is_free(HOME, margin=0.01)              # a contact test, nearly
        hits = scene.collisions(HOME, margin=0.01, exact_margin=True)
        assert hits and 0.005 < hits[0].distance < 0.007, [str(h) for h in hits]
        scene.move("ball", Pose(tcp, IDENTITY))              # onto the hand
        assert not scene.is_free(HOME)
        assert scene.is_free(HOME, frozenset({"ball"}))      # the gripper may touch it
        scene.remove("ball")
        assert scene.is_free(HOME, margin=0.01, exact_margin=True)
        scene.close()


@pytest.mark.parametrize("kind", ["pybullet", "coal"])
def test_a_held_part_is_checked_against_obstacles_not_the_robot(kind):
    """Both scenes: a held part hitting an obstacle is a collision (pybullet's scene asks a
    distance query, since its contact pass skips pairs of two static bodies), the robot
    holding it is not, and an allowed pair names the part or its object."""
    kin = PandaKinematics(BASE)
    T_tcp_part = np.eye(4)
    T_tcp_part[2, 3] = 0.10                                   # 10 cm beyond the tool frame
    tip = kin.fk(HOME) @ T_tcp_part
    scene = CoalScene(BASE) if kind == "coal" else PlanningScene(BASE)
    scene.attach("spoon:tip", p.GEOM_BOX, [0.01, 0.01, 0.04], T_tcp_part)
    assert scene.is_free(HOME)                                # it overlaps the fingers: fine
    scene.add_sphere("bowl", tip[:3, 3] + tip[:3, 2] * 0.05, 0.02)
    hits = scene.collisions(HOME)
    assert len(hits) == 1 and "held spoon:tip" in hits[0].other
    assert hits[0].distance == pytest.approx(-0.01, abs=1e-4)
    assert scene.is_free(HOME, frozenset({"spoon~bowl"}))
    assert scene.is_free(HOME, frozenset({"spoon:tip~bowl"}))
    assert not scene.is_free(HOME, frozenset({"spoon~cup"}))
    scene.move("bowl", Pose(tip[:3, 3] + tip[:3, 2] * 0.0605, IDENTITY))  # 0.5 mm clear
    assert scene.is_free(HOME)
    if kind == "pybullet":          # coal's reach for a pair follows its shapes' discretisation
        assert not scene.is_free(HOME, margin=0.01)           # within the 1 mm contact reach
    scene.move("bowl", Pose(tip[:3, 3] + tip[:3, 2] * 0.065, IDENTITY))   # 5 mm clear
    assert scene.is_free(HOME, margin=0.01) and scene.is_free(HOME, margin=0.01,
                                                              exact_margin=True)
    scene.detach("spoon")
    scene.move("bowl", Pose(tip[:3, 3] + tip[:3, 2] * 0.05, IDENTITY))
    assert scene.is_free(HOME)
    scene.close()


def test_fingers_follow_the_planning_width():
    kin = PandaKinematics(BASE)
    tcp = _tcp_world(kin, HOME)
    for scene in (PlanningScene(BASE), CoalScene(BASE)):
        scene.add_sphere("pin", tcp, 0.012)                   # between the pads at 4 cm
        assert scene.is_free(HOME)
        scene.set_fingers(0.0)                                # closed onto it
        assert not scene.is_free(HOME)
        scene.close()


def test_a_coal_plan_passes_the_pybullet_dense_recheck():
    seed_ompl(0)
    kin = PandaKinematics(BASE)
    cs, pb = CoalScene(BASE), PlanningScene(BASE)
    start = np.array([-1.2, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785])
    goal = np.array([1.2, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785])
    for s in (cs, pb):                                        # a wall between start and goal
        s.add_box("wall", Pose(BASE.position + [0.5, 0.0, 0.3], IDENTITY),
                  np.array([0.05, 0.05, 0.5]))
        assert s.first_collision_on_path(np.array([start, goal])) is not None
    res = plan_joint_path(cs, start, goal, kin.lower, kin.upper, margin=0.01, exact_margin=True,
                          budget_s=10.0)
    assert res.path is not None, res.reason
    assert res.checks > 50
    assert pb.first_collision_on_path(res.path) is None
    assert pb.first_collision_on_path(res.path, margin=0.008, exact_margin=True) is None
    pb.close()


def test_a_mirror_follows_the_planning_scene(configs):
    from skills.motion.coal_sync import mirror

    pb, cs = PlanningScene(BASE), CoalScene(BASE)
    furnish(pb)
    T_tcp_part = np.eye(4)
    T_tcp_part[2, 3] = 0.1
    pb.attach("spoon:tip", p.GEOM_BOX, [0.01, 0.01, 0.04], T_tcp_part)
    pb.attach("spoon:handle", p.GEOM_CYLINDER, [0.008, 0.12], np.eye(4))
    pb.set_fingers(0.01)
    mirror(cs, pb)
    assert set(cs.obstacles) == set(pb.obstacles)
    assert cs.attached["spoon:tip"][1] == pytest.approx([0.01, 0.01, 0.04])
    assert cs.attached["spoon:handle"][1] == pytest.approx([0.008, 0.12])
    qs = configs[:300]
    agree = np.mean([pb.is_free(q) == cs.is_free(q) for q in qs])
    assert agree >= 0.99
    held = [q for q in qs if any("held" in h.other for h in cs.collisions(q))]
    seen = [any("held" in h.other for h in pb.collisions(q)) for q in held]
    assert len(held) >= 10 and np.mean(seen) >= 0.95    # a few touch at 0.0 mm in coal
    # edits: one obstacle moved, one removed, one added, the held parts let go
    pb.move("ball", Pose(np.array([0.3, 0.3, 1.4]), IDENTITY))
    pb.remove("door")
    pb.add_box("shelf", Pose(np.array([0.2, -0.5, 1.0]), IDENTITY), np.array([0.3, 0.1, 0.3]))
    pb.detach("spoon")
    pb.set_fingers(0.04)
    mirror(cs, pb)
    assert set(cs.obstacles) == set(pb.obstacles) and not cs.attached
    assert cs.pose_of("ball").position == pytest.approx([0.3, 0.3, 1.4])
    a = np.array([pb.is_free(q) for q in qs])
    b = np.array([cs.is_free(q) for q in qs])
    assert (a == b).mean() >= 0.995
    # the base drives 0.3 m and turns (a wheelchair-mounted arm): the mirror follows.  Compared
    # with a scene loaded at the new base: PlanningScene.set_base puts pybullet's base
    # inertial frame (5 cm above the Panda's link0 frame) at the pose, so the moved pybullet
    # robot stands 5 cm low (reported to the scene's owner)
    new = Pose(BASE.position + [0.0, 0.3, 0.0], np.array([0.0, 0.0, 0.7071068, 0.7071068]))
    pb.set_base(new)
    mirror(cs, pb)
    fresh = PlanningScene(new)
    for name, (kind, dims, pose) in pb._shapes.items():
        if kind == p.GEOM_BOX:
            fresh.add_box(name, pose, np.array(dims))
        elif kind == p.GEOM_CYLINDER:
            fresh.add_cylinder(name, pose, dims[0], dims[1])
        else:
            fresh.add_sphere(name, pose.position, dims[0])
    a = np.array([fresh.is_free(q) for q in qs])
    b = np.array([cs.is_free(q) for q in qs])
    assert (a == b).mean() >= 0.995
    fresh.close()
    pb.close()


def test_the_jaco2_is_checked_alike():
    """Another description (derived URDF, revolute fingers, six joints)."""
    from skills.robots import load

    jaco = load("kinova_jaco2")
    pb, cs = PlanningScene(BASE, description=jaco), CoalScene(BASE, description=jaco)
    furnish(pb)
    furnish(cs)
    qs = np.random.default_rng(11).uniform(jaco.lower, jaco.upper, (400, jaco.dof))
    a = np.array([pb.is_free(q) for q in qs])
    b = np.array([cs.is_free(q) for q in qs])
    pb.close()
    assert 0.1 < a.mean() < 0.95
    assert (a == b).mean() >= 0.99, f"agreement {(a == b).mean():.4f}"
