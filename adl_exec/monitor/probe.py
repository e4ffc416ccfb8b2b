"""What the monitor adds to a run's event log: measured values over sim time and camera frames.

``RunProbe`` is the ``monitor=`` hook of ``run_task``: ``attach`` is told the run folder, and
``on_tick`` is called by the tick loop between ticks.  Every ``sample_period_s`` of sim time it
logs a ``sample`` event (joint speeds, the door's and the handle's angles, the spoon's tilt,
food on the spoon, the arm's clearance from the user's head); every ``camera_period_s``, and
after each perception skill call, it renders the head camera (noise-free, on the sim thread:
EGL is thread-bound) into ``monitor/`` of the run folder and logs a ``camera`` event, with
the 3-D points the perception call reported projected onto the picture.  These are the
evaluator's view of the simulation (as in summary.json), shown to a person, never to skills.
Everything it writes goes to ``events.jsonl``, so a replay shows the same.  A probe never
raises into the run: a failure is logged once as an ``error`` event and that part stops.
"""

from __future__ import annotations

import json
import traceback
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np

PERCEPTION_SKILLS = frozenset({"detect_handle", "senseDoor", "detect_mouth",
                               "detect_spoon_in_bowl", "detect_object", "isFoodOnSpoon"})
DEPTH_RANGE_M = (0.3, 2.5)   # colour scale of the depth picture


def _points(value: Any, key: str = "") -> Iterator[tuple[str, list[float]]]:
    """Every 3-vector (a list of three numbers) in a skill's logged outputs, with its key."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _points(v, f"{key}.{k}" if key else str(k))
    elif isinstance(value, list) and len(value) == 3 and \
            all(isinstance(x, int | float) and not isinstance(x, bool) for x in value):
        yield key, [float(x) for x in value]


def project(K: np.ndarray, T_world_cam: np.ndarray,
            p_world: np.ndarray) -> tuple[float, float] | None:
    """Pixel (u, v) of a world point in a camera with intrinsics ``K`` and pose
    ``T_world_cam`` (OpenCV axes); None when the point is behind the camera."""
    T_cam_world = np.linalg.inv(T_world_cam)
    p_cam = T_cam_world[:3, :3] @ p_world + T_cam_world[:3, 3]
    if p_cam[2] <= 1e-6:
        return None
    uvw = K @ p_cam
    return float(uvw[0] / uvw[2]), float(uvw[1] / uvw[2])


def depth_picture(depth: np.ndarray) -> np.ndarray:
    """A colour (BGR) picture of a depth image in metres; no return is black."""
    lo, hi = DEPTH_RANGE_M
    d = np.nan_to_num(depth.astype(np.float32), nan=hi)
    scaled = np.clip((d - lo) / (hi - lo), 0.0, 1.0)
    pic = cv2.applyColorMap((255 * (1.0 - scaled)).astype(np.uint8), cv2.COLORMAP_TURBO)
    pic[~np.isfinite(depth)] = 0
    return pic


class RunProbe:
    """Samples and camera frames of one run at a time (``attach`` starts a new run)."""

    def __init__(self, sample_period_s: float = 0.1, camera_period_s: float = 2.0,
                 on_attach: Callable[[Path], None] | None = None,
                 camera: bool = True) -> None:
        self.sample_period_s = sample_period_s
        self.camera_period_s = camera_period_s
        self.on_attach = on_attach
        self.camera = camera
        self.out: Path | None = None
        self.events: Any = None
        self._reset()

    def _reset(self) -> None:
        self.log_pos = 0
        self.log_rest = b""
        self.next_sample = 0.0
        self.next_frame = 0.0
        self.frames = 0
        self.broken: set[str] = set()
        self.pending: list[dict[str, Any]] = []

    def attach(self, out: Path, events: Any) -> None:
        """A run starts writing ``out/events.jsonl`` through ``events``."""
        self.out, self.events = Path(out), events
        self._reset()
        (self.out / "monitor").mkdir(parents=True, exist_ok=True)
        if self.on_attach is not None:
            self.on_attach(self.out)

    def _read_log(self) -> None:
        """The run's own new log lines: a perception call asks for a frame (read here, in the
        tick thread, so no other thread of this process has to keep up)."""
        assert self.out is not None
        with open(self.out / "events.jsonl", "rb") as fh:
            fh.seek(self.log_pos)
            data = fh.read()
        self.log_pos += len(data)
        *lines, self.log_rest = (self.log_rest + data).split(b"\n")
        for raw in lines:
            if b'"kind": "skill_call"' in raw:
                self.perceived(json.loads(raw))

    def perceived(self, record: dict[str, Any]) -> None:
        """A perception skill call was logged: the next frame shows what it found."""
        if record.get("kind") == "skill_call" and record.get("skill") in PERCEPTION_SKILLS \
                and record.get("status") == "success":
            self.pending.append(record)

    def _guard(self, part: str, fn: Callable[[], None]) -> None:
        if part in self.broken:
            return
        try:
            fn()
        except Exception as exc:
            self.broken.add(part)
            if self.events is not None:
                self.events.event("error", where=f"monitor.{part}", error=repr(exc),
                                  traceback=traceback.format_exc())

    def on_tick(self, backend: Any, deadlines: Any = None) -> None:
        """Between ticks: a sample when due, a camera frame when due or after perception."""
        if self.events is None:
            return
        t = float(backend.time)
        self._guard("log", self._read_log)
        if t + 1e-9 >= self.next_sample:
            self.next_sample = t + self.sample_period_s
            self._guard("sample", lambda: self.events.event("sample", values=measure(backend)))
        if self.camera and getattr(backend, "camera", None) is not None and (
                self.pending or t + 1e-9 >= self.next_frame):
            self.next_frame = t + self.camera_period_s
            found, self.pending = self.pending, []

            def grab() -> None:
                if deadlines is not None:
                    deadlines.call(lambda: self._frame(backend, found), "monitor", "start")
                else:
                    self._frame(backend, found)
            self._guard("camera", grab)

    def _frame(self, backend: Any, found: list[dict[str, Any]]) -> None:
        assert self.out is not None
        cam = backend.camera
        rgb, depth = cam.render()
        K, T = np.asarray(cam.K, float), np.asarray(cam.T_world_cam, float)
        self.frames += 1
        stem = f"f{self.frames:04d}"
        bgr = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR)
        marks = []
        for rec in found:
            for key, p in _points(rec.get("outputs", {})):
                uv = project(K, T, np.asarray(p))
                if uv is None or not (0 <= uv[0] < bgr.shape[1] and 0 <= uv[1] < bgr.shape[0]):
                    continue
                marks.append({"skill": rec.get("skill"), "what": key,
                              "u": round(uv[0], 1), "v": round(uv[1], 1)})
                c = (int(round(uv[0])), int(round(uv[1])))
                cv2.circle(bgr, c, 6, (0, 0, 255), 2)
                cv2.putText(bgr, key, (c[0] + 8, c[1] - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                            (0, 0, 255), 1, cv2.LINE_AA)
        folder = self.out / "monitor"
        cv2.imwrite(str(folder / f"{stem}_rgb.jpg"), bgr, [cv2.IMWRITE_JPEG_QUALITY, 80])
        cv2.imwrite(str(folder / f"{stem}_depth.jpg"), depth_picture(depth),
                    [cv2.IMWRITE_JPEG_QUALITY, 80])
        self.events.event("camera", rgb=f"monitor/{stem}_rgb.jpg",
                          depth=f"monitor/{stem}_depth.jpg",
                          perception=[r.get("skill") for r in found], marks=marks)


def measure(backend: Any) -> dict[str, Any]:
    """The values plotted over sim time (the evaluator's view of the world's entities): joint
    speeds, every articulated part's angle or travel (a door, a drawer, a handle), and for a
    feeding scene the spoon's tilt, the food on it and the clearance from the user's head."""
    out: dict[str, Any] = {}
    robot = getattr(backend, "robot", None)
    if robot is not None and hasattr(robot, "joint_state"):
        _, qd = robot.joint_state()
        qd = np.asarray(qd, float)
        out["joint_speed_max_rad_s"] = round(float(np.max(np.abs(qd))), 4)
        out["joint_speeds_rad_s"] = [round(float(v), 4) for v in qd]
    for entity in dict(getattr(backend, "entities", {}) or {}).values():
        kind = getattr(entity, "kind", "")
        if kind == "articulated":
            for key, value in entity.measures().items():   # read-only: joint angles now
                if "_max_" not in key and isinstance(value, float | int) \
                        and not isinstance(value, bool):
                    out[key] = round(float(value), 4)
        elif kind == "bite_scorer":      # its measures() closes the bite: only read the scene
            out["spoon_tilt_deg"] = round(float(entity.tilt_deg()), 3)
            out["food_on_spoon"] = int(np.asarray(entity.on_spoon()).sum())
            if robot is not None:
                out["head_clearance_m"] = round(float(entity.head_clearance(robot.body)), 4)
    return out
