"""The simulated RGB-D camera: metric depth, noise model, dropouts, back-projection."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pybullet as p
import pytest
import yaml

from skills.sim.camera import Frame, RGBDCamera, depth_to_points, look_at_pose

WORLD = yaml.safe_load((Path(__file__).resolve().parents[1] / "worlds" / "door.yaml").read_text())


@pytest.fixture
def client():
    c = p.connect(p.DIRECT)
    yield c
    p.disconnect(c)


def box(client, center, half, rgba=(0.8, 0.8, 0.8, 1)) -> int:
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=client)
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    return p.createMultiBody(0, col, vis, center, physicsClientId=client)


def cam_cfg(**over):
    cfg = {"width": 320, "height": 240, "vertical_fov_deg": 45.0, "position": [0.0, 0.0, 1.0],
           "look_at": [1.0, 0.0, 1.0], "near": 0.3, "far": 4.0,
           "noise": {"depth_sigma_at_1m": 0.0015, "depth_quantum_at_1m": 0.001,
                     "dropout_edge_px": 1}}
    cfg.update(over)
    return cfg


def wall(client, x):
    return box(client, [x + 0.05, 0.0, 1.0], [0.05, 3.0, 3.0])


def test_plane_depth_matches_distance(client):
    wall(client, 1.5)
    cam = RGBDCamera(client, cam_cfg(), np.random.default_rng(0))
    f = cam.capture(stamp=2.5)
    assert f.rgb.shape == (240, 320, 3) and f.rgb.dtype == np.uint8
    assert f.depth.shape == (240, 320) and f.depth.dtype == np.float32
    assert f.stamp == 2.5
    assert np.isfinite(f.depth).mean() > 0.99
    sigma = 0.0015 * 1.5**2
    assert abs(np.nanmedian(f.depth) - 1.5) < 0.002
    assert np.nanstd(f.depth) < 2 * sigma


def test_noise_grows_quadratically(client):
    stds = {}
    for d in (1.0, 2.5):
        b = wall(client, d)
        cam = RGBDCamera(client, cam_cfg(), np.random.default_rng(1))
        f = cam.capture()
        stds[d] = float(np.nanstd(f.depth))
        p.removeBody(b, physicsClientId=client)
    expected = 2.5**2  # sigma ~ z^2 (quantisation also ~ z^2)
    ratio = stds[2.5] / stds[1.0]
    assert 0.7 * expected < ratio < 1.3 * expected, (stds, ratio)
    assert 0.0012 < stds[1.0] < 0.0025  # 1.5 mm Gaussian + 1 mm steps


def test_noise_is_seeded(client):
    wall(client, 1.2)
    f1 = RGBDCamera(client, cam_cfg(), np.random.default_rng(5)).capture()
    f2 = RGBDCamera(client, cam_cfg(), np.random.default_rng(5)).capture()
    f3 = RGBDCamera(client, cam_cfg(), np.random.default_rng(6)).capture()
    assert np.array_equal(f1.depth, f2.depth, equal_nan=True)
    assert not np.array_equal(f1.depth, f3.depth, equal_nan=True)


def test_dropouts_at_discontinuities_and_beyond_far(client):
    wall(client, 2.0)
    box(client, [1.0, 0.0, 1.0], [0.05, 0.15, 0.15])  # front face at x = 0.95
    cam = RGBDCamera(client, cam_cfg(), np.random.default_rng(2))
    f = cam.capture()
    H, W = f.depth.shape
    row = f.depth[H // 2]
    nan_cols = np.flatnonzero(np.isnan(row))
    assert len(nan_cols) >= 2  # the box's left and right silhouettes
    cols = np.flatnonzero(np.isfinite(row) & (row < 1.5))  # on the box
    assert abs(np.median(row[cols]) - 0.95) < 0.003
    # the pixels just outside the box's silhouette are missing; well inside they are not
    assert np.isnan(row[cols.min() - 1]) or np.isnan(row[cols.min()])
    assert np.isfinite(row[(cols.min() + cols.max()) // 2])
    assert np.isnan(f.depth).mean() < 0.05
    # nothing within range: no return at all
    far = RGBDCamera(client, cam_cfg(far=1.5), np.random.default_rng(2)).capture()
    assert np.isnan(far.depth[5, 5]) and np.isfinite(far.depth[H // 2, W // 2])
    noiseless = RGBDCamera(client, cam_cfg(noise={}), np.random.default_rng(2)).capture()
    assert np.isfinite(noiseless.depth).all()


def test_depth_to_points_puts_objects_where_they_are(client):
    cfg = next(e for e in WORLD["entities"] if e["kind"] == "camera")  # the tilted head camera
    centre = np.array([0.7, -0.2, 0.9])
    half = np.array([0.05, 0.05, 0.05])
    box(client, centre.tolist(), half.tolist())
    cam = RGBDCamera(client, cfg, np.random.default_rng(3))
    f = cam.capture()
    assert np.allclose(f.T_world_cam, look_at_pose(cfg["position"], cfg["look_at"]))
    R = f.T_world_cam[:3, :3]
    assert np.allclose(R.T @ R, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
    assert R[2, 1] < 0  # camera y (image down) points down in the world
    pts = depth_to_points(f)
    assert pts.shape == (f.height, f.width, 3)
    assert np.array_equal(np.isnan(pts[..., 2]), np.isnan(f.depth))
    # project the centre of the box's top face: the back-projected point must be there
    for target in (centre + [0, 0, half[2]], centre + [-half[0], 0, 0]):
        pc = R.T @ (target - f.T_world_cam[:3, 3])
        u, v = (f.K @ (pc / pc[2]))[:2]
        got = pts[int(round(v)), int(round(u))]
        assert np.linalg.norm(got - target) < 0.006, (target, got)
    finite = pts[np.isfinite(pts[..., 0])]
    inside = np.all(np.abs(finite - centre) <= half + 0.01, axis=1)
    assert inside.all()  # only the box is in range: every point lies on it


def test_depth_to_points_handles_synthetic_frame():
    K = np.array([[100.0, 0, 1.5], [0, 100.0, 1.0], [0, 0, 1]])
    T = np.eye(4)
    T[:3, 3] = [1.0, 2.0, 3.0]
    depth = np.full((3, 4), 2.0, np.float32)
    depth[0, 0] = np.nan
    f = Frame(np.zeros((3, 4, 3), np.uint8), depth, K, T, 0.0)
    pts = depth_to_points(f)
    assert np.isnan(pts[0, 0]).all()
    assert np.allclose(pts[1, 3], [1.0 + 2.0 * 1.5 / 100.0, 2.0, 5.0])


def test_snapshot_png_is_bgr(client, tmp_path):
    box(client, [1.5, 0.0, 1.0], [0.05, 3.0, 3.0], rgba=(1, 0, 0, 1))
    cam = RGBDCamera(client, cam_cfg(), np.random.default_rng(4))
    path = tmp_path / "snap.png"
    cam.snapshot_png(path)
    img = cv2.imread(str(path))
    b, g, r = img[120, 160].astype(int)
    assert r > 100 and r > 2 * b and r > 2 * g
    rgb = cam.capture().rgb
    assert rgb[120, 160, 0] > 2 * rgb[120, 160, 2]


def test_egl_renderer_matches_tiny_renderer():
    from skills.sim.camera import enable_egl

    depths = []
    for egl in (False, True):
        c = p.connect(p.DIRECT)
        try:
            if egl and not enable_egl(c):
                pytest.skip("the EGL renderer plugin is not available here")
            wall(c, 1.5)
            box(c, [1.0, 0.1, 1.0], [0.05, 0.1, 0.1])
            depths.append(RGBDCamera(c, cam_cfg(noise={}), np.random.default_rng(0)).render()[1])
        finally:
            p.disconnect(c)
    a, b = depths
    both = np.isfinite(a) & np.isfinite(b)
    assert both.mean() > 0.99
    assert np.percentile(np.abs(a - b)[both], 95) < 0.002


# ------------------------------------------------------------- structured-light noise model
def test_depth_is_quantised_in_disparity(client):
    wall(client, 2.0)
    cfg = cam_cfg(noise={"depth_sigma_at_1m": 0.0, "depth_quantum_at_1m": 0.001,
                         "dropout_edge_px": 0, "baseline_m": 0.0, "grazing_start_deg": 90})
    d = RGBDCamera(client, cfg, np.random.default_rng(0)).capture().depth
    inv = 1.0 / d[np.isfinite(d)].astype(np.float64)
    steps = inv / 0.001
    assert np.allclose(steps, np.round(steps), atol=1e-3)  # integer disparity steps
    levels = np.unique(np.round(d[np.isfinite(d)], 5))
    gaps = np.diff(levels)
    assert np.all(gaps > 0.8 * 0.001 * 1.9**2)  # step ~ quantum * z**2 (z ~ 2 m)


def test_noise_is_unbiased_and_scales_with_z_squared(client):
    sig = {}
    for z in (1.0, 2.0):
        b = wall(client, z)
        cfg = cam_cfg(noise={"depth_sigma_at_1m": 0.002, "depth_quantum_at_1m": 1e-6,
                             "dropout_edge_px": 0})
        d = RGBDCamera(client, cfg, np.random.default_rng(3)).capture().depth
        H, W = d.shape
        patch = d[H // 2 - 40:H // 2 + 40, W // 2 - 40:W // 2 + 40].astype(np.float64)
        clean = RGBDCamera(client, cam_cfg(noise={}), np.random.default_rng(3)).render()[1]
        cpatch = clean[H // 2 - 40:H // 2 + 40, W // 2 - 40:W // 2 + 40]
        err = patch - cpatch
        sig[z] = float(np.std(err))
        assert abs(float(np.mean(err))) < 0.15 * sig[z]
        p.removeBody(b, physicsClientId=client)
    assert abs(sig[1.0] - 0.002) < 0.0003
    assert 3.4 < sig[2.0] / sig[1.0] < 4.6


def test_grazing_surfaces_lose_returns(client):
    # a floor seen at a grazing angle far away loses most returns; a frontal wall keeps them
    box(client, [3.0, 0.0, -0.05], [3.0, 3.0, 0.05])
    cfg = cam_cfg(position=[0.0, 0.0, 0.25], look_at=[1.0, 0.0, 0.2], far=6.0)
    d = RGBDCamera(client, cfg, np.random.default_rng(4)).capture().depth
    H = d.shape[0]
    near_rows = np.isfinite(d[int(0.95 * H):]).mean()
    far_rows = np.isfinite(d[int(0.52 * H):int(0.56 * H)]).mean()
    assert near_rows > 0.9 and far_rows < 0.5, (near_rows, far_rows)


def test_projector_shadow_beside_near_objects(client):
    wall(client, 2.0)
    box(client, [1.0, 0.0, 1.0], [0.05, 0.1, 0.3])  # a post 1 m in front of the wall
    cfg = cam_cfg(noise={"depth_sigma_at_1m": 0.0, "depth_quantum_at_1m": 0.0,
                         "dropout_edge_px": 0, "baseline_m": -0.075,
                         "grazing_start_deg": 90})
    cam = RGBDCamera(client, cfg, np.random.default_rng(0))
    d = cam.capture().depth
    row = d[d.shape[0] // 2]
    post = np.flatnonzero(np.isfinite(row) & (row < 1.5))
    left = row[post.min() - 12:post.min()]
    right = row[post.max() + 1:post.max() + 13]
    expected = cam.K[0, 0] * 0.075 * (1 / 0.95 - 1 / 2.0)  # shadow width in px
    n_shadow = int(np.isnan(right).sum())  # projector at -x: the shadow falls on the right
    assert np.isfinite(left).all() and abs(n_shadow - expected) <= 2, (n_shadow, expected)
