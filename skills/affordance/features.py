"""Dense and global image features of an object crop, for retrieval and correspondence.

A ``FeatureExtractor`` turns an ``ObjectImage`` into a dense, per-cell L2-normalised feature
map on a regular grid over the crop (``dense``: (h', w', C)) and one unit vector for the whole
object (``global_``: (C,)).  The seed uses SD+DINOv2 (each L2-normalised, then concatenated);
the default here, ``HandcraftedExtractor``, needs no weights and never touches the network:

- gradient orientation histograms (HOG-style, 9 unsigned bins, opencv Sobel) of the 4 quadrants
  of a (2 stride)-px window centred on each cell, the block L2-normalised with a floor so a
  flat patch stays near zero instead of amplifying noise;
- the mean CIE Lab colour of the same 4 quadrants (scaled to about unit range, not
  L2-normalised: that would erase lightness, all greys would look alike);
- the mean camera-frame surface normal of the 4 quadrants, from the depth (zeros where the
  crop has no depth or no return: a ``custom`` image has none);

each block weighted, and the concatenation L2-normalised per cell.  The crop is first resized
so its long side is ``long_side`` px and both sides are whole multiples of ``stride`` px, so a
grid cell is ``stride`` px of the resized crop whatever the object's size in the frame.

``DinoV2Extractor`` and ``ClipExtractor`` sit behind the same interface and load weights from a
local folder / file only (``local_files_only``); without them they raise
``ExtractorUnavailable`` saying where they looked.  ``extractor(name)`` returns one.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Protocol, runtime_checkable

import cv2
import numpy as np

from skills.affordance.image import ObjectImage
from skills.perception.cloud import organized_normals
from skills.perception.frame import camera_rays


class ExtractorUnavailable(RuntimeError):
    """A feature extractor whose library or weights are not on this machine."""


@runtime_checkable
class FeatureExtractor(Protocol):
    """What retrieval and transfer need from a feature extractor."""

    name: str

    def dense(self, img: ObjectImage) -> np.ndarray:
        """(h', w', C) float32 feature map on a grid covering the whole crop, unit per cell."""
        ...

    def global_(self, img: ObjectImage) -> np.ndarray:
        """(C,) float32 unit descriptor of the object (its masked pixels)."""
        ...


@dataclass
class FeatureMap:
    """A crop's dense features with the grid's geometry and the object's cells.

    ``F`` (gh, gw, C); ``mask`` (gh, gw) bool, the cells at least half on the object;
    ``cell_px`` (su, sv): crop pixels between grid points along u and v; ``origin_px``: the
    crop pixel of cell (0, 0).  Cell (i, j) is at crop pixel (u0 + j su, v0 + i sv) (pixel
    centres at integers)."""

    F: np.ndarray
    mask: np.ndarray
    cell_px: tuple[float, float]
    global_: np.ndarray
    origin_px: tuple[float, float] = (0.0, 0.0)

    def frac_of(self, px: np.ndarray) -> np.ndarray:
        """(..., 2) crop pixels (u, v) -> (..., 2) fractional cells (i, j), not clipped."""
        px = np.asarray(px, float)
        return np.stack([(px[..., 1] - self.origin_px[1]) / self.cell_px[1],
                         (px[..., 0] - self.origin_px[0]) / self.cell_px[0]], axis=-1)

    def cell_of(self, px: np.ndarray) -> np.ndarray:
        """(..., 2) crop pixels (u, v) -> (..., 2) nearest int cells (i, j) on the grid."""
        f = np.round(self.frac_of(px))
        i = np.clip(f[..., 0], 0, self.F.shape[0] - 1)
        j = np.clip(f[..., 1], 0, self.F.shape[1] - 1)
        return np.stack([i, j], axis=-1).astype(int)

    def px_of(self, cells: np.ndarray) -> np.ndarray:
        """(..., 2) cells (i, j) (may be fractional) -> (..., 2) crop pixels (u, v)."""
        c = np.asarray(cells, float)
        return np.stack([self.origin_px[0] + c[..., 1] * self.cell_px[0],
                         self.origin_px[1] + c[..., 0] * self.cell_px[1]], axis=-1)

    def masked(self) -> tuple[np.ndarray, np.ndarray]:
        """(n, C) features of the object's cells and their (n, 2) cells (i, j)."""
        ij = np.argwhere(self.mask)
        return self.F[ij[:, 0], ij[:, 1]], ij


def cell_mask(mask: np.ndarray, origin_px: tuple[float, float], cell_px: tuple[float, float],
              grid_hw: tuple[int, int], min_fraction: float = 0.5,
              box_px: tuple[float, float] | None = None) -> np.ndarray:
    """(gh, gw) bool: the grid points whose surrounding box (``box_px``, by default one
    ``cell_px`` step) is at least ``min_fraction`` on ``mask``; if none is, those with any
    mask pixel (a thin object still has cells)."""
    gh, gw = grid_hw
    m = np.asarray(mask, np.float32)
    box = box_px if box_px is not None else cell_px
    k = (max(1, int(round(box[0]))), max(1, int(round(box[1]))))
    frac = cv2.boxFilter(m, -1, k, normalize=True, borderType=cv2.BORDER_CONSTANT)
    r = np.clip(np.round(origin_px[1] + np.arange(gh) * cell_px[1]).astype(int), 0,
                m.shape[0] - 1)
    c = np.clip(np.round(origin_px[0] + np.arange(gw) * cell_px[0]).astype(int), 0,
                m.shape[1] - 1)
    f = frac[r][:, c]
    cells = f >= min_fraction
    return cells if cells.any() else f > 0


def feature_map(ex: FeatureExtractor, img: ObjectImage, fine: bool = False) -> FeatureMap:
    """The crop's ``FeatureMap`` (dense features, object cells, grid geometry, global).

    ``fine``: the dense features of ``ex.finer()`` when the extractor has one (the target
    side of IMD and of correspondences: twice as many samples, the coarse ones among them);
    the same global.  An extractor without ``grid_px`` is taken to cover the crop with
    equal cells."""
    dense_ex = ex.finer() if fine and hasattr(ex, "finer") else ex
    F = dense_ex.dense(img)
    gh, gw = F.shape[:2]
    h, w = img.shape
    if hasattr(dense_ex, "grid_px"):
        origin, step = dense_ex.grid_px(img.shape)
    else:
        step = (w / gw, h / gh)
        origin = (0.5 * step[0] - 0.5, 0.5 * step[1] - 0.5)
    ov = int(getattr(dense_ex, "oversample", 1))
    box = (step[0] * ov, step[1] * ov)          # a fine point's box is a coarse cell's
    if isinstance(ex, HandcraftedExtractor):     # reuse the dense map (the coarse points)
        k = int(getattr(dense_ex, "oversample", 1)) // ex.oversample
        g = ex.global_(img, F[::k, ::k] if k > 1 else F)
    else:
        g = ex.global_(img)
    return FeatureMap(F=F, mask=cell_mask(img.mask, origin, step, (gh, gw), box_px=box),
                      cell_px=step, global_=g, origin_px=origin)


def _unit_rows(X: np.ndarray, floor: float = 1e-12) -> np.ndarray:
    n = np.sqrt(np.sum(X * X, axis=-1, keepdims=True) + floor ** 2)
    return (X / n).astype(np.float32)


def _quadrants(X: np.ndarray, cell: int, us: np.ndarray, vs: np.ndarray) -> np.ndarray:
    """(H, W, C) image -> (len(vs), len(us), 4C): at each grid point (us[j], vs[i]) px, the
    means of X over the 4 ``cell``-px squares (TL, TR, BL, BR) of the (2 cell) window centred
    on it (borders reflected)."""
    Q = cv2.boxFilter(X, -1, (cell, cell), normalize=True, borderType=cv2.BORDER_REFLECT)
    Q = Q.reshape(X.shape[0], X.shape[1], -1)
    H, W = X.shape[:2]
    out = []
    for dv in (-0.5, 0.5):
        for du in (-0.5, 0.5):
            r = np.clip(np.round(vs + dv * cell).astype(int), 0, H - 1)
            c = np.clip(np.round(us + du * cell).astype(int), 0, W - 1)
            out.append(Q[r][:, c])
    return np.concatenate(out, axis=-1)


@dataclass
class HandcraftedExtractor:
    """The offline default: HOG-style orientation histograms, Lab colour and depth normals.

    The crop is resized so its long side is ``long_side`` px; features describe a window of
    4 ``cell``-px quadrants around each grid point, the grid ``stride`` px apart
    (``oversample`` points per stride: ``finer()`` doubles it, for the observation side of a
    match, so a demo's cell finds a target sample within a quarter cell, not half a cell).
    ``bins`` orientation bins (unsigned, 0-180 deg, linearly interpolated), Gaussian
    pre-blur ``blur`` x cell px (features then change smoothly with position), block weights
    ``w_hog``, ``w_lab``, ``w_normal`` and a constant ``bias`` channel (a featureless patch
    is then near the other featureless patches instead of normalised noise)."""

    long_side: int = 160
    stride: int = 8
    cell: int = 8
    bins: int = 9
    w_hog: float = 1.0
    w_lab: float = 0.6
    w_normal: float = 0.6
    blur: float = 0.5
    bias: float = 0.3
    oversample: int = 1
    name: str = "default"

    def finer(self) -> HandcraftedExtractor:
        """The same features on a grid twice as dense (the coarse points among its points)."""
        return replace(self, oversample=2 * self.oversample)

    def _grid(self, shape: tuple[int, int]) -> tuple[int, int, np.ndarray, np.ndarray]:
        """Resized (W, H) px and the grid's points (us, vs) in resized pixel indices."""
        h, w = shape
        s = self.long_side / max(h, w)
        Wr, Hr = max(1, int(round(w * s))), max(1, int(round(h * s)))
        gw, gh = max(1, Wr // self.stride), max(1, Hr // self.stride)
        ov = self.oversample
        us = (np.arange(ov * (gw - 1) + 1) / ov + 0.5) * Wr / gw - 0.5
        vs = (np.arange(ov * (gh - 1) + 1) / ov + 0.5) * Hr / gh - 0.5
        return Wr, Hr, us, vs

    def grid_px(self, shape: tuple[int, int]) -> tuple[tuple[float, float],
                                                        tuple[float, float]]:
        """(origin (u0, v0), step (su, sv)) of the grid in crop pixels."""
        h, w = shape
        Wr, Hr, _, _ = self._grid(shape)
        gw, gh = max(1, Wr // self.stride), max(1, Hr // self.stride)
        su, sv = w / gw, h / gh
        return ((0.5 * su - 0.5, 0.5 * sv - 0.5),
                (su / self.oversample, sv / self.oversample))

    def _blocks(self, img: ObjectImage) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        W, H, us, vs = self._grid(img.shape)
        rgb = cv2.resize(img.rgb[:, :, :3], (W, H), interpolation=cv2.INTER_AREA)
        f = rgb.astype(np.float32) / 255.0
        gray = cv2.cvtColor(f, cv2.COLOR_RGB2GRAY)
        gx = np.float32(0.125) * cv2.Sobel(gray, cv2.CV_32F, 1, 0, ksize=3)
        gy = np.float32(0.125) * cv2.Sobel(gray, cv2.CV_32F, 0, 1, ksize=3)
        mag, ang = cv2.cartToPolar(gx, gy, angleInDegrees=True)
        x = np.mod(ang, 180.0) / (180.0 / self.bins) - 0.5     # soft (linear) binning
        b0 = np.floor(x).astype(int)
        w1 = (x - b0).astype(np.float32)
        per_bin = np.zeros((H, W, self.bins), np.float32)
        np.put_along_axis(per_bin, (b0 % self.bins)[:, :, None], (mag * (1 - w1))[:, :, None],
                          axis=2)
        lo = np.take_along_axis(per_bin, ((b0 + 1) % self.bins)[:, :, None], axis=2)
        np.put_along_axis(per_bin, ((b0 + 1) % self.bins)[:, :, None],
                          lo + (mag * w1)[:, :, None], axis=2)
        sigma = self.blur * self.cell
        if sigma > 0:
            per_bin = np.asarray(cv2.GaussianBlur(per_bin, (0, 0), sigma),
                                 np.float32).reshape(H, W, self.bins)
            f = np.asarray(cv2.GaussianBlur(f, (0, 0), sigma), np.float32)
        hog = _unit_rows(_quadrants(per_bin, self.cell, us, vs), floor=0.05)
        lab0 = np.asarray(cv2.cvtColor(f, cv2.COLOR_RGB2LAB), np.float32)
        lab0 = ((lab0 - np.array([50.0, 0.0, 0.0], np.float32))
                / np.array([50.0, 64.0, 64.0], np.float32)).astype(np.float32)
        lab = _quadrants(lab0, self.cell, us, vs) / 2.0
        n_cam = camera_normals(img)
        nrm: np.ndarray
        if n_cam is None:
            nrm = np.zeros((len(vs), len(us), 12), np.float32)
        else:
            n_r = cv2.resize(np.nan_to_num(n_cam, nan=0.0).astype(np.float32), (W, H),
                             interpolation=cv2.INTER_AREA)
            q = _quadrants(n_r, self.cell, us, vs).reshape(len(vs), len(us), 4, 3)
            nrm = (_unit_rows(q, floor=1e-3) / 2.0).reshape(len(vs), len(us), 12)
        return hog, lab, nrm

    def dense(self, img: ObjectImage) -> np.ndarray:
        hog, lab, nrm = self._blocks(img)
        one = np.full(hog.shape[:2] + (1,), self.bias, np.float32)
        return _unit_rows(np.concatenate([self.w_hog * hog, self.w_lab * lab,
                                          self.w_normal * nrm, one], axis=-1))

    def global_(self, img: ObjectImage, F: np.ndarray | None = None) -> np.ndarray:
        """The mean dense feature over the object's cells and over each quadrant of its
        bounding box (a coarse layout), its Lab a-b histogram, aspect and fill ratio.
        ``F``: this extractor's ``dense(img)`` when already computed."""
        F = self.dense(img) if F is None else F
        origin, step = self.grid_px(img.shape)
        cells = cell_mask(img.mask, origin, step, F.shape[:2])
        ij = np.argwhere(cells)
        parts = [F[cells].mean(axis=0)]
        mid = ij.mean(axis=0)
        for top in (True, False):
            for left in (True, False):
                sel = ((ij[:, 0] <= mid[0]) == top) & ((ij[:, 1] <= mid[1]) == left)
                parts.append(F[ij[sel, 0], ij[sel, 1]].mean(axis=0) if sel.any()
                             else np.zeros(F.shape[2], np.float32))
        lab = cv2.cvtColor(img.rgb[:, :, :3].astype(np.float32) / 255.0, cv2.COLOR_RGB2LAB)
        m = np.asarray(img.mask, bool)
        hist, _, _ = np.histogram2d(lab[m, 1], lab[m, 2], bins=6, range=[[-60, 60], [-60, 60]])
        hist = np.sqrt(hist.ravel() / max(hist.sum(), 1.0))       # Hellinger: unit norm
        vs, us = np.nonzero(m)
        bh, bw = np.ptp(vs) + 1, np.ptp(us) + 1
        shape = np.array([np.log(bh / bw), m.sum() / (bh * bw)], np.float32)
        g = np.concatenate([np.concatenate(parts) / np.sqrt(len(parts)), 0.7 * hist, shape])
        return _unit_rows(g.astype(np.float32))


def camera_normals(img: ObjectImage) -> np.ndarray | None:
    """(h, w, 3) unit surface normals in the CAMERA frame, turned toward the camera, from the
    crop's depth and K; NaN where there is no return; None without depth or K."""
    if img.depth is None or img.K is None:
        return None
    h, w = img.shape
    P = camera_rays(np.asarray(img.K, float), h, w) * img.depth[:, :, None].astype(np.float64)
    n = organized_normals(P)
    flip = np.sum(n * P, axis=2) > 0
    n[flip] *= -1.0
    return n


# -- extractors that need weights ----------------------------------------------------------------

def extractor(name: str = "default", **kwargs) -> FeatureExtractor:
    """The feature extractor called ``name``: 'default' (offline, no weights), 'dinov2' or
    'clip' (local weights only; ``ExtractorUnavailable`` when absent)."""
    if name in ("default", "handcrafted"):
        return HandcraftedExtractor(**kwargs)
    if name in ("dinov2", "clip"):
        from skills.affordance.features_pretrained import ClipExtractor, DinoV2Extractor
        return DinoV2Extractor(**kwargs) if name == "dinov2" else ClipExtractor(**kwargs)
    raise ValueError(f"unknown feature extractor {name!r}: expected 'default', 'dinov2' or "
                     "'clip'")
