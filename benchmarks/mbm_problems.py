"""MotionBenchMaker problems: read MoveIt planning-scene and request YAML into plain data.

A problem folder holds ``sceneNNNN.yaml`` (``world.collision_objects``: box / cylinder / sphere
primitives, poses in the robot base frame) and ``requestNNNN.yaml`` (the start joint state and
a joint-space goal in ``goal_constraints``).  A folder of such pairs is one scenario; a folder
of scenario folders is a benchmark.  Every malformed value is a ``SpecErrors`` at file:line:col.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from adl_exec.errors import SpecError, SpecErrors
from adl_exec.yamlpos import Doc, load_yaml

ARM_JOINT_NAMES = tuple(f"panda_joint{i}" for i in range(1, 8))
FINGER_JOINT_NAMES = ("panda_finger_joint1", "panda_finger_joint2")
_SCENE = re.compile(r"scene(\d+)\.yaml$")
# shape_msgs/SolidPrimitive dimensions: box [x, y, z] (full sizes), cylinder [height, radius],
# sphere [radius]
_DIMS = {"box": 3, "cylinder": 2, "sphere": 1}


@dataclass(frozen=True)
class Primitive:
    """One collision primitive, pose in the robot base frame (metres, quaternion x-y-z-w)."""

    name: str
    kind: str                       # "box" | "cylinder" | "sphere"
    dims: tuple[float, ...]         # box: full sizes x, y, z; cylinder: height, radius
    position: np.ndarray            # (3,)
    quat_xyzw: np.ndarray           # (4,)


@dataclass
class MbmProblem:
    scenario: str
    index: int
    scene_file: str
    request_file: str
    primitives: list[Primitive]
    q_start: np.ndarray             # (7,) rad
    q_goal: np.ndarray              # (7,) rad
    fingers_start: tuple[float, ...] = ()     # finger joint values of the request (m)
    # the scene's allowed-collision matrix: pairs of robot link names that may touch
    acm_allowed: set[frozenset[str]] = field(default_factory=set)

    @property
    def key(self) -> str:
        return f"{self.scenario}/{self.index:04d}"


def _get(doc: Doc, path: tuple[Any, ...], kind: Any, what: str) -> Any:
    node: Any = doc.data
    for k in path:
        ok = isinstance(node, dict) and k in node if isinstance(k, str) else \
            isinstance(node, list) and 0 <= k < len(node)
        if not ok:
            raise SpecErrors([doc.error(path, f"no {what} ({'.'.join(map(str, path))})",
                                        key=True)])
        node = node[k]
    if not isinstance(node, kind) or isinstance(node, bool):
        raise SpecErrors([doc.error(path, f"{type(node).__name__} for {what}",
                                    "a " + getattr(kind, "__name__", "value"))])
    return node


def _numbers(doc: Doc, path: tuple[Any, ...], n: int | None, what: str) -> list[float]:
    seq = _get(doc, path, list, what)
    if n is not None and len(seq) != n:
        raise SpecErrors([doc.error(path, f"{len(seq)} numbers for {what}", f"{n}")])
    for i, v in enumerate(seq):
        if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v):
            raise SpecErrors([doc.error(path + (i,), f"{v!r} in {what}", "a finite number")])
    return [float(v) for v in seq]


def _pose(doc: Doc, path: tuple[Any, ...]) -> tuple[np.ndarray, np.ndarray]:
    pos = np.array(_numbers(doc, path + ("position",), 3, "a position"))
    quat = np.array(_numbers(doc, path + ("orientation",), 4, "an orientation (x, y, z, w)"))
    norm = float(np.linalg.norm(quat))
    if norm < 1e-6:
        raise SpecErrors([doc.error(path + ("orientation",), "a zero quaternion",
                                    "a unit quaternion x, y, z, w")])
    return pos, quat / norm


def read_scene(path: Path) -> tuple[list[Primitive], set[frozenset[str]]]:
    """The primitives of a MoveIt planning scene and its allowed robot link pairs."""
    doc = load_yaml(path)
    objects = _get(doc, ("world", "collision_objects"), list, "world.collision_objects")
    prims: list[Primitive] = []
    for i in range(len(objects)):
        base: tuple[Any, ...] = ("world", "collision_objects", i)
        name = str(_get(doc, base + ("id",), str, "an object id"))
        # newer MoveIt: primitive poses relative to the object's own pose
        T_obj = np.eye(4)
        if isinstance(objects[i], dict) and "pose" in objects[i]:
            p, q = _pose(doc, base + ("pose",))
            T_obj[:3, :3], T_obj[:3, 3] = Rotation.from_quat(q).as_matrix(), p
        shapes = _get(doc, base + ("primitives",), list, "primitives")
        poses = _get(doc, base + ("primitive_poses",), list, "primitive_poses")
        if len(poses) != len(shapes):
            raise SpecErrors([doc.error(base + ("primitive_poses",),
                                        f"{len(poses)} poses for {len(shapes)} primitives",
                                        "one pose per primitive")])
        for k in range(len(shapes)):
            kind = _get(doc, base + ("primitives", k, "type"), str, "a primitive type").lower()
            if kind not in _DIMS:
                raise SpecErrors([doc.error(base + ("primitives", k, "type"),
                                            f"primitive type '{kind}'", "box, cylinder or sphere")])
            dims = _numbers(doc, base + ("primitives", k, "dimensions"), _DIMS[kind],
                            f"{kind} dimensions")
            if min(dims) <= 0:
                raise SpecErrors([doc.error(base + ("primitives", k, "dimensions"),
                                            f"dimensions {dims}", "positive sizes")])
            p, q = _pose(doc, base + ("primitive_poses", k))
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = Rotation.from_quat(q).as_matrix(), p
            T = T_obj @ T
            label = name if len(shapes) == 1 else f"{name}:{k}"
            prims.append(Primitive(label, kind, tuple(dims), T[:3, 3].copy(),
                                   Rotation.from_matrix(T[:3, :3]).as_quat()))
    return prims, _acm(doc)


def _acm(doc: Doc) -> set[frozenset[str]]:
    acm = doc.data.get("allowed_collision_matrix") if isinstance(doc.data, dict) else None
    if not acm:
        return set()
    names = _get(doc, ("allowed_collision_matrix", "entry_names"), list, "ACM entry names")
    rows = _get(doc, ("allowed_collision_matrix", "entry_values"), list, "ACM entry values")
    out: set[frozenset[str]] = set()
    for i, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != len(names):
            raise SpecErrors([doc.error(("allowed_collision_matrix", "entry_values", i),
                                        "an ACM row of the wrong length",
                                        f"{len(names)} booleans")])
        out.update(frozenset((str(names[i]), str(names[j]))) for j, v in enumerate(row)
                   if v is True and i != j)
    return out


def read_request(path: Path) -> tuple[np.ndarray, np.ndarray, tuple[float, ...]]:
    """Start (7,) and joint-space goal (7,) of a MoveIt motion-plan request, and the start's
    finger joint values."""
    doc = load_yaml(path)
    js = ("start_state", "joint_state")
    names = [str(n) for n in _get(doc, js + ("name",), list, "start joint names")]
    pos = _numbers(doc, js + ("position",), len(names), "start joint positions")
    by_name = dict(zip(names, pos, strict=True))
    missing = [n for n in ARM_JOINT_NAMES if n not in by_name]
    if missing:
        raise SpecErrors([doc.error(js + ("name",), f"no start value for {missing[0]}",
                                    "all seven panda_joint values")])
    goal: dict[str, float] = {}
    gc = ("goal_constraints", 0, "joint_constraints")
    for k in range(len(_get(doc, gc, list, "joint goal constraints"))):
        jname = str(_get(doc, gc + (k, "joint_name"), str, "a joint name"))
        val = _get(doc, gc + (k, "position"), (int, float), "a joint goal position")
        goal[jname] = float(val)
    missing = [n for n in ARM_JOINT_NAMES if n not in goal]
    if missing:
        raise SpecErrors([doc.error(gc, f"no goal constraint for {missing[0]}",
                                    "all seven panda_joint goals")])
    fingers = tuple(by_name[n] for n in FINGER_JOINT_NAMES if n in by_name)
    return (np.array([by_name[n] for n in ARM_JOINT_NAMES]),
            np.array([goal[n] for n in ARM_JOINT_NAMES]), fingers)


def scenario_dirs(root: Path) -> list[Path]:
    """``root`` itself if it holds scene files, else its sub-folders that do (sorted)."""
    if any(_SCENE.search(p.name) for p in root.glob("scene*.yaml")):
        return [root]
    return sorted(d for d in root.iterdir()
                  if d.is_dir() and any(_SCENE.search(p.name) for p in d.glob("scene*.yaml")))


def scenario_name(folder: Path) -> str:
    """``box_panda`` -> ``box`` (the robot suffix of MotionBenchMaker's folder names)."""
    return folder.name.removesuffix("_panda")


def problem_files(folder: Path) -> list[tuple[int, Path, Path]]:
    """(index, scene file, request file) of every complete pair in ``folder``, by index."""
    out = []
    for scene in sorted(folder.glob("scene*.yaml")):
        m = _SCENE.search(scene.name)
        if m is None:
            continue
        request = folder / f"request{m.group(1)}.yaml"
        if not request.is_file():
            raise SpecErrors([SpecError(str(scene), 1, 1, f"no {request.name} beside it",
                                        "a request file for every scene file")])
        out.append((int(m.group(1)), scene, request))
    return out


def load_problem(scenario: str, index: int, scene: Path, request: Path) -> MbmProblem:
    prims, acm = read_scene(scene)
    q0, q1, fingers = read_request(request)
    return MbmProblem(scenario, index, str(scene), str(request), prims, q0, q1, fingers, acm)


def load_problems(root: Path, limit: int | None = None) -> list[MbmProblem]:
    """Every problem under ``root`` (the first ``limit`` of each scenario), scenario order."""
    if not root.is_dir():
        raise SpecErrors([SpecError(str(root), 1, 1, "no such problem folder",
                                    "a folder of sceneNNNN.yaml / requestNNNN.yaml pairs")])
    dirs = scenario_dirs(root)
    if not dirs:
        raise SpecErrors([SpecError(str(root), 1, 1, "no sceneNNNN.yaml files",
                                    "a folder of scene / request pairs (or of such folders)")])
    problems = []
    for d in dirs:
        files = problem_files(d)
        for index, scene, request in files[:limit] if limit else files:
            problems.append(load_problem(scenario_name(d), index, scene, request))
    return problems
