"""A PrimeSense-like RGB-D camera rendered by pybullet, with a structured-light depth model.

The camera frame follows the OpenCV convention (x right, y down, z forward); ``Frame.depth`` is
the metric depth along the optical axis (z), NaN where the sensor has no return.  Intrinsics come
from the world file (``vertical_fov_deg``, ``width``, ``height``, optional ``fx``/``fy``/``cx``/
``cy``).  The noise model mimics a structured-light sensor, which measures *disparity*
(~ 1/z), so its errors grow with z**2 (all seeded by the camera's rng):

* Gaussian disparity noise: depth sigma = ``depth_sigma_at_1m * z**2``;
* disparity quantisation: depth steps of ``depth_quantum_at_1m * z**2`` (sub-pixel disparity);
* missing returns within ``dropout_edge_px`` pixels of depth discontinuities (jumps >
  ``EDGE_JUMP``), in the projector's shadow behind near objects (``baseline_m``: the
  projector sits that far along the camera's +x), at grazing incidence (beyond
  ``grazing_max_deg`` always, from ``grazing_start_deg`` with rising probability), and beyond
  ``far`` / nearer than ``near``.

An absent or empty ``noise:`` section is an ideal sensor; a non-empty one fills the keys it
does not set with the PrimeSense defaults in ``NOISE_DEFAULTS``.
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pybullet as p

from skills.perception.frame import Frame, camera_rays, depth_to_points, look_at_pose
from skills.sim.quiet import quiet_c_output

__all__ = ["Frame", "RGBDCamera", "camera_rays", "depth_to_points", "enable_egl", "look_at_pose"]

EDGE_JUMP = 0.03  # m, a depth jump between neighbouring pixels that counts as a discontinuity
NOISE_DEFAULTS = {  # a PrimeSense Carmine 1.09 / Kinect v1 class sensor
    "depth_sigma_at_1m": 0.0015,
    "depth_quantum_at_1m": 0.001,
    "dropout_edge_px": 1,
    "baseline_m": -0.075,  # projector on the camera's left (-x) as mounted on the head
    "grazing_start_deg": 70.0,
    "grazing_max_deg": 84.0,
}

_EGL_CLIENTS: set[int] = set()


def enable_egl(client: int) -> bool:
    """Load pybullet's EGL renderer plugin (software GL here) into ``client``: ~3x faster frames.

    Call it right after ``p.connect`` and BEFORE creating any body: bodies created earlier are
    invisible to it.  Returns False (and the TinyRenderer stays in use) when it cannot load.
    """
    import pkgutil

    try:
        loader = pkgutil.get_loader("eglRenderer")
        if loader is not None:
            pid = p.loadPlugin(loader.get_filename(), "_eglRendererPlugin",
                               physicsClientId=client)
        else:
            pid = p.loadPlugin("eglRendererPlugin", physicsClientId=client)
    except Exception:  # noqa: BLE001 - any failure means "not available"
        return False
    if pid < 0:
        return False
    _EGL_CLIENTS.add(client)
    return True


class RGBDCamera:
    """A fixed RGB-D camera in a pybullet client, configured by the world's ``camera:`` section."""

    def __init__(self, client: int, cfg: dict, rng: np.random.Generator) -> None:
        self.client = client
        self.rng = rng
        self.name = str(cfg.get("name", "camera"))
        self.width = int(cfg.get("width", 640))
        self.height = int(cfg.get("height", 480))
        self.vfov_deg = float(cfg.get("vertical_fov_deg", 45.0))
        self.near = float(cfg.get("near", 0.3))
        self.far = float(cfg.get("far", 4.0))
        noise = cfg.get("noise", {}) or {}
        noise = {**NOISE_DEFAULTS, **noise} if noise else {}
        self.sigma_1m = float(noise.get("depth_sigma_at_1m", 0.0))
        self.quantum_1m = float(noise.get("depth_quantum_at_1m", 0.0))
        self.dropout_px = int(noise.get("dropout_edge_px", 0))
        self.baseline = float(noise.get("baseline_m", 0.0))
        self.grazing = (float(noise.get("grazing_start_deg", 90.0)),
                        float(noise.get("grazing_max_deg", 90.0)))
        self.set_pose(cfg.get("position", [0.0, 0.0, 1.0]), cfg.get("look_at", [1.0, 0.0, 1.0]))
        fy = (self.height / 2.0) / math.tan(math.radians(self.vfov_deg) / 2.0)
        # Pixel centres sit at integer indices: u = fx * X / Z + (W - 1) / 2.  The renderer is a
        # pinhole with square pixels and a centred principal point, so those are the intrinsics.
        self.K = np.array([[fy, 0.0, (self.width - 1) / 2.0],
                           [0.0, fy, (self.height - 1) / 2.0],
                           [0.0, 0.0, 1.0]])
        self._proj = p.computeProjectionMatrixFOV(self.vfov_deg, self.width / self.height,
                                                  self.near, self.far)
        self._ws: dict[str, np.ndarray] | None = None  # _incidence_deg's buffers

    def set_pose(self, position, look_at) -> None:
        """Move the camera (e.g. a pan-tilt head); keeps world z as the image's up."""
        self.position = np.asarray(position, float)
        self.look_at = np.asarray(look_at, float)
        self.T_world_cam = look_at_pose(self.position, self.look_at)
        self._view = p.computeViewMatrix(self.position.tolist(), self.look_at.tolist(), [0, 0, 1])

    # ------------------------------------------------------------------ rendering
    def render(self) -> tuple[np.ndarray, np.ndarray]:
        """Noise-free RGB (H,W,3 uint8) and metric depth (H,W float32, NaN = background)."""
        renderer = (p.ER_BULLET_HARDWARE_OPENGL if self.client in _EGL_CLIENTS
                    else p.ER_TINY_RENDERER)
        with quiet_c_output():   # the EGL plugin prints its GL vendor on first use
            _, _, rgba, zbuf, _ = p.getCameraImage(
                self.width, self.height, self._view, self._proj, shadow=0,
                renderer=renderer, flags=p.ER_NO_SEGMENTATION_MASK,
                physicsClientId=self.client)
        rgba = np.asarray(rgba, np.uint8).reshape(self.height, self.width, 4)
        zbuf = np.asarray(zbuf, np.float32).reshape(self.height, self.width)
        n, f = self.near, self.far
        depth = (f * n / (f - (f - n) * zbuf)).astype(np.float32)
        depth[zbuf >= 1.0 - 1e-6] = np.nan
        return np.ascontiguousarray(rgba[:, :, :3]), depth

    def _edge_dropout(self, d: np.ndarray, valid: np.ndarray) -> np.ndarray:
        """Pixels next to a depth jump: the correlation window straddles two surfaces."""
        filled = np.where(valid, d, np.float32(1e3))
        jump = np.zeros(d.shape, bool)
        dv = np.abs(np.diff(filled, axis=0)) > EDGE_JUMP
        dh = np.abs(np.diff(filled, axis=1)) > EDGE_JUMP
        jump[1:, :] |= dv
        jump[:-1, :] |= dv
        jump[:, 1:] |= dh
        jump[:, :-1] |= dh
        if self.dropout_px > 1:
            k = 2 * (self.dropout_px - 1) + 1
            jump = cv2.dilate(jump.astype(np.uint8), np.ones((k, k), np.uint8)) > 0
        return jump

    def _projector_shadow(self, d: np.ndarray, valid: np.ndarray) -> np.ndarray:
        """Pixels the projector (``baseline`` m along camera +x) cannot light: behind near edges.

        A lit surface maps to projector column u_p = u - fx * b / z, monotonic in u along a row
        (increasing for b > 0); a pixel whose u_p passes that of a pixel further along the row
        is hidden from the projector by that pixel.
        """
        fx = float(self.K[0, 0])
        b = self.baseline
        dd = d if b > 0 else d[:, ::-1]
        vv = valid if b > 0 else valid[:, ::-1]
        u = np.arange(d.shape[1], dtype=np.float32)[None, :]
        up = np.where(vv, u - np.float32(fx * abs(b)) / np.where(vv, dd, 1), np.inf)
        right_min = np.minimum.accumulate(up[:, ::-1], axis=1)[:, ::-1]
        blocker = np.full_like(up, np.inf)
        blocker[:, :-1] = right_min[:, 1:]
        shadow = vv & (up > blocker + 0.5)
        return shadow if b > 0 else shadow[:, ::-1]

    def _incidence_deg(self, d: np.ndarray) -> np.ndarray:
        """Angle (deg) between the viewing ray and the surface normal (from the clean depth;
        0 where undefined).  The normal is the cross product of the central differences of
        the back-projected points along a row and a column.  Computed per coordinate plane in
        buffers kept between frames (fresh 7 MB arrays cost their page faults every frame),
        in the order numpy's cross / sum / norm over the last axis use, so the result is
        bit-identical to theirs at about a third of the time.  A new array is returned."""
        ws = self._workspace(d.shape)
        pts, gx, gy = ws["pts"], ws["gx"], ws["gy"]        # (3, H, W); gx, gy borders stay 0
        n, dot, norms, p_norm, tmp = ws["n"], ws["dot"], ws["norms"], ws["p_norm"], ws["tmp"]
        np.multiply(ws["rays"], d[None], out=pts)         # camera-frame points
        np.subtract(pts[:, :, 2:], pts[:, :, :-2], out=gx[:, :, 1:-1])
        np.subtract(pts[:, 2:], pts[:, :-2], out=gy[:, 1:-1])
        (a0, a1, a2), (b0, b1, b2) = gx, gy
        for i, (u, v, w, x) in enumerate(((a1, b2, a2, b1), (a2, b0, a0, b2),
                                          (a0, b1, a1, b0))):
            np.multiply(u, v, out=n[i])                    # n = gx x gy
            np.multiply(w, x, out=tmp)
            np.subtract(n[i], tmp, out=n[i])
        for out, (u, v) in ((dot, (n, pts)), (norms, (n, n)), (p_norm, (pts, pts))):
            np.multiply(u[0], v[0], out=out)               # ((u0 v0 + u1 v1) + u2 v2)
            for k in (1, 2):
                np.multiply(u[k], v[k], out=tmp)
                np.add(out, tmp, out=out)
        np.sqrt(norms, out=norms)
        np.sqrt(p_norm, out=p_norm)
        with np.errstate(invalid="ignore", divide="ignore"):
            np.abs(dot, out=dot)
            np.multiply(norms, p_norm, out=norms)
            ang = np.divide(dot, norms)
        np.clip(ang, 0.0, 1.0, out=ang)
        np.arccos(ang, out=ang)
        np.degrees(ang, out=ang)
        ang[~np.isfinite(ang)] = 0.0
        return ang

    def _workspace(self, shape: tuple[int, ...]) -> dict[str, np.ndarray]:
        """Buffers for _incidence_deg, made on first use (about 40 MB at 640x480)."""
        if self._ws is None or self._ws["dot"].shape != shape:
            h, w = shape
            rays = np.ascontiguousarray(np.moveaxis(camera_rays(self.K, h, w), 2, 0))
            self._ws = {"rays": rays, **{k: np.zeros((3, h, w)) for k in ("pts", "gx", "gy",
                                                                           "n")},
                        **{k: np.zeros((h, w)) for k in ("dot", "norms", "p_norm", "tmp")}}
        return self._ws

    def _noisy(self, depth: np.ndarray) -> np.ndarray:
        d = depth.copy()
        valid = np.isfinite(d)
        lost = np.zeros(d.shape, bool)
        if self.dropout_px > 0:
            lost |= self._edge_dropout(d, valid)
        if self.baseline != 0:
            lost |= self._projector_shadow(d, valid)
        g0, g1 = self.grazing
        if g0 < 90.0:
            ang = self._incidence_deg(d)
            p_lost = np.clip((ang - g0) / max(g1 - g0, 1e-6), 0.0, 1.0)
            lost |= self.rng.random(d.shape) < p_lost
        d[lost] = np.nan
        # structured light measures disparity ~ 1/z: noise and steps are uniform in 1/z, so
        # they grow with z**2 in depth (sigma_z = sigma_1m * z**2, step_z = quantum_1m * z**2)
        with np.errstate(invalid="ignore", divide="ignore"):
            inv = 1.0 / d.astype(np.float64)
            if self.sigma_1m > 0:
                inv = inv + self.rng.standard_normal(d.shape) * self.sigma_1m
            if self.quantum_1m > 0:
                inv = np.round(inv / self.quantum_1m) * self.quantum_1m
            d = (1.0 / inv).astype(np.float32)
        d[~(d <= self.far)] = np.nan  # beyond range, and NaN stays NaN
        d[d < self.near] = np.nan
        return d

    def capture(self, stamp: float = 0.0) -> Frame:
        """Render one noisy RGB-D frame."""
        rgb, depth = self.render()
        return Frame(rgb=rgb, depth=self._noisy(depth), K=self.K.copy(),
                     T_world_cam=self.T_world_cam.copy(), stamp=float(stamp))

    def snapshot_png(self, path) -> None:
        """Render and write the RGB image as a PNG."""
        rgb, _ = self.render()
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        if not cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)):
            raise OSError(f"could not write {path}")
