"""Feeding-world perception on the simulator: the mouth, food on the held spoon, the spoon.

Ground truth (``backend.feeding``) is read here only, never by the skills.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest
import yaml
from scipy.spatial.transform import Rotation
from sim_helpers import ROOT, make_backend, run_skill

from adl_exec.skill import Status
from skills.feeding.held import RefineHeldSpoon
from skills.feeding.look import LookAtScoop
from skills.motion.values import HeldObject
from skills.perception.food import MIN_POINTS, IsFoodOnSpoon
from skills.perception.mouth import DetectMouth
from skills.perception.spoon import DetectSpoonInBowl
from skills.perception.types import FoodCheck, MouthEstimate
from skills.sim.feeding import spoon_end_offset
from skills.spoon_model import HANDLE_RISE, SCOOP_LEN


def feeding_world() -> dict:
    return yaml.safe_load((ROOT / "worlds" / "feeding.yaml").read_text())


def _deg(a, b) -> float:
    return math.degrees(math.acos(float(np.clip(np.dot(a, b), -1.0, 1.0))))


# ------------------------------------------------------------------------------------ mouth
@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_mouth_within_1cm_and_10deg(seed):
    world = feeding_world()
    backend, ctx = make_backend(seed, world)
    try:
        ctx.camera.point_at(ctx.camera.views()["user"])
        res = run_skill(DetectMouth, ctx)
        assert res.status is Status.SUCCESS, res.reason
        m = res.outputs["mouth"]
        assert isinstance(m, MouthEstimate)
        user = backend.feeding.user
        assert np.linalg.norm(m.position - user["mouth"]) < 0.01, m.to_log()
        assert _deg(m.face_dir, user["face_dir"]) < 10.0, m.to_log()
        assert abs(m.face_dir[2]) < 1e-9 and abs(np.linalg.norm(m.face_dir) - 1) < 1e-9
        assert np.linalg.norm(m.head_centre - backend.feeding.spec.head_centre) < 0.01
        assert 0 < m.confidence <= 1 and len(m.to_log()["position"]) == 3
    finally:
        backend.close()


def test_mouth_not_in_view_fails_with_reason():
    world = feeding_world()
    backend, ctx = make_backend(0, world)
    try:
        ctx.camera.point_at(ctx.camera.views()["table"])  # the user is out of view
        res = run_skill(DetectMouth, ctx)
        # the table view holds red things (the marker's cap) next to the wooden table's
        # skin-like colour: no lips, or no head (flat points) behind a red blob
        assert res.status is Status.FAILURE, res.reason
        assert "no lips in view" in res.reason or "no head" in res.reason, res.reason
    finally:
        backend.close()


# ------------------------------------------------------------------------------------- food
@pytest.fixture(scope="module")
def spoon_over_bowl():
    """Seed 0, the spoon held level (a fixed constraint, no robot) 6 cm above the bowl's rim,
    in the table view; the perfect hand-spoon estimate for the robot's current TCP."""
    world = feeding_world()
    backend, ctx = make_backend(0, world)
    fd = backend.feeding
    c = fd.bowl["centre"]
    pos = np.array([c[0], c[1], c[2] + fd.bowl["height"] + 0.06])
    q = p.getQuaternionFromEuler([0.0, 0.0, math.pi / 2])  # handle along +y, across the view
    body = fd.spoon["body"]
    p.resetBasePositionAndOrientation(body, pos.tolist(), q, physicsClientId=backend.client)
    p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pos.tolist(),
                       childFrameOrientation=q, physicsClientId=backend.client)
    backend.advance(0.2)
    yield backend, ctx
    backend.close()


def spoon_frame(backend) -> np.ndarray:
    """The spoon frame (the URDF's ``tip`` link frame).  ``feeding.spoon_frame()`` returns
    pybullet's base pose, which is the base's INERTIAL frame; it is corrected here by the
    inertial offset (zero in the current URDF, whose ``tip`` inertial origin is the link's)."""
    T = backend.feeding.spoon_frame()
    pos, orn = p.getDynamicsInfo(backend.feeding.spoon["body"], -1,
                                 physicsClientId=backend.client)[3:5]
    Ti = np.eye(4)
    Ti[:3, :3] = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
    Ti[:3, 3] = pos
    return T @ np.linalg.inv(Ti)


def _held(backend, err=(0.0, 0.0, 0.0), tilt=(0.0, 0.0)) -> HeldObject:
    """The hand-spoon estimate off by ``err`` (m, along the spoon's x, y, z: x along the
    handle) and tilted by ``tilt`` (rad about the spoon's x and y)."""
    T = spoon_frame(backend)
    T[:3, 3] += T[:3, :3] @ np.asarray(err, float)
    T[:3, :3] = T[:3, :3] @ Rotation.from_rotvec([tilt[0], tilt[1], 0.0]).as_matrix()
    return HeldObject("spoon", np.linalg.inv(backend.robot.tcp_pose()) @ T)


def _put_food(backend, n: int, at: str = "centre") -> None:
    """``n`` pieces on the scoop: in a row along it through the centre, (``at="back"``) side
    by side against the back rim, where food slides when the spoon tilts back, or
    (``at="layer"``) in two rows covering the floor, which then is not seen."""
    fd = backend.feeding
    T = spoon_frame(backend)
    r = fd.spec.food_radius
    for k, b in enumerate(fd.food[:n]):
        if at == "back":
            local = np.array([SCOOP_LEN / 2 - r - 0.001, (k - (n - 1) / 2) * 2.2 * r,
                              r + 0.002])
        elif at == "layer":   # one layer covering the floor: 2 rows across, side by side
            local = np.array([(k // 2 - (n // 2 - 1) / 2) * 2.05 * r, (k % 2 - 0.5) * 2.3 * r,
                              r + 0.002])
        else:
            local = np.array([(k - (n - 1) / 2) * 2.2 * r, 0.0, r + 0.002])
        p.resetBasePositionAndOrientation(b, (T[:3, :3] @ local + T[:3, 3]).tolist(),
                                          [0, 0, 0, 1], physicsClientId=backend.client)
        p.resetBaseVelocity(b, [0, 0, 0], [0, 0, 0], physicsClientId=backend.client)
    backend.advance(0.5)


def _clear_food(backend) -> None:
    fd = backend.feeding
    for k, b in enumerate(fd.food[:8]):  # back into the bowl, on top of the heap
        c = fd.bowl["centre"]
        p.resetBasePositionAndOrientation(
            b, [c[0] + 0.02 * (k % 4 - 1.5), c[1] + 0.02 * (k // 4 - 0.5), c[2] + 0.05],
            [0, 0, 0, 1], physicsClientId=backend.client)
    backend.advance(0.5)


# hand-spoon estimate errors (m, spoon axes): the grasp slides the spoon up to ~9 mm along the
# handle (x) and tilts it a few degrees
HAND_SPOON_ERRORS = [((0, 0, 0), (0, 0)), ((0.005, 0, 0), (0, 0)), ((-0.005, 0, 0), (0, 0)),
                     ((0.009, 0, 0), (0, 0)), ((-0.009, 0, 0), (0, 0)), ((0.012, 0, 0), (0, 0)),
                     ((-0.012, 0, 0), (0, 0)), ((0, 0.005, 0), (0, 0)), ((0, -0.005, 0), (0, 0)),
                     ((0, 0, 0.005), (0, 0)), ((0, 0, -0.005), (0, 0)),
                     ((0.009, 0, 0), (0.07, 0)), ((-0.009, 0, 0), (-0.07, 0)),
                     ((0.009, 0, 0), (0, 0.07)), ((-0.009, 0, 0), (0, -0.07)),
                     ((0.009, 0.005, 0), (0, 0)),
                     # seed 232's (the box missed 6 pieces: 0 points)
                     ((-0.0065, 0.0037, -0.002), (0.04, 0.04))]


@pytest.mark.parametrize("pieces, at", [(1, "centre"), (3, "centre"), (2, "back")])
def test_food_on_spoon_found(spoon_over_bowl, pieces, at):
    """Found under every hand-spoon error, and the scoop located in the data: the shift the
    check finds undoes the error along the handle to within 3 mm."""
    backend, ctx = spoon_over_bowl
    _put_food(backend, pieces, at)
    assert int(backend.feeding.on_spoon().sum()) == pieces
    for err, tilt in HAND_SPOON_ERRORS:
        res = run_skill(IsFoodOnSpoon, ctx, held=_held(backend, err, tilt))
        assert res.status is Status.SUCCESS, (err, res.reason)
        chk = res.outputs["check"]
        assert isinstance(chk, FoodCheck) and chk.has_food and chk.n_points >= MIN_POINTS
        assert chk.est_pieces >= 1 and 3 < chk.height_mm < 25, chk.to_log()
        assert abs(chk.shift_mm[0] + 1000 * err[0]) < 3.0, (err, chk.to_log())
    _clear_food(backend)


@pytest.mark.parametrize("err", [e for e in HAND_SPOON_ERRORS if e[0][2] <= 0])
def test_one_layer_of_food_hiding_the_floor_is_found(spoon_over_bowl, err):
    """8 pieces in two rows cover the floor (seed 232's bite 2: 9 pieces read as 0 points).
    Known limit: with the floor hidden the offset along the normal is not measured, so a spoon
    sitting 5 mm lower in the hand than estimated (err z > 0) still hides such a layer."""
    backend, ctx = spoon_over_bowl
    if int(backend.feeding.on_spoon().sum()) != 8:
        _clear_food(backend)
        _put_food(backend, 8, "layer")
    assert int(backend.feeding.on_spoon().sum()) == 8
    res = run_skill(IsFoodOnSpoon, ctx, held=_held(backend, *err))
    assert res.status is Status.SUCCESS, (err, res.reason)
    assert res.outputs["check"].est_pieces >= 2, res.outputs["check"].to_log()


def test_empty_spoon_fails_with_reason(spoon_over_bowl):
    backend, ctx = spoon_over_bowl
    _clear_food(backend)
    assert int(backend.feeding.on_spoon().sum()) == 0
    for err, tilt in HAND_SPOON_ERRORS:
        res = run_skill(IsFoodOnSpoon, ctx, held=_held(backend, err, tilt))
        assert res.status is Status.FAILURE, (err, res.info)
        assert res.reason.startswith("the spoon is empty ("), res.reason


@pytest.mark.parametrize("err", [(0.009, 0.0, 0.005), (-0.009, 0.004, -0.004)])
def test_refine_locates_the_spoon_in_the_hand(spoon_over_bowl, err):
    """On a scoop whose floor is seen, refineHeldSpoon gives a new hand-spoon estimate on the
    spoon (the later scoops need it within a few mm along the normal): from 9 mm along the
    handle and 4-5 mm along the normal off, to within 2.5 mm on each axis; the estimate it was
    given is left as it was, and the check itself changes nothing."""
    backend, ctx = spoon_over_bowl
    _clear_food(backend)
    held = _held(backend, err)
    before = held.T_tcp_obj.copy()
    res = run_skill(IsFoodOnSpoon, ctx, held=held)
    assert res.status is Status.FAILURE and res.info["check"]["floor_seen"], res.info
    assert np.array_equal(held.T_tcp_obj, before) and not held.located
    res = run_skill(RefineHeldSpoon, ctx, held=held)
    assert res.status is Status.SUCCESS and "located in the hand" in res.reason, res.reason
    refined = res.outputs["refined"]
    assert refined is not held and refined.located
    assert np.array_equal(held.T_tcp_obj, before) and not held.located
    T_true = spoon_frame(backend)
    off = T_true[:3, :3].T @ (refined.frame_at(backend.robot.tcp_pose())[:3, 3] - T_true[:3, 3])
    assert np.all(np.abs(off) < 0.0025), (err, np.round(off * 1000, 1).tolist())
    assert ctx.world_model.get("held") is refined


def test_refine_keeps_the_estimate_when_food_hides_the_floor(spoon_over_bowl):
    """A heaped scoop (one layer covering the floor) measures only food tops: the estimate is
    kept, unlocated, and said so."""
    backend, ctx = spoon_over_bowl
    _clear_food(backend)
    _put_food(backend, 8, "layer")
    held = _held(backend, (0.009, 0.0, 0.0))
    res = run_skill(RefineHeldSpoon, ctx, held=held)
    assert res.status is Status.SUCCESS and res.outputs["refined"] is held, res.reason
    assert "estimate kept" in res.reason and not held.located
    _clear_food(backend)


def test_the_check_moves_no_camera_and_look_at_scoop_finds_a_view(spoon_over_bowl):
    """isFoodOnSpoon judges one frame from where the camera points: with the camera turned to
    the user, the scoop is out of its view and the camera stays there.  lookAtScoop then
    points it from a view that sees the scoop, and the check finds the food."""
    backend, ctx = spoon_over_bowl
    _clear_food(backend)
    _put_food(backend, 3, "centre")
    camera = ctx.camera
    camera.point_at(camera.views()["user"])
    at_user = camera.current_view()
    held = _held(backend)
    res = run_skill(IsFoodOnSpoon, ctx, held=held)
    assert res.status is Status.FAILURE and "not in the camera's view" in res.reason, res.reason
    assert camera.current_view() == at_user
    res = run_skill(LookAtScoop, ctx, held=held)
    assert res.status is Status.SUCCESS and res.info["view"] not in (None, "current"), res.info
    assert camera.current_view() == camera.views()[res.info["view"]]
    res = run_skill(IsFoodOnSpoon, ctx, held=held)
    assert res.status is Status.SUCCESS and res.outputs["check"].est_pieces >= 1, res.reason
    camera.point_at(camera.views()["table"])
    _clear_food(backend)


def test_scoop_out_of_view_fails(spoon_over_bowl):
    backend, ctx = spoon_over_bowl
    held = _held(backend, (0.0, 0.0, 1.0))  # a metre up: above the camera's view
    res = run_skill(IsFoodOnSpoon, ctx, held=held)
    assert res.status is Status.FAILURE and "not in the camera's view" in res.reason


# ------------------------------------------------------------------------------------ spoon
@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 2, 15])
def test_spoon_in_feeding_bowl(seed):
    """The spoon in the bowl, food poured over it (benchmarks/feeding_perception.py scores seeds
    0..29): the handle's free end on its axis within 1 cm, the axis (scoop -> end) within 5
    degrees, the rim circle within 1 cm, the grasp approach level."""
    backend, ctx = make_backend(seed, feeding_world())
    try:
        res = run_skill(DetectSpoonInBowl, ctx)
        assert res.status is Status.SUCCESS, res.reason
        T = spoon_frame(backend)
        fd = backend.feeding
        end = (T[:3, 3] + T[:3, 0] * spoon_end_offset(fd.spec.spoon_handle_length)
               + T[:3, 2] * HANDLE_RISE)  # the free end on the handle's axis
        s, bowl = res.outputs["spoon"], res.outputs["bowl"]
        assert np.linalg.norm(s.end - end) < 0.01, s.to_log()
        assert _deg(s.axis, T[:3, 0]) < 5.0, s.to_log()
        assert abs(s.approach[2]) < 0.02 and abs(s.approach @ s.axis) < 0.05
        assert np.linalg.norm((bowl.centre - fd.bowl["centre"])[:2]) < 0.01, bowl.to_log()
        assert abs(bowl.radius - fd.bowl["radius"]) < 0.01, bowl.to_log()
    finally:
        backend.close()


def test_head_relief_tells_a_face_from_a_flat_skin_coloured_surface():
    from skills.perception.mouth import MouthParams, _relief

    rng = np.random.default_rng(4)
    flat = np.column_stack([rng.uniform(-0.1, 0.1, (500, 2)), rng.normal(0, 0.001, 500)])
    d = rng.normal(size=(500, 3))
    d[:, 0] = -np.abs(d[:, 0])            # the half of a 9 cm head that faces the camera
    head = 0.09 * d / np.linalg.norm(d, axis=1, keepdims=True)
    limit = MouthParams().min_head_relief_m
    assert _relief(flat) < limit / 4 and _relief(head) > 2 * limit
