"""A demonstration of the affordance memory and its folder on disk.

One demonstration is one object interaction: the task text, the object's category, the first
camera frame's crop of the object (``ObjectImage``), where the gripper closed (the contact)
and the path the hand took after it, in crop pixels and -- for a recorded run -- in the
object's frame.  On disk it is ``<root>/<id>/record.yaml`` with ``rgb.png``, ``mask.png``
and, when there is depth, ``depth.png`` (uint16 millimetres, 0 = no return).  A crop longer
than ``MAX_SIDE_PX`` is downscaled, with K and every pixel scaled alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import yaml

from adl_exec.errors import SpecError, SpecErrors
from adl_exec.yamlpos import Doc, load_yaml
from skills.affordance.image import ObjectImage

MAX_SIDE_PX = 256            # a stored crop's long side at most, px
SOURCES = ("robot", "custom")
JOINTS = ("prismatic", "revolute", "free")
FILES = {"rgb": "rgb.png", "mask": "mask.png", "depth": "depth.png"}


@dataclass
class Demonstration:
    """One record.  Pixels are the crop's (u right, v down); object-frame points are metres in
    ``T_world_obj`` (origin the face centre, x its normal toward the robot, z up, y = z x x);
    ``motion`` holds ``joint``, ``amount`` (m or deg) and, when revolute, ``hinge_side``."""

    id: str
    task: str
    category: str
    source: str
    image: ObjectImage
    contact_px: np.ndarray                       # (2,)
    trajectory_px: np.ndarray                    # (N, 2), first point = the contact
    direction_px: np.ndarray                     # (2,) unit
    T_world_obj: np.ndarray | None = None        # (4, 4), robot records only
    contact_obj: np.ndarray | None = None        # (3,) m
    trajectory_obj: np.ndarray | None = None     # (N, 3) m
    motion: dict[str, Any] = field(default_factory=dict)
    provenance: dict[str, Any] = field(default_factory=dict)


def direction_of(trajectory_px: np.ndarray) -> np.ndarray:
    """Unit 2D direction of a pixel path: from its first point to the mean of the rest, (2,)."""
    P = np.asarray(trajectory_px, float).reshape(-1, 2)
    if len(P) < 2:
        raise ValueError(f"a direction needs two path points, got {len(P)}")
    d = P[1:].mean(axis=0) - P[0]
    n = float(np.linalg.norm(d))
    if n < 1e-9:
        raise ValueError(f"the path {P.tolist()} does not move in the image")
    return d / n


def downscale(demo: Demonstration, max_side: int = MAX_SIDE_PX) -> Demonstration:
    """The record with its crop at most ``max_side`` px long, K and pixels scaled with it."""
    h, w = demo.image.shape
    s = max_side / max(h, w)
    if s >= 1.0:
        return demo
    size = (max(1, round(w * s)), max(1, round(h * s)))
    sx, sy = size[0] / w, size[1] / h
    img = demo.image
    K = None
    if img.K is not None:
        K = np.array(img.K, float).copy()
        K[0, :] *= sx
        K[1, :] *= sy
        # pixel centres: u' + 0.5 = (u + 0.5) * s
        K[0, 2] += 0.5 * sx - 0.5
        K[1, 2] += 0.5 * sy - 0.5
    small = ObjectImage(
        rgb=cv2.resize(img.rgb, size, interpolation=cv2.INTER_AREA),
        mask=cv2.resize(img.mask.astype(np.uint8), size,
                        interpolation=cv2.INTER_NEAREST).astype(bool),
        depth=None if img.depth is None else cv2.resize(img.depth, size,
                                                        interpolation=cv2.INTER_NEAREST),
        K=K, T_world_cam=img.T_world_cam, origin_px=img.origin_px)
    scale = np.array([sx, sy])

    def px(a: np.ndarray) -> np.ndarray:
        return (np.asarray(a, float) + 0.5) * scale - 0.5

    return replace(demo, image=small, contact_px=px(demo.contact_px),
                   trajectory_px=px(demo.trajectory_px),
                   provenance={**demo.provenance, "scale": [round(sx, 6), round(sy, 6)]})


def _list(a: np.ndarray | None, nd: int = 4) -> Any:
    if a is None:
        return None
    return np.round(np.asarray(a, float), nd).tolist()


def save(demo: Demonstration, root: str | Path) -> Path:
    """Write ``demo`` (downscaled to ``MAX_SIDE_PX``) to ``root/<id>/``; the folder."""
    demo = downscale(demo)
    folder = Path(root) / demo.id
    folder.mkdir(parents=True, exist_ok=True)
    img = demo.image
    cv2.imwrite(str(folder / FILES["rgb"]), cv2.cvtColor(img.rgb, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(folder / FILES["mask"]), img.mask.astype(np.uint8) * 255)
    if img.depth is not None:
        mm = np.nan_to_num(np.asarray(img.depth, float) * 1000.0, nan=0.0)
        cv2.imwrite(str(folder / FILES["depth"]), np.clip(np.round(mm), 0, 65535).astype(np.uint16))
    rec = {"id": demo.id, "task": demo.task, "category": demo.category, "source": demo.source,
           "image": {"size": [img.shape[1], img.shape[0]], "K": _list(img.K, 6),
                     "T_world_cam": _list(img.T_world_cam, 6),
                     "origin_px": [int(img.origin_px[0]), int(img.origin_px[1])],
                     "depth": img.depth is not None},
           "contact_px": _list(demo.contact_px, 2), "trajectory_px": _list(demo.trajectory_px, 2),
           "direction_px": _list(demo.direction_px, 5),
           "T_world_obj": _list(demo.T_world_obj, 6), "contact_obj": _list(demo.contact_obj),
           "trajectory_obj": _list(demo.trajectory_obj), "motion": dict(demo.motion),
           "provenance": dict(demo.provenance)}
    (folder / "record.yaml").write_text(yaml.safe_dump(rec, sort_keys=False,
                                                       default_flow_style=None, width=100))
    return folder


class _Reader:
    """Typed field access on a loaded record, collecting positioned errors."""

    def __init__(self, doc: Doc) -> None:
        self.doc, self.errors = doc, SpecErrors()

    def get(self, path: tuple, what: str, optional: bool = False) -> Any:
        d: Any = self.doc.data
        for k in path:
            if not isinstance(d, dict) or k not in d:
                if not optional:
                    self.errors.add(self.doc.error(path[:-1], f"no '{path[-1]}'", what, key=True))
                return None
            d = d[k]
        return d

    def text(self, path: tuple, choices: tuple[str, ...] = ()) -> str:
        v = self.get(path, "a string" + (f" (one of {', '.join(choices)})" if choices else ""))
        if v is None:
            return ""
        if not isinstance(v, str) or not v.strip() or (choices and v not in choices):
            self.errors.add(self.doc.error(path, repr(v), "one of " + ", ".join(choices)
                                           if choices else "a non-empty string"))
            return ""
        return v

    def array(self, path: tuple, shape: tuple[int | None, ...],
              optional: bool = False) -> np.ndarray | None:
        v = self.get(path, f"a list of numbers of shape {shape}", optional)
        if v is None:
            return None
        try:
            a = np.asarray(v, float)
        except (TypeError, ValueError):
            a = None
        ok = (a is not None and a.ndim == len(shape) and np.all(np.isfinite(a))
              and all(s is None or s == n for s, n in zip(shape, a.shape, strict=True)))
        if not ok or a is None:
            self.errors.add(self.doc.error(path, f"{str(v)[:60]}",
                                           f"finite numbers of shape {shape}".replace("None",
                                                                                      "N")))
            return None
        return a


def _image_file(folder: Path, name: str, flags: int, r: _Reader) -> np.ndarray | None:
    path = folder / FILES[name]
    arr = cv2.imread(str(path), flags) if path.is_file() else None
    if arr is None:
        r.errors.add(SpecError(str(folder / "record.yaml"), 1, 1, f"{path} missing or unreadable",
                               f"the record's {name} image"))
    return arr


def load(folder: str | Path) -> Demonstration:
    """Read one record folder; SpecErrors at record.yaml:line:col for any bad field."""
    folder = Path(folder)
    doc = load_yaml(folder / "record.yaml")
    r = _Reader(doc)
    if not isinstance(doc.data, dict):
        raise SpecErrors([doc.error((), f"{type(doc.data).__name__}", "a mapping (a record)")])
    size = r.array(("image", "size"), (2,))
    K = r.array(("image", "K"), (3, 3), optional=True)
    T_cam = r.array(("image", "T_world_cam"), (4, 4), optional=True)
    origin = r.array(("image", "origin_px"), (2,), optional=True)
    rgb = _image_file(folder, "rgb", cv2.IMREAD_COLOR, r)
    mask = _image_file(folder, "mask", cv2.IMREAD_GRAYSCALE, r)
    depth = None
    if r.get(("image", "depth"), "true or false", optional=True):
        mm = _image_file(folder, "depth", cv2.IMREAD_UNCHANGED, r)
        if mm is not None:
            depth = np.where(mm > 0, mm.astype(np.float32) / 1000.0, np.nan).astype(np.float32)
    for name, arr in (("rgb", rgb), ("mask", mask), ("depth", depth)):
        if arr is not None and size is not None and arr.shape[:2] != (int(size[1]), int(size[0])):
            r.errors.add(doc.error(("image", "size"), f"{FILES[name]} of {arr.shape[1]} x "
                                   f"{arr.shape[0]} px", f"the size {int(size[0])} x "
                                   f"{int(size[1])} px"))
    demo_id = r.text(("id",))
    if demo_id and demo_id != folder.name:
        r.errors.add(doc.error(("id",), repr(demo_id), f"the folder's name '{folder.name}'"))
    fields = {"task": r.text(("task",)), "category": r.text(("category",)),
              "source": r.text(("source",), SOURCES),
              "contact_px": r.array(("contact_px",), (2,)),
              "trajectory_px": r.array(("trajectory_px",), (None, 2)),
              "direction_px": r.array(("direction_px",), (2,)),
              "T_world_obj": r.array(("T_world_obj",), (4, 4), optional=True),
              "contact_obj": r.array(("contact_obj",), (3,), optional=True),
              "trajectory_obj": r.array(("trajectory_obj",), (None, 3), optional=True)}
    d = fields["direction_px"]
    if d is not None and not math.isclose(float(np.linalg.norm(d)), 1.0, abs_tol=1e-3):
        r.errors.add(doc.error(("direction_px",), f"a vector of length {np.linalg.norm(d):.4f}",
                               "a unit vector"))
    motion = r.get(("motion",), "a mapping", optional=True) or {}
    if not isinstance(motion, dict):
        r.errors.add(doc.error(("motion",), repr(motion), "a mapping"))
        motion = {}
    if "joint" in motion and motion["joint"] not in JOINTS:
        r.errors.add(doc.error(("motion", "joint"), repr(motion["joint"]),
                               "one of " + ", ".join(JOINTS)))
    prov = r.get(("provenance",), "a mapping", optional=True) or {}
    r.errors.raise_if_any()
    assert rgb is not None and mask is not None and size is not None
    image = ObjectImage(rgb=cv2.cvtColor(rgb, cv2.COLOR_BGR2RGB), mask=mask > 127, depth=depth,
                        K=K, T_world_cam=T_cam,
                        origin_px=(0, 0) if origin is None else (int(origin[0]), int(origin[1])))
    return Demonstration(id=demo_id, image=image, motion=dict(motion),
                         provenance=dict(prov) if isinstance(prov, dict) else {},
                         **fields)  # type: ignore[arg-type]
