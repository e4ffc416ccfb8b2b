"""mplib (the planner ManiSkill uses) on MotionBenchMaker problems, with its own collision
checking (FCL) and the same robot description as ours (pybullet_data's Panda).

mplib 0.2.1 requires numpy < 2 and crashes (segfault in ``mplib.Planner``) under the numpy 2
that this project's venv needs (opencv-python-headless 5, pinocchio's cmeel-boost), so it runs
in a venv of its own, as a worker process spoken to in JSON lines: this file is both the
client (``MplibPlanner``, in the project's venv) and the worker (``python mbm_mplib.py``, in
the mplib venv; stdlib + numpy + mplib only).  ``ensure_venv`` creates that venv with pip.

mplib refuses ``link6.obj`` of pybullet_data's Panda (the OBJ has line elements), so the
description is copied with the line elements removed; the SRDF is written from the scene's
allowed-collision matrix (the self-collision filter MotionBenchMaker itself uses).
"""

from __future__ import annotations

import hashlib
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np

MOVE_GROUP = "panda_hand"
DEFAULT_VENV = Path.home() / ".cache" / "adl-exec" / "mplib-venv"


class MplibUnavailable(RuntimeError):
    """mplib cannot be run here (no venv, the worker does not start), with the reason."""


# --- the robot description (client side) -----------------------------------------------------
def cleaned_description(urdf: str, folder: Path | None = None) -> Path:
    """A copy of ``urdf``'s folder whose OBJ meshes have no line (``l``) elements."""
    src = Path(urdf).parent
    tag = hashlib.sha1(Path(urdf).read_bytes()).hexdigest()[:10]
    dst = folder or Path(tempfile.gettempdir()) / f"adl_exec_mplib_panda_{tag}"
    target = dst / Path(urdf).name
    if target.is_file():
        return target
    dst.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="mplib_panda_", dir=dst.parent))
    shutil.copytree(src, tmp, dirs_exist_ok=True)
    for obj in tmp.rglob("*.obj"):
        lines = obj.read_text(errors="replace").splitlines(keepends=True)
        obj.write_text("".join(ln for ln in lines if not ln.startswith("l ")))
    try:
        os.replace(tmp, dst)              # atomic: two processes may prepare it at once
    except OSError:
        shutil.rmtree(tmp, ignore_errors=True)
    return target


def write_srdf(urdf: Path, allowed_pairs: Iterable[frozenset[str]]) -> Path:
    """An SRDF beside ``urdf`` disabling the self-collision of every allowed link pair."""
    pairs = sorted(tuple(sorted(p)) for p in allowed_pairs if len(p) == 2)
    body = "".join(f"  <disable_collisions link1={quoteattr(a)} link2={quoteattr(b)} "
                   f"reason=\"Default\"/>\n" for a, b in pairs)
    text = f"<?xml version=\"1.0\"?>\n<robot name=\"panda\">\n{body}</robot>\n"
    tag = hashlib.sha1(text.encode()).hexdigest()[:10]
    path = urdf.with_name(f"{urdf.stem}_{tag}.srdf")
    if not path.is_file():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)
    return path


def venv_python(venv: Path = DEFAULT_VENV) -> Path:
    return Path(os.environ.get("ADL_MPLIB_PYTHON", str(venv / "bin" / "python")))


def ensure_venv(venv: Path = DEFAULT_VENV) -> Path:
    """Create ``venv`` with mplib (pip, from the package registry) unless it has it already."""
    py = venv / "bin" / "python"
    if not py.is_file():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    if subprocess.run([str(py), "-c", "import mplib"], capture_output=True).returncode != 0:
        subprocess.run([str(py), "-m", "pip", "install", "-q", "mplib"], check=True)
    return py


# --- the client (project venv) ----------------------------------------------------------------
class MplibPlanner:
    """mplib's RRTConnect + simplify (``OMPLPlanner.plan``) and its TOPP time parameterisation,
    with the same velocity / acceleration limits and time step as our free motions."""

    name = "mplib"

    def __init__(self, urdf: str, allowed_pairs: Iterable[frozenset[str]], finger_width: float,
                 vel_limits: np.ndarray, acc_limits: np.ndarray, dt: float, budget_s: float,
                 python: Path | None = None) -> None:
        self.python = python or venv_python()
        if not Path(self.python).is_file():
            raise MplibUnavailable(f"no mplib venv at {self.python} (create it with "
                                   "benchmarks/mbm.py --setup-mplib, or set ADL_MPLIB_PYTHON)")
        clean = cleaned_description(urdf)
        self.config = {"urdf": str(clean), "srdf": str(write_srdf(clean, allowed_pairs)),
                       "finger": float(finger_width) / 2.0, "dt": float(dt),
                       "budget_s": float(budget_s),
                       "vel": np.asarray(vel_limits, float).tolist(),
                       "acc": np.asarray(acc_limits, float).tolist()}
        self.timeout_s = float(budget_s) + 60.0
        self._proc: subprocess.Popen[str] | None = None
        self._scene: list[dict] = []

    def _start(self) -> subprocess.Popen[str]:
        if self._proc is None or self._proc.poll() is not None:
            self._proc = subprocess.Popen([str(self.python), str(Path(__file__).resolve())],
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                          stderr=subprocess.DEVNULL, text=True, bufsize=1)
            reply = self._call({"cmd": "init", **self.config}, started=True)
            if not reply.get("ok"):
                raise MplibUnavailable(f"mplib worker: {reply.get('reason')}")
        return self._proc

    def _call(self, msg: dict, started: bool = False) -> dict:
        proc = self._proc if started else self._start()
        assert proc is not None and proc.stdin is not None and proc.stdout is not None
        timed_out = False
        try:
            proc.stdin.write(json.dumps(msg) + "\n")
            proc.stdin.flush()
            ready, _, _ = select.select([proc.stdout], [], [], self.timeout_s)
            timed_out = not ready
            line = proc.stdout.readline() if ready else ""
        except OSError:          # a broken pipe: the worker is gone
            line = ""
        if not line:
            proc.kill()
            code = proc.wait()
            self._proc = None
            why = f"no answer in {self.timeout_s:.0f} s" if timed_out else f"exit code {code}"
            raise MplibUnavailable(f"mplib worker died ({why}) on '{msg['cmd']}'")
        return dict(json.loads(line))

    def close(self) -> None:
        if self._proc is not None and self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait()
        self._proc = None

    def set_scene(self, primitives: list) -> None:
        """Replace the world's obstacles with ``primitives`` (mbm_problems.Primitive)."""
        self._scene = [{"name": p.name, "kind": p.kind, "dims": list(p.dims),
                        "position": np.asarray(p.position, float).tolist(),
                        "quat_xyzw": np.asarray(p.quat_xyzw, float).tolist()}
                       for p in primitives]
        self._call({"cmd": "scene", "primitives": self._scene})

    def collisions(self, q: np.ndarray) -> list[str]:
        """mplib's own view of configuration ``q``: the colliding link / object pairs."""
        return list(self._call({"cmd": "check", "q": np.asarray(q, float).tolist()})["hits"])

    def plan(self, q_start: np.ndarray, q_goal: np.ndarray) -> dict:
        """{"ok", "reason", "seed_ms", "total_ms", "q" (dense timed path, rad)}; times are
        measured inside the worker (no inter-process overhead)."""
        if self._proc is None and self._scene:       # restarted after a crash: same scene
            self._call({"cmd": "scene", "primitives": self._scene})
        out = self._call({"cmd": "plan", "start": np.asarray(q_start, float).tolist(),
                          "goal": np.asarray(q_goal, float).tolist()})
        if "q" in out:
            out["q"] = np.asarray(out["q"], float)
        return out


# --- the worker (mplib venv) ------------------------------------------------------------------
class _Worker:
    def __init__(self, cfg: dict) -> None:
        import mplib
        from mplib.collision_detection import fcl

        self.fcl, self.Pose = fcl, mplib.Pose
        self.planner = mplib.Planner(cfg["urdf"], MOVE_GROUP, srdf=cfg["srdf"],
                                     joint_vel_limits=np.array(cfg["vel"]),
                                     joint_acc_limits=np.array(cfg["acc"]))
        self.finger, self.dt, self.budget = cfg["finger"], cfg["dt"], cfg["budget_s"]
        self.ndof = len(self.planner.user_joint_names)
        self.objects: list[str] = []

    def full(self, q: list[float]) -> np.ndarray:
        out = np.full(self.ndof, self.finger)
        out[:7] = q
        return out

    def scene(self, prims: list[dict]) -> dict:
        world = self.planner.planning_world
        for name in self.objects:
            world.remove_object(name)
        self.objects = []
        for p in prims:
            d = p["dims"]
            geom = (self.fcl.Box(*d) if p["kind"] == "box" else
                    self.fcl.Cylinder(d[1], d[0]) if p["kind"] == "cylinder" else   # r, length
                    self.fcl.Sphere(d[0]))
            x, y, z, w = p["quat_xyzw"]
            pose = self.Pose(np.array(p["position"]), np.array([w, x, y, z]))
            world.add_object(self.fcl.FCLObject(p["name"], pose,
                                                [self.fcl.CollisionObject(geom)], [self.Pose()]))
            self.objects.append(p["name"])
        return {"ok": True}

    def check(self, q: list[float]) -> dict:
        hits = self.planner.check_for_collision(self.planner.planning_world.check_collision,
                                                self.full(q))
        return {"hits": [f"{c.link_name1} vs {c.link_name2 or c.object_name2}" for c in hits]}

    def plan(self, start: list[float], goal: list[float]) -> dict:
        t0 = time.perf_counter()
        self.planner.robot.set_qpos(self.full(start), True)
        result: tuple[str, Any] = self.planner.planner.plan(
            np.array(start), [np.array(goal)], time=self.budget, range=0.1, simplify=True)
        status, path_ = result
        seed_ms = (time.perf_counter() - t0) * 1e3
        if status != "Exact solution":
            return {"ok": False, "reason": f"mplib: {status}", "seed_ms": seed_ms,
                    "total_ms": seed_ms}
        path = np.asarray(path_, float)
        if path.shape[-1] != 7:
            path = path.T
        _, pos, _, _, _ = self.planner.TOPP(path, self.dt)
        total_ms = (time.perf_counter() - t0) * 1e3
        return {"ok": True, "reason": "", "seed_ms": seed_ms, "total_ms": total_ms,
                "waypoints": len(path), "q": np.asarray(pos, float).tolist(),
                "own_clearance_m": round(self.clearance(np.asarray(pos, float)), 5),
                "own_clearance_polyline_m": round(self.clearance(densify(path)), 5)}

    def clearance(self, q: np.ndarray) -> float:
        """Smallest robot-obstacle distance (m) over the samples ``q`` in mplib's own model
        (FCL; -1 where in collision)."""
        best = np.inf
        for qk in q:
            self.planner.robot.set_qpos(self.full(list(qk)), True)
            best = min(best, float(self.planner.planning_world.distance_to_robot_collision()))
        return best


def densify(path: np.ndarray, step: float = 0.01) -> np.ndarray:
    """The polyline ``path`` (K x 7) sampled at most ``step`` rad apart per joint."""
    out = [path[0]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
        out += [a + (b - a) * (k / n) for k in range(1, n + 1)]
    return np.array(out)


def worker_main() -> int:
    """Serve JSON-line requests on stdin; mplib's own prints go to stderr."""
    out = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    w: _Worker | None = None
    for line in sys.stdin:
        msg: dict[str, Any] = json.loads(line)
        try:
            if msg["cmd"] == "init":
                w = _Worker(msg)
                reply: dict[str, Any] = {"ok": True}
            elif w is None:
                reply = {"ok": False, "reason": "not initialised"}
            elif msg["cmd"] == "scene":
                reply = w.scene(msg["primitives"])
            elif msg["cmd"] == "check":
                reply = w.check(msg["q"])
            else:
                reply = w.plan(msg["start"], msg["goal"])
        except Exception as err:  # noqa: BLE001 - reported to the client, which records it
            reply = {"ok": False, "reason": f"mplib error: {type(err).__name__}: {err}",
                     "hits": [f"error: {err}"]}
        out.write(json.dumps(reply) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(worker_main())
