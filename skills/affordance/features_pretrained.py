"""Pretrained dense features behind the ``FeatureExtractor`` interface: DINOv2 (transformers)
and CLIP (open_clip), from local weights only -- the network is never tried.  Without the
weights they raise ``ExtractorUnavailable`` saying where they looked (``ADL_DINOV2_DIR``,
``ADL_CLIP_CHECKPOINT``).  The default offline extractor is in features.py."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from skills.affordance.features import ExtractorUnavailable, _unit_rows
from skills.affordance.image import ObjectImage

_MEAN = np.array([0.485, 0.456, 0.406], np.float32)
_STD = np.array([0.229, 0.224, 0.225], np.float32)


def _weights_path(given: str | os.PathLike | None, env: str, what: str) -> Path:
    path = given if given is not None else os.environ.get(env)
    if not path:
        raise ExtractorUnavailable(f"{what}: no weights given; pass a local path or set {env} "
                                   "(nothing is downloaded; the 'default' extractor needs none)")
    p = Path(path)
    if not p.exists():
        raise ExtractorUnavailable(f"{what}: weights not found at {p} (from {env} or the "
                                   "argument); nothing is downloaded")
    return p


class DinoV2Extractor:
    """DINOv2 (transformers) patch tokens as dense features, the CLS token as global; weights
    from a local folder (``path`` or $ADL_DINOV2_DIR), never from the hub.  Not exercised in
    the tests: this machine has neither torch nor the weights."""

    name = "dinov2"

    def __init__(self, path: str | os.PathLike | None = None, side: int = 224) -> None:
        p = _weights_path(path, "ADL_DINOV2_DIR", "DINOv2")
        try:
            import torch
            from transformers import AutoModel
        except ImportError as e:
            raise ExtractorUnavailable(f"DINOv2 needs torch and transformers: {e}") from e
        self._torch = torch
        self.model = AutoModel.from_pretrained(str(p), local_files_only=True).eval()
        self.patch = int(self.model.config.patch_size)
        self.side = side - side % self.patch
        self._skip = 1 + int(getattr(self.model.config, "num_register_tokens", 0) or 0)

    def _tokens(self, img: ObjectImage) -> tuple[np.ndarray, np.ndarray, tuple[int, int]]:
        h, w = img.shape
        s = self.side / max(h, w)
        gh = max(1, int(round(h * s / self.patch)))
        gw = max(1, int(round(w * s / self.patch)))
        x = cv2.resize(img.rgb[:, :, :3], (gw * self.patch, gh * self.patch),
                       interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
        x = ((x - _MEAN) / _STD).transpose(2, 0, 1)[None]
        with self._torch.no_grad():
            out = self.model(pixel_values=self._torch.from_numpy(x)).last_hidden_state[0]
        out = out.cpu().numpy()
        return out[0], out[self._skip:], (gh, gw)

    def dense(self, img: ObjectImage) -> np.ndarray:
        _, tok, (gh, gw) = self._tokens(img)
        return _unit_rows(tok.reshape(gh, gw, -1))

    def global_(self, img: ObjectImage) -> np.ndarray:
        cls, _, _ = self._tokens(img)
        return _unit_rows(cls)


class ClipExtractor:
    """CLIP (open_clip) image embedding as global, its ViT patch tokens as dense features;
    the checkpoint from a local file (``path`` or $ADL_CLIP_CHECKPOINT), never downloaded.
    Not exercised in the tests: this machine has neither torch nor the weights."""

    name = "clip"

    def __init__(self, path: str | os.PathLike | None = None, arch: str = "ViT-B-16") -> None:
        p = _weights_path(path, "ADL_CLIP_CHECKPOINT", "CLIP")
        try:
            import open_clip
            import torch
        except ImportError as e:
            raise ExtractorUnavailable(f"CLIP needs torch and open_clip: {e}") from e
        self._torch = torch
        self.model, _, _ = open_clip.create_model_and_transforms(arch, pretrained=str(p))
        self.model.eval()
        self.model.visual.output_tokens = True
        self.side = int(self.model.visual.image_size[0]
                        if isinstance(self.model.visual.image_size, (tuple, list))
                        else self.model.visual.image_size)

    def _run(self, img: ObjectImage) -> tuple[np.ndarray, np.ndarray]:
        x = cv2.resize(img.rgb[:, :, :3], (self.side, self.side),
                       interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
        mean = np.array([0.4815, 0.4578, 0.4082], np.float32)
        std = np.array([0.2686, 0.2613, 0.2758], np.float32)
        t = self._torch.from_numpy(((x - mean) / std).transpose(2, 0, 1)[None])
        with self._torch.no_grad():
            pooled, tokens = self.model.visual(t)
        return pooled[0].cpu().numpy(), tokens[0].cpu().numpy()

    def dense(self, img: ObjectImage) -> np.ndarray:
        _, tok = self._run(img)
        g = int(round(np.sqrt(tok.shape[0])))
        return _unit_rows(tok[: g * g].reshape(g, g, -1))

    def global_(self, img: ObjectImage) -> np.ndarray:
        pooled, _ = self._run(img)
        return _unit_rows(pooled)
