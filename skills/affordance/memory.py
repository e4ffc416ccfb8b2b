"""The affordance memory: every demonstration record under one folder, and its consistency.

``Memory(root)`` loads each ``<root>/<id>/record.yaml`` (skills/affordance/demo.py); a record
that does not load is kept in ``broken`` (its positioned errors) rather than hiding the
others, and ``check()`` lists it with every inconsistency of the loaded ones.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from adl_exec.errors import SpecErrors
from adl_exec.triggers import normalise
from skills.affordance.demo import Demonstration, load
from skills.affordance.image import project

MASK_TOLERANCE_PX = 3.0      # a contact this near the mask counts as on it


def default_memory_dir() -> Path:
    """The memory shipped with the repository: ``memory/`` at its root."""
    return Path(__file__).resolve().parents[2] / "memory"


@dataclass
class Problem:
    """One inconsistency: the record (folder) and what is wrong."""

    where: str
    what: str

    def __str__(self) -> str:
        return f"{self.where}: {self.what}"


@dataclass
class Memory:
    """The records under ``root`` (a missing folder is an empty memory)."""

    root: Path
    demos: list[Demonstration] = field(default_factory=list)
    broken: dict[str, SpecErrors] = field(default_factory=dict)

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.demos, self.broken = [], {}
        if self.root.exists() and not self.root.is_dir():
            raise NotADirectoryError(f"{self.root}: a memory is a folder of records")
        for rec in sorted(self.root.glob("*/record.yaml")):
            try:
                self.demos.append(load(rec.parent))
            except SpecErrors as exc:
                self.broken[str(rec.parent)] = exc

    def __iter__(self) -> Iterator[Demonstration]:
        return iter(self.demos)

    def __len__(self) -> int:
        return len(self.demos)

    def get(self, demo_id: str) -> Demonstration:
        """The record ``demo_id``; KeyError naming the known ids otherwise."""
        for d in self.demos:
            if d.id == demo_id:
                return d
        known = ", ".join(d.id for d in self.demos[:8]) or "none"
        raise KeyError(f"no record '{demo_id}' in {self.root} (records: {known}"
                       f"{', ...' if len(self.demos) > 8 else ''})")

    def by_task(self, task: str) -> list[Demonstration]:
        """The records whose task text is ``task`` (case and punctuation aside)."""
        want = normalise(task)
        return [d for d in self.demos if normalise(d.task) == want]

    def tasks(self) -> dict[str, int]:
        """Task text -> number of records."""
        out: dict[str, int] = {}
        for d in self.demos:
            out[d.task] = out.get(d.task, 0) + 1
        return out

    def check(self) -> list[Problem]:
        """Every problem: unloadable records, duplicate ids, points off the crop or mask,
        non-unit directions, object-frame paths that disagree with the pixel paths."""
        problems = [Problem(where, str(e)) for where, errs in self.broken.items()
                    for e in errs.errors]
        seen: dict[str, int] = {}
        for d in self.demos:
            seen[d.id] = seen.get(d.id, 0) + 1
            problems += [Problem(str(self.root / d.id), w) for w in check_demo(d)]
        problems += [Problem(str(self.root), f"id '{i}' used by {n} records")
                     for i, n in seen.items() if n > 1]
        return problems


def _inside(px: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    P = np.atleast_2d(px)
    return (P[:, 0] >= -0.5) & (P[:, 1] >= -0.5) & (P[:, 0] < shape[1] - 0.5) \
        & (P[:, 1] < shape[0] - 0.5)


def mask_distance(mask: np.ndarray, px: np.ndarray) -> float:
    """Pixels from ``px`` (u, v) to the nearest mask pixel (inf for an empty mask)."""
    vs, us = np.nonzero(mask)
    if len(us) == 0:
        return float("inf")
    return float(np.min(np.hypot(us - px[0], vs - px[1])))


def check_demo(d: Demonstration) -> list[str]:
    """What is wrong with one loaded record (empty when nothing is)."""
    out: list[str] = []
    h, w = d.image.shape
    if d.image.rgb.shape[:2] != (h, w):
        out.append(f"rgb is {d.image.rgb.shape[1]} x {d.image.rgb.shape[0]} px, the mask "
                   f"{w} x {h}")
    if not d.image.mask.any():
        out.append("the mask is empty")
    if not _inside(d.contact_px, (h, w)).all():
        out.append(f"contact {np.round(d.contact_px, 1).tolist()} outside the {w} x {h} crop")
    elif (dist := mask_distance(d.image.mask, d.contact_px)) > MASK_TOLERANCE_PX:
        out.append(f"contact {np.round(d.contact_px, 1).tolist()} is {dist:.1f} px off the "
                   f"mask (at most {MASK_TOLERANCE_PX:g})")
    off = ~_inside(d.trajectory_px, (h, w))
    if off.any():
        out.append(f"{int(off.sum())} of {len(off)} trajectory points outside the crop")
    if len(d.trajectory_px) and np.linalg.norm(d.trajectory_px[0] - d.contact_px) > 0.5:
        out.append("the trajectory does not start at the contact")
    n = float(np.linalg.norm(d.direction_px))
    if abs(n - 1.0) > 1e-3:
        out.append(f"direction of length {n:.4f}, not a unit vector")
    if d.source == "robot":
        missing = [k for k in ("T_world_obj", "contact_obj", "trajectory_obj")
                   if getattr(d, k) is None]
        if missing or d.image.K is None:
            out.append(f"a robot record without {', '.join(missing or ['K'])}")
        elif d.trajectory_obj is not None and len(d.trajectory_obj) != len(d.trajectory_px):
            out.append(f"{len(d.trajectory_obj)} object-frame trajectory points, "
                       f"{len(d.trajectory_px)} in pixels")
        elif d.T_world_obj is not None and d.contact_obj is not None \
                and d.image.T_world_cam is not None:
            p_world = d.T_world_obj[:3, :3] @ d.contact_obj + d.T_world_obj[:3, 3]
            off_px = float(np.linalg.norm(project(d.image, p_world) - d.contact_px))
            if off_px > 1.0:
                out.append(f"the object-frame contact projects {off_px:.1f} px from "
                           f"contact_px (K or a pose disagrees)")
    return out
