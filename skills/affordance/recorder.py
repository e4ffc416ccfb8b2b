"""A demonstration from a run of a task's tree (``adl-exec memory record``).

The tree runs in process (adl_exec.runner.run_task) with its backend factory wrapped so that,
right after the backend is built and before the tree starts, one frame is taken through the
skills' own camera.  From the run's record (events.jsonl) come the part the tree perceived
(detect_part's output), the contact and the post-contact path of the hand (followPart's
``tcp_path``: the TCP by forward kinematics, the first point where the gripper closed, until
it lets go) and how far the part moved as the robot sensed it -- or, for a run whose
successful action is ``pick``, the object and its lift (skills/affordance/pick_record.py).
The object's mask is cut from the first frame's depth (skills/affordance/segment.py).
Nothing the robot could not know is stored: no body ids, no true joint values.
"""

from __future__ import annotations

import json
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from adl_exec.console import ConsoleReporter
from adl_exec.registry import load_backend_factory
from adl_exec.runner import run_task
from adl_exec.triggers import default_trees_dir, discover_tasks, match_task
from skills.affordance.demo import Demonstration, direction_of, save
from skills.affordance.image import ObjectImage, crop, project
from skills.affordance.pick_record import (
    PickEvidence,
    cylinder_mask,
    lift_path,
    pick_demonstration,
    pick_evidence,
)
from skills.affordance.segment import object_mask
from skills.perception.articulated import detect_parts
from skills.perception.articulated_types import PartEstimate
from skills.perception.frame import RGBDFrame

CATEGORIES = ("drawer", "cabinet", "microwave", "door", "fridge", "oven", "mug", "bowl",
              "bottle", "cup", "box")


@dataclass
class RecordResult:
    """One seed's outcome: the run's outcome, the record's id or why none was made."""

    seed: int
    outcome: str
    demo_id: str | None = None
    why: str = ""
    folder: Path | None = None


class _FirstFrame:
    """A backend factory that builds the world's backend, then takes one camera frame."""

    def __init__(self) -> None:
        self.frame: RGBDFrame | None = None
        self.T_world_base: np.ndarray | None = None
        self.model: Any = None          # the robot model (forward kinematics of a pick's lift)

    def __call__(self, world: dict[str, Any], world_path: Any, seed: int, gui: bool) -> Any:
        backend = load_backend_factory(str(world.get("backend")))(world, world_path, seed, gui)
        devices = backend.devices()
        # the frame must not change the run: the simulated sensor's noise generator is put
        # back, so the tree's first capture draws the same noise as a run without recording
        rng = getattr(getattr(backend, "camera", None), "rng", None)
        state = rng.bit_generator.state if isinstance(rng, np.random.Generator) else None
        self.frame = devices.camera.capture()
        if state is not None and rng is not None:
            rng.bit_generator.state = state
        self.T_world_base = np.array(devices.model.T_world_base, float)
        self.model = devices.model
        return backend


def category_of(task_text: str, task_name: str) -> str:
    """The object noun of a task: a known category named in its text or name, else the
    name's last word (``open_drawer`` -> drawer)."""
    words = (task_text + " " + task_name.replace("_", " ")).lower().split()
    for w in words:
        if w in CATEGORIES:
            return w
    return task_name.split("_")[-1]


def object_frame(point: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """T_world_obj (4, 4): origin the face centre, x its normal (toward the robot), z up
    (orthogonalised), y = z x x (the face's u)."""
    x = np.asarray(normal, float) / np.linalg.norm(normal)
    z = np.array([0.0, 0.0, 1.0]) - x[2] * x
    z /= np.linalg.norm(z)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(z, x), z, point
    return T


def circle_centre(xy: np.ndarray) -> np.ndarray | None:
    """Least-squares circle centre (2,) of points (N, 2) (Kasa fit), None when they are too
    few or on a line."""
    if len(xy) < 3:
        return None
    A = np.c_[2 * xy, np.ones(len(xy))]
    b = (xy ** 2).sum(axis=1)
    sol, _, rank, _ = np.linalg.lstsq(A, b, rcond=None)
    if rank < 3:
        return None
    return np.asarray(sol[:2], float)


def motion_of(trajectory_obj: np.ndarray, joint: str) -> dict[str, Any]:
    """``joint``, ``amount`` the hand moved the part (prismatic: m from the contact to the
    end; revolute: deg swept about the circle fitted to the path in the object's horizontal
    plane) and, for a revolute part, ``hinge_side``: where that circle's centre lies along
    the object's y from the contact, as the robot facing the object sees it (+y = z x x is
    its right)."""
    P = np.asarray(trajectory_obj, float)
    out: dict[str, Any] = {"joint": joint}
    if joint != "revolute":
        out["amount"] = round(float(np.linalg.norm(P[-1] - P[0])), 4)
        return out
    c = circle_centre(P[:, :2])
    if c is None:
        out["amount"] = 0.0
        return out
    a0, a1 = (np.arctan2(*(P[i, :2] - c)[::-1]) for i in (0, -1))
    out["amount"] = round(float(abs(np.degrees(np.angle(np.exp(1j * (a1 - a0)))))), 2)
    out["hinge_side"] = "right" if c[1] > P[0, 1] else "left"
    out["hinge_obj"] = [round(float(c[0]), 4), round(float(c[1]), 4)]
    return out


def _events(path: Path) -> list[dict[str, Any]]:
    with open(path) as fh:
        return [json.loads(line) for line in fh if line.strip()]


def run_evidence(events: list[dict[str, Any]]) -> tuple[dict, dict] | str:
    """(the part detect_part gave for the successful motion, followPart's info), or why not."""
    part_log: dict | None = None
    for e in events:
        if e.get("kind") != "skill_call":
            continue
        if e.get("skill") == "detect_part" and e.get("status") == "success":
            part_log = (e.get("outputs") or {}).get("part")
        if e.get("skill") == "followPart" and e.get("status") == "success":
            info = e.get("info") or {}
            if part_log is None:
                return "followPart succeeded before any detect_part"
            if len(info.get("tcp_path") or []) < 2:
                return "followPart's info has no tcp_path of two points"
            return part_log, info
    return "no successful followPart in the run (no part was moved)"


def _matching_part(frame: RGBDFrame, base: np.ndarray, part_log: dict) -> PartEstimate | None:
    """The first frame's perceived part nearest the one the tree used (its handle within
    3 cm), for the object's full front rectangle; None when none is."""
    parts = detect_parts(frame, base[:3, 3])
    if isinstance(parts, str):
        return None
    hc = np.asarray(part_log["handle_centre"], float)
    best = min(parts, key=lambda e: float(np.linalg.norm(e.handle_centre - hc)))
    return best if np.linalg.norm(best.handle_centre - hc) < 0.03 else None


def git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, cwd=Path(__file__).parent, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def _crop_with_path(frame: RGBDFrame, mask: np.ndarray, path_world: np.ndarray) -> ObjectImage:
    """The object's crop, grown to hold the hand's path too (a door's handle swings out of
    the object's box), with the object's mask only."""
    whole = ObjectImage(rgb=frame.rgb, mask=mask, K=frame.K, T_world_cam=frame.T_world_cam)
    uv = np.round(project(whole, path_world)).astype(int)
    h, w = mask.shape
    box = mask.copy()
    u0, v0 = np.clip(uv.min(axis=0), 0, [w - 1, h - 1])
    u1, v1 = np.clip(uv.max(axis=0), 0, [w - 1, h - 1])
    box[v0:v1 + 1, u0:u1 + 1] = True
    img = crop(frame, box)
    (cu, cv), (ch, cw) = img.origin_px, img.shape
    img.mask = mask[cv:cv + ch, cu:cu + cw].copy()
    return img


def demonstration(task_text: str, category: str, demo_id: str, frame: RGBDFrame,
                  T_world_base: np.ndarray, part_log: dict, follow_info: dict,
                  provenance: dict[str, Any]) -> Demonstration:
    """The record of one successful run from its first frame and its logged evidence."""
    part = _matching_part(frame, T_world_base, part_log)
    near = np.asarray(part_log["point"], float)
    mask = object_mask(frame, T_world_base, near_world=None if part else near, part=part)
    path_world = np.asarray(follow_info["tcp_path"], float)
    img = _crop_with_path(frame, mask, path_world)
    traj_px = project(img, path_world)
    T_world_obj = object_frame(near, np.asarray(part_log["normal"], float))
    T_obj_world = np.linalg.inv(T_world_obj)
    traj_obj = path_world @ T_obj_world[:3, :3].T + T_obj_world[:3, 3]
    end = follow_info.get("part") or part_log
    motion = motion_of(traj_obj, str(end.get("joint", part_log.get("joint"))))
    return Demonstration(id=demo_id, task=task_text, category=category, source="robot",
                         image=img, contact_px=traj_px[0], trajectory_px=traj_px,
                         direction_px=direction_of(traj_px), T_world_obj=T_world_obj,
                         contact_obj=traj_obj[0], trajectory_obj=traj_obj, motion=motion,
                         provenance={**provenance,
                                     "mask": "part region" if part else "near the part"})


def record(task_text: str, seed: int, memory_root: str | Path, world: str | Path | None = None,
           trees_dir: str | Path | None = None, runs_root: str | Path = "runs/memory",
           sim_limit: float | None = None,
           tune: dict[str, dict[str, Any]] | None = None) -> RecordResult:
    """Run the task ``task_text`` names on ``world`` with ``seed`` (``tune``: skill -> field
    -> value over the world's skill_params, as ``--tune``); a successful run's demonstration
    is saved under ``memory_root``.  Raises NoTaskMatch / SpecErrors for bad input (before
    anything runs)."""
    entry = match_task(task_text, discover_tasks(trees_dir or default_trees_dir()))
    first = _FirstFrame()
    summary = run_task(entry.path, world_path=world, seed=seed, backend_factory=first,
                       console=ConsoleReporter(None), runs_root=runs_root, sim_limit=sim_limit,
                       hard_exit_on_stall=False, tune=tune)
    outcome = str(summary.get("outcome"))
    if not summary.get("success"):
        return RecordResult(seed, outcome, why=f"the run failed: {summary.get('reason', '')}")
    if first.frame is None or first.T_world_base is None:
        return RecordResult(seed, outcome, why="no first camera frame was taken")
    events = _events(Path(summary["out_dir"]) / "events.jsonl")
    evidence = run_evidence(events)
    picked = pick_evidence(events) if isinstance(evidence, str) else None
    if isinstance(evidence, str) and not isinstance(picked, PickEvidence):
        return RecordResult(seed, outcome, why=f"{evidence}; {picked}")
    world_path = Path(str(summary["world"]))
    demo_id = f"{entry.task}-{world_path.stem}-s{seed}"
    prov = {"world": _repo_relative(world_path), "tree": _repo_relative(entry.path),
            "seed": seed, "commit": git_commit(), "outcome": outcome}
    category = category_of(task_text, entry.task)
    try:
        if isinstance(picked, PickEvidence):
            demo = picked_demonstration(task_text, category, demo_id, first, picked, prov)
        else:
            assert not isinstance(evidence, str)
            demo = demonstration(task_text, category, demo_id, first.frame,
                                 first.T_world_base, evidence[0], evidence[1], prov)
    except ValueError as exc:
        return RecordResult(seed, outcome, why=str(exc))
    return RecordResult(seed, outcome, demo_id, folder=save(demo, memory_root))


def picked_demonstration(task_text: str, category: str, demo_id: str, first: _FirstFrame,
                         ev: PickEvidence, provenance: dict[str, Any]) -> Demonstration:
    """A pick's record: the lift by the robot model's forward kinematics, the object's mask
    (its perceived cylinder's depth points in the first frame), the crop holding the lift."""
    assert first.frame is not None and first.T_world_base is not None
    path_world = lift_path(first.model, ev)
    mask = cylinder_mask(first.frame, ev.base, ev.radius, ev.height)
    img = _crop_with_path(first.frame, mask, path_world)
    return pick_demonstration(task_text, category, demo_id, img, path_world, ev, provenance,
                              np.asarray(first.T_world_base, float)[:3, 3])


def _repo_relative(p: Path) -> str:
    root = default_trees_dir().parent
    try:
        return str(Path(p).resolve().relative_to(root))
    except ValueError:
        return str(p)
