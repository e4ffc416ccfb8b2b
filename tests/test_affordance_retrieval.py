"""Retrieval, transfer and lifting of the affordance memory (issue 17) on synthetic images.

Every image is rendered here from seeded noise and known transforms, so each expected answer
(the matching pixel, the plane's normal, the demo that is oriented like the observation) is
known exactly, independently of the code under test.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import pytest

from skills.affordance.features import ExtractorUnavailable, extractor, feature_map
from skills.affordance.image import ObjectImage, crop, project
from skills.affordance.lifting import lift
from skills.affordance.retrieval import (
    FeatureCache,
    NoTaskMatch,
    imd,
    keyword_task,
    match_task,
    retrieve,
)
from skills.affordance.transfer import match_pixel, ransac_line, transfer, transfer_images
from skills.perception.frame import RGBDFrame, camera_rays, look_at_pose

CANVAS = 160


def _texture(seed: int, size: int = CANVAS) -> np.ndarray:
    """Smooth seeded colour noise (uint8 RGB)."""
    rng = np.random.default_rng(seed)
    t = cv2.resize(rng.random((12, 12, 3)).astype(np.float32), (size, size),
                   interpolation=cv2.INTER_CUBIC)
    return (np.clip(t, 0, 1) * 200 + 30).astype(np.uint8)


def _base(seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """An asymmetric object (a slanted pentagon with a dark bar, a 'handle', and a notch) on
    a grey noisy background: (rgb, mask) on a CANVAS-px square."""
    rng = np.random.default_rng(100 + seed)
    bg = (rng.normal(120, 6, (CANVAS, CANVAS, 3))).clip(0, 255).astype(np.uint8)
    poly = np.array([[40, 40], [120, 50], [128, 110], [70, 122], [36, 92]], np.int32)
    mask = np.zeros((CANVAS, CANVAS), np.uint8)
    cv2.fillPoly(mask, [poly], 1)
    rgb = np.where(mask[:, :, None] > 0, _texture(seed), bg)
    cv2.line(rgb, (60, 70), (100, 78), (20, 20, 20), 5)
    cv2.circle(rgb, (52, 100), 6, (230, 230, 40), -1)
    return rgb, mask > 0


def _warp(rgb: np.ndarray, mask: np.ndarray, W: np.ndarray, seed: int = 7
          ) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    bg = (rng.normal(120, 6, rgb.shape)).clip(0, 255).astype(np.uint8)
    out = cv2.warpAffine(rgb, W, (CANVAS, CANVAS), flags=cv2.INTER_LINEAR)
    m = cv2.warpAffine(mask.astype(np.uint8), W, (CANVAS, CANVAS),
                       flags=cv2.INTER_NEAREST) > 0
    return np.where(m[:, :, None], out, bg), m


def _similarity(angle_deg: float = 0.0, scale: float = 1.0, shift=(0.0, 0.0),
                mirror: bool = False) -> np.ndarray:
    W = cv2.getRotationMatrix2D((CANVAS / 2, CANVAS / 2), angle_deg, scale)
    if mirror:
        F = np.array([[-1.0, 0, CANVAS - 1], [0, 1, 0], [0, 0, 1]])
        W = W @ F
    W[:, 2] += shift
    return W


def _frame(rgb: np.ndarray) -> RGBDFrame:
    K = np.array([[200.0, 0, CANVAS / 2], [0, 200.0, CANVAS / 2], [0, 0, 1]])
    return RGBDFrame(rgb=rgb, depth=np.full(rgb.shape[:2], 1.0, np.float32), K=K,
                     T_world_cam=np.eye(4))


def _object(W: np.ndarray | None = None, seed: int = 1) -> tuple[ObjectImage, np.ndarray]:
    """The base object warped by W (2x3), cropped: (image, W)."""
    rgb, mask = _base(seed)
    W = np.asarray(W if W is not None else _similarity(), float)
    rgb, mask = _warp(rgb, mask, W)
    return crop(_frame(rgb), mask), W


def _map(W: np.ndarray, src: ObjectImage, tgt: ObjectImage, px: np.ndarray) -> np.ndarray:
    """Ground truth: a source crop pixel of the base-warped-by-Ws image is not needed here;
    the source is the unwarped base, so canvas = px + origin, then W, minus the target's."""
    p = np.asarray(px, float) + src.origin_px
    q = W[:, :2] @ p + W[:, 2]
    return q - np.asarray(tgt.origin_px, float)


@dataclass
class _Demo:
    task: str
    image: ObjectImage


# -- IMD -----------------------------------------------------------------------------------------

def test_imd_of_an_image_to_itself_is_zero_and_grows_with_rotation_and_shift():
    """The target side is sampled twice as densely (``fine``), its points include the
    source's: an image against itself is 0.  IMD matches each cell to its nearest feature
    wherever it is, so a shift only resamples (small); a rotation changes the features."""
    ex = extractor()
    base, _ = _object()
    f0 = feature_map(ex, base)
    fine = feature_map(ex, base, fine=True)
    np.testing.assert_array_equal(fine.F[::2, ::2], f0.F)          # the coarse points among
    np.testing.assert_allclose(fine.px_of(np.array([4.0, 6.0])), f0.px_of(np.array([2.0, 3.0])))
    s0, m0 = imd(f0, fine)
    assert s0 == pytest.approx(0.0, abs=1e-4) and m0 == pytest.approx(0.0, abs=1e-6)
    rot = [imd(f0, feature_map(ex, _object(_similarity(a))[0], fine=True))[1]
           for a in (5, 10, 30)]
    assert 0.05 < rot[0] < rot[1] < rot[2], rot
    shifted = imd(f0, feature_map(ex, _object(_similarity(shift=(2.5, 1.5)))[0], fine=True))[1]
    assert 1e-3 < shifted < rot[0], (shifted, rot)


# -- retrieval -----------------------------------------------------------------------------------

def test_geometric_stage_prefers_the_demo_oriented_like_the_observation():
    same, _ = _object(_similarity(angle_deg=4, scale=0.9, shift=(3, -2)))
    mirrored, _ = _object(_similarity(angle_deg=4, scale=0.9, shift=(3, -2), mirror=True))
    other_task, _ = _object(_similarity(angle_deg=0))
    obs, _ = _object(_similarity(angle_deg=-3, scale=1.1, shift=(-4, 5)), seed=1)
    demos = [_Demo("open the drawer", mirrored), _Demo("close the drawer", other_task),
             _Demo("open the drawer", same)]
    r = retrieve("open the drawer", obs, demos)
    assert r.task_survivors == [0, 2]
    assert r.index == 2, (r.imd_sum, r.imd_mean)
    assert r.imd_sum[2] < r.imd_sum[0]
    assert set(r.timings_ms) >= {"task", "features", "semantic", "geometric", "total"}


def _drawer(w: int, h: int, colour, seed: int) -> ObjectImage:
    rng = np.random.default_rng(seed)
    rgb = (rng.normal(120, 5, (CANVAS, CANVAS, 3))).clip(0, 255).astype(np.uint8)
    mask = np.zeros((CANVAS, CANVAS), bool)
    x0, y0 = (CANVAS - w) // 2, (CANVAS - h) // 2
    mask[y0:y0 + h, x0:x0 + w] = True
    rgb[mask] = colour
    cv2.rectangle(rgb, (x0 + 4, y0 + 4), (x0 + w - 5, y0 + h - 5), (40, 25, 10), 1)
    cv2.line(rgb, (CANVAS // 2 - 15, CANVAS // 2), (CANVAS // 2 + 15, CANVAS // 2),
             (200, 200, 200), 4)
    return crop(_frame(rgb), mask)


def _bowl(seed: int) -> ObjectImage:
    rng = np.random.default_rng(seed)
    rgb = (rng.normal(120, 5, (CANVAS, CANVAS, 3))).clip(0, 255).astype(np.uint8)
    mask = np.zeros((CANVAS, CANVAS), np.uint8)
    cv2.ellipse(mask, (80, 80), (55, 35), 0, 0, 360, 1, -1)
    yy, xx = np.mgrid[:CANVAS, :CANVAS]
    shade = (235 - 0.8 * np.hypot(xx - 80, yy - 70)).clip(0, 255)
    rgb[mask > 0] = np.stack([shade, shade, 0.95 * shade], -1)[mask > 0].astype(np.uint8)
    return crop(_frame(rgb), mask > 0)


def test_semantic_stage_keeps_the_drawer_image_over_a_bowl_image():
    obs = _drawer(110, 50, (150, 90, 40), seed=3)
    demos = [_Demo("open the drawer", _bowl(4)),
             _Demo("open the drawer", _drawer(96, 44, (140, 85, 45), seed=5))]
    r = retrieve("open the drawer", obs, demos, k=1)
    assert r.semantic_scores[1] > r.semantic_scores[0], r.semantic_scores
    assert r.semantic_survivors == [1] and r.index == 1
    r_sem = retrieve("open the drawer", obs, demos, geometric=False)
    assert r_sem.index == 1 and r_sem.mode == "semantic" and not r_sem.imd_sum


def test_random_baseline_is_seeded_and_stays_within_the_task():
    img = _drawer(100, 50, (150, 90, 40), seed=3)
    demos = [_Demo("open the drawer" if i % 2 else "close the drawer", img) for i in range(10)]
    a = [retrieve("open the drawer", img, demos, mode="random",
                  rng=np.random.default_rng(5)).index for _ in range(3)]
    assert len(set(a)) == 1 and a[0] % 2 == 1
    picks = {retrieve("open the drawer", img, demos, mode="random", rng=rng).index
             for rng in [np.random.default_rng(s) for s in range(20)]}
    assert picks <= {1, 3, 5, 7, 9} and len(picks) > 1


def test_keyword_task_match(monkeypatch):
    monkeypatch.setenv("ADL_TASK_MATCH", "keyword")
    tasks = ["open the drawer", "close the drawer", "open the refrigerator", "pickup the mug"]
    name, scores, keep = match_task("open the bottom drawer", tasks)
    assert name == "keyword" and keep == {"open the drawer"}
    assert scores["open the drawer"] > scores["close the drawer"]
    assert match_task("Shut the drawers", tasks)[2] == {"close the drawer"}
    assert match_task("pull the fridge open", tasks)[2] == {"open the refrigerator"}
    assert match_task("pick up a cup", tasks)[2] == {"pickup the mug"}
    assert keyword_task("open the drawer", "open the cabinet") < 0.9
    img = _drawer(100, 50, (150, 90, 40), seed=3)
    with pytest.raises(NoTaskMatch, match="pour the water"):
        retrieve("pour the water", img, [_Demo(t, img) for t in tasks])


def test_weighted_extractors_fail_clearly_without_weights(monkeypatch):
    monkeypatch.delenv("ADL_DINOV2_DIR", raising=False)
    with pytest.raises(ExtractorUnavailable, match="ADL_DINOV2_DIR"):
        extractor("dinov2")
    with pytest.raises(ExtractorUnavailable, match="not found at /nonexistent"):
        extractor("clip", path="/nonexistent/clip.bin")
    with pytest.raises(ValueError, match="unknown feature extractor"):
        extractor("sift")


def test_feature_cache_computes_each_image_once():
    cache = FeatureCache()
    img = _drawer(100, 50, (150, 90, 40), seed=3)
    assert cache.get(img) is cache.get(img)
    assert cache.get(_drawer(100, 50, (150, 90, 40), seed=3)) is not cache.get(img)


# -- correspondence and transfer -----------------------------------------------------------------

def test_correspondence_maps_marked_pixels_of_a_shifted_scaled_image_within_two_cells():
    ex = extractor()
    src, _ = _object()
    tgt, W = _object(_similarity(angle_deg=0, scale=1.2, shift=(6.0, -4.0)))
    fs, ft = feature_map(ex, src), feature_map(ex, tgt, fine=True)
    cell = float(np.mean(ft.cell_px))
    handle = np.array([80.0, 74.0]) - src.origin_px           # on the dark bar
    knob = np.array([52.0, 100.0]) - src.origin_px            # the yellow dot
    for px in (handle, knob):
        m = match_pixel(fs, ft, px)
        err = np.linalg.norm(m.px - _map(W, src, tgt, px))
        assert err < 2 * cell, (px, m, err, cell)
        assert 0.0 <= m.confidence <= 1.0
    rng = np.random.default_rng(0)
    inner = cv2.erode(src.mask.astype(np.uint8), np.ones((9, 9), np.uint8)) > 0
    vs, us = np.nonzero(inner)
    pick = rng.choice(len(us), 20, replace=False)
    errs = [np.linalg.norm(match_pixel(fs, ft, np.array([us[i], vs[i]], float)).px
                           - _map(W, src, tgt, np.array([us[i], vs[i]], float)))
            for i in pick]
    assert np.median(errs) < 2 * cell, (np.round(errs, 1), cell)


def test_ransac_line_ignores_outliers_and_follows_the_order():
    rng = np.random.default_rng(3)
    t = np.linspace(0, 40, 14)
    d = np.array([np.cos(0.5), np.sin(0.5)])
    P = np.array([10.0, 20.0]) + t[:, None] * d + rng.normal(0, 0.3, (14, 2))
    out = [2, 7, 11]
    P[out] += rng.uniform(15, 30, (3, 2)) * [1, -1]
    _, u, inl = ransac_line(P, threshold=1.5)
    assert np.degrees(np.arccos(np.clip(u @ d, -1, 1))) < 2.0, u
    assert not inl[out].any() and inl.sum() == 11
    _, u_rev, _ = ransac_line(P[::-1], threshold=1.5)
    assert u_rev @ d < -0.99


def test_transfer_moves_contact_and_direction_with_the_object():
    ex = extractor()
    src, _ = _object()
    tgt, W = _object(_similarity(angle_deg=0, scale=1.15, shift=(-5.0, 3.0)))
    fs, ft = feature_map(ex, src), feature_map(ex, tgt, fine=True)
    o = np.asarray(src.origin_px, float)
    contact = np.array([64.0, 71.0]) - o
    traj = contact + np.array([[6.0, 1.2], [12, 2.4], [18, 3.6], [24, 4.8], [120, 0]])
    d_src = np.array([1.0, 0.2]) / np.hypot(1.0, 0.2)
    tr = transfer(fs, ft, contact, traj, d_src)
    cell = float(np.mean(ft.cell_px))
    assert np.linalg.norm(tr.contact.px - _map(W, src, tgt, contact)) < 2 * cell
    assert tr.trajectory_how[-1] == "similarity"        # off the object: the local transform
    d_true = W[:, :2] @ d_src
    d_true /= np.linalg.norm(d_true)
    assert np.degrees(np.arccos(np.clip(tr.direction_px @ d_true, -1, 1))) < 15.0, tr


# -- lifting -------------------------------------------------------------------------------------

def _box_view(noise_m: float = 0.0005, seed: int = 0) -> ObjectImage:
    """A camera looking at a box's front face (the plane x = 0, normal +x) and its top
    (z = 0.6, normal +z), ray-cast: the crop of the box."""
    H = W = 240
    K = np.array([[260.0, 0, W / 2], [0, 260.0, H / 2], [0, 0, 1]])
    T = look_at_pose([1.0, 0.35, 1.0], [0.0, 0.0, 0.42])
    rays = camera_rays(K, H, W) @ T[:3, :3].T                    # world direction, z_cam = 1
    e = T[:3, 3]
    depth = np.full((H, W), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        tA = (0.0 - e[0]) / rays[:, :, 0]
        pA = e + tA[:, :, None] * rays
        okA = (tA > 0) & (np.abs(pA[:, :, 1]) < 0.2) & (pA[:, :, 2] > 0.2) & (pA[:, :, 2] < 0.6)
        tB = (0.6 - e[2]) / rays[:, :, 2]
        pB = e + tB[:, :, None] * rays
        okB = (tB > 0) & (np.abs(pB[:, :, 1]) < 0.2) & (pB[:, :, 0] < 0) & (pB[:, :, 0] > -0.3)
    depth[okA] = tA[okA]
    nearer = okB & (~okA | (tB < tA))
    depth[nearer] = tB[nearer]
    mask = np.isfinite(depth)
    depth = depth + np.random.default_rng(seed).normal(0, noise_m, depth.shape)
    rgb = np.full((H, W, 3), 128, np.uint8)
    frame = RGBDFrame(rgb=rgb, depth=depth.astype(np.float32), K=K, T_world_cam=T)
    return crop(frame, mask)


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b),
                                              -1, 1))))


def test_lifting_on_a_plane_gives_its_point_normal_and_directions():
    img = _box_view()
    p_true = np.array([0.0, 0.05, 0.4])
    n_true = np.array([1.0, 0.0, 0.0])
    px = project(img, p_true)
    d_img = project(img, p_true + 0.05 * n_true) - px
    out = lift(img, px, d_img)
    assert np.linalg.norm(out.contact_world - p_true) < 0.005, out.contact_world
    assert _angle(out.normal_world, n_true) < 5.0, out.normal_world
    assert _angle(out.direction_world, n_true) < 5.0, out.direction_world     # pull: the normal
    assert len(out.cluster_normals) >= 2                                     # front and top
    assert _angle(lift(img, px, -d_img).direction_world, -n_true) < 5.0        # push
    t = np.radians(20.0)                                 # a 2D direction 20 deg off: near n
    off = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]]) @ d_img
    assert _angle(lift(img, px, off).direction_world, n_true) < 8.0
    y = np.array([0.0, 1.0, 0.0])                                              # slide, in plane
    side = lift(img, px, project(img, p_true + 0.05 * y) - px)
    assert _angle(side.direction_world, y) < 5.0, side.direction_world
    top = np.array([-0.15, 0.0, 0.6])
    up = lift(img, project(img, top), project(img, top + [0, 0, 0.05]) - project(img, top))
    assert _angle(up.normal_world, [0, 0, 1.0]) < 5.0 and _angle(up.direction_world,
                                                                [0, 0, 1.0]) < 5.0


def test_lifting_needs_depth():
    img = _drawer(100, 50, (150, 90, 40), seed=3)
    custom = ObjectImage(rgb=img.rgb, mask=img.mask)
    with pytest.raises(ValueError, match="custom image"):
        lift(custom, np.array([10.0, 10.0]), np.array([1.0, 0.0]))


# -- real frames ---------------------------------------------------------------------------------

def _drawer_view(seed: int) -> tuple[ObjectImage, np.ndarray, np.ndarray, np.ndarray, float]:
    """The first camera frame of worlds/drawer.yaml at ``seed``, cropped to the chest (the
    object mask from depth, skills.affordance.segment); the top handle's truth (only this
    test reads it): its crop pixel, its 2D opening direction, its world point and opening
    axis, and the camera's azimuth to the face normal (deg), which orders the views."""
    from sim_helpers import ROOT, make_backend

    from adl_exec.yamlpos import load_yaml
    from skills.affordance.segment import object_mask

    backend, ctx = make_backend(seed, load_yaml(ROOT / "worlds" / "drawer.yaml").data)
    try:
        frame = ctx.camera.capture()
        chest = next(e for e in backend.entities.values() if e.kind == "articulated")
        truth = chest.handle_truth("top_pull")
        T_world_base = np.asarray(ctx.model.T_world_base, float)
    finally:
        backend.close()
    pivot, axis = np.asarray(truth["pivot"], float), np.asarray(truth["axis"], float)
    img = crop(frame, object_mask(frame, T_world_base, near_world=pivot))
    px = project(img, pivot)
    d = project(img, pivot + 0.05 * axis) - px
    ray = pivot - frame.T_world_cam[:3, 3]
    cross = -ray[0] * axis[1] + ray[1] * axis[0]              # z of (-ray) x axis
    azimuth = np.degrees(np.arctan2(cross, -ray[:2] @ axis[:2]))
    return img, px, d / np.linalg.norm(d), np.concatenate([pivot, axis]), float(azimuth)


def test_real_drawer_frames_retrieve_the_view_like_the_observation_and_transfer_its_handle():
    """Seeds of worlds/drawer.yaml differ in the chest's pose and handles: seed 0 (knobs,
    seen 27 deg off the face normal) against seeds 1 (knobs, 26 deg) and 2 (knobs, 45 deg);
    seed 3 (bars, 46 deg) against seeds 4 (bars, 45 deg) and 5 (bars, 33 deg).  The
    geometric stage picks the demo seen from the nearer angle, and its handle and opening
    direction transfer onto the observation's."""
    views = {s: _drawer_view(s) for s in range(6)}
    for obs, near, far in ((0, 1, 2), (3, 4, 5)):
        assert abs(views[near][4] - views[obs][4]) < abs(views[far][4] - views[obs][4])
        demos = [_Demo("open the drawer", views[far][0]), _Demo("open the drawer",
                                                                views[near][0])]
        r = retrieve("open the top drawer", views[obs][0], demos)
        assert r.index == 1, (obs, r.imd_mean)
        src, px, d2, _, _ = views[near]
        img, px_true, d2_true, truth, _ = views[obs]
        tr = transfer_images(src, img, px, px + np.outer(np.arange(1, 7) * 6.0, d2), d2)
        assert np.linalg.norm(tr.contact.px - px_true) < 10.0, (obs, tr.contact, px_true)
        assert _angle(tr.direction_px, d2_true) < 20.0, (obs, tr.direction_px, d2_true)
        out = lift(img, tr.contact.px, tr.direction_px)
        assert np.linalg.norm(out.contact_world - truth[:3]) < 0.025, (obs, out.contact_world)
        assert _angle(out.direction_world, truth[3:]) < 6.0, (obs, out.direction_world)
        assert _angle(out.normal_world, truth[3:]) < 6.0, (obs, out.normal_world)


def test_sentence_embedding_match_keeps_the_tasks_near_the_best(monkeypatch):
    """The MiniLM branch's logic, with a stand-in encoder (the package needs torch, which is
    not a dependency): tasks within the margin of the best cosine survive, none below
    ``min_cos``."""
    import skills.affordance.retrieval as retrieval

    vecs = {"open the drawer": [1.0, 0.0, 0.0], "close the drawer": [0.6, 0.8, 0.0],
            "pull the drawer open": [0.99, 0.141, 0.0], "open the fridge": [0.0, 0.0, 1.0],
            "pour the water": [0.0, -1.0, 0.0]}

    class Encoder:
        def encode(self, texts, normalize_embeddings=True):
            return np.array([vecs[t] for t in texts], float)

    monkeypatch.delenv("ADL_TASK_MATCH", raising=False)
    monkeypatch.setattr(retrieval, "_EMBEDDER", [Encoder()])
    tasks = ["open the drawer", "close the drawer", "open the fridge"]
    name, scores, keep = match_task("pull the drawer open", tasks)
    assert name == "minilm" and keep == {"open the drawer"}
    assert scores["open the drawer"] == pytest.approx(0.99)
    assert match_task("pour the water", tasks)[2] == set()
