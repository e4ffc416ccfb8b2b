"""A hand-annotated demonstration (source ``custom``) from a small YAML file::

    task: open the drawer
    category: drawer
    image: kitchen_drawer.png      # colour image (paths relative to this file)
    mask: kitchen_drawer_mask.png  # the object's pixels (non-zero)
    contact: [212, 148]            # pixel (u right, v down) where the gripper closes
    direction: [0.0, 1.0]          # 2D post-contact direction in the image (any length > 0)
    id: my-drawer                  # optional (default: custom-<the file's stem>)

No depth and no camera: it transfers in 2D only.  Every bad field is a positioned error
(file:line:col): a missing key or file, a pixel outside the image, a zero direction.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from adl_exec.errors import SpecErrors
from adl_exec.yamlpos import Doc, load_yaml
from skills.affordance.demo import Demonstration
from skills.affordance.image import ObjectImage

KEYS = ("task", "category", "image", "mask", "contact", "direction", "id")
ID_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,99}$")


def _vector(doc: Doc, key: str, errors: SpecErrors) -> np.ndarray | None:
    v = doc.data.get(key)
    ok = (isinstance(v, list) and len(v) == 2
          and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v))
    if not ok or not np.all(np.isfinite(np.asarray(v, float))):
        errors.add(doc.error((key,), repr(v), "two numbers [u, v]"))
        return None
    return np.asarray(v, float)


def _image(doc: Doc, key: str, flags: int, errors: SpecErrors) -> np.ndarray | None:
    v = doc.data.get(key)
    if not isinstance(v, str) or not v:
        errors.add(doc.error((key,), repr(v), "the path of a PNG/JPEG file"))
        return None
    path = Path(doc.file).parent / v
    arr = cv2.imread(str(path), flags) if path.is_file() else None
    if arr is None:
        errors.add(doc.error((key,), f"'{v}' ({path} missing or not an image)",
                             "a readable image file"))
    return arr


def load_custom(path: str | Path) -> Demonstration:
    """The demonstration a custom YAML file describes; SpecErrors (all of them) otherwise."""
    doc = load_yaml(path)
    if not isinstance(doc.data, dict):
        raise SpecErrors([doc.error((), type(doc.data).__name__,
                                    "a mapping with " + ", ".join(KEYS[:-1]))])
    errors = SpecErrors()
    for k in doc.data:
        if k not in KEYS:
            errors.add(doc.error((k,), f"unknown key '{k}'", "one of " + ", ".join(KEYS),
                                 key=True))
    for k in KEYS[:-1]:
        if k not in doc.data:
            errors.add(doc.error((), f"no '{k}'", f"a '{k}' entry"))
    texts: dict[str, str] = {}
    for k in ("task", "category"):
        v = doc.data.get(k)
        if k in doc.data and (not isinstance(v, str) or not v.strip()):
            errors.add(doc.error((k,), repr(v), "a non-empty string"))
        texts[k] = str(v or "").strip()
    demo_id = doc.data.get("id", f"custom-{Path(path).stem}")
    if not isinstance(demo_id, str) or not ID_PATTERN.match(demo_id):
        errors.add(doc.error(("id",), repr(demo_id), "a folder name (letters, digits, _ . -)"))
    rgb = _image(doc, "image", cv2.IMREAD_COLOR, errors) if "image" in doc.data else None
    mask = _image(doc, "mask", cv2.IMREAD_GRAYSCALE, errors) if "mask" in doc.data else None
    contact = _vector(doc, "contact", errors) if "contact" in doc.data else None
    direction = _vector(doc, "direction", errors) if "direction" in doc.data else None
    if rgb is not None and mask is not None and rgb.shape[:2] != mask.shape[:2]:
        errors.add(doc.error(("mask",), f"a {mask.shape[1]} x {mask.shape[0]} px mask",
                             f"the image's size, {rgb.shape[1]} x {rgb.shape[0]} px"))
    if contact is not None and rgb is not None:
        h, w = rgb.shape[:2]
        if not (0 <= contact[0] <= w - 1 and 0 <= contact[1] <= h - 1):
            errors.add(doc.error(("contact",), f"pixel {contact.tolist()}",
                                 f"a pixel inside the {w} x {h} image (u < {w}, v < {h})"))
    if direction is not None and float(np.linalg.norm(direction)) < 1e-9:
        errors.add(doc.error(("direction",), "a zero direction", "a non-zero 2D vector"))
    errors.raise_if_any()
    assert rgb is not None and mask is not None and contact is not None
    assert direction is not None
    unit = direction / np.linalg.norm(direction)
    image = ObjectImage(rgb=cv2.cvtColor(rgb, cv2.COLOR_BGR2RGB), mask=mask > 0)
    provenance: dict[str, Any] = {"file": str(path), "image": str(doc.data["image"])}
    return Demonstration(id=str(demo_id), task=texts["task"], category=texts["category"],
                         source="custom", image=image, contact_px=contact,
                         trajectory_px=contact[None, :], direction_px=unit,
                         motion={}, provenance=provenance)
