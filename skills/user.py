"""Skills around the person being helped: wait for them to say something, and look where they are.

waitForUser reads the user-event inbox the runner fills (``ctx.user_events``, from ``adl-exec
serve``'s ``done`` or a simulated user); it never writes to it, so two waits on the same event
do not steal it from each other.  A user who says nothing must not stall the task forever: at
the timeout the wait succeeds anyway (``said`` false), e.g. a bite is then assumed taken.

lookAt points the head camera at a named view of the world file.  The pan-tilt unit is modelled
as instantaneous: the camera is simply put at the new pose, with no motion time and no blur.
"""

from __future__ import annotations

import math
from typing import Any

from adl_exec.interfaces import CameraView, RGBDCamera
from adl_exec.skill import Param, Skill, SkillResult

# what a wait that timed out takes for granted, by event (for its reason)
ASSUMED = {"done": "the bite is taken"}


class WaitForUser(Skill):
    name = "waitForUser"
    description = "Wait until the user says an event (e.g. done), or a timeout in sim seconds."
    params = (Param("event", "str", "in", "what the user should say (usually 'done')"),
              Param("timeout", "float", "in", "sim seconds to wait before carrying on"),
              Param("said", "bool", "out", "true when the user said it, false at the timeout"))
    long_running = True

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        self.event = str(inputs["event"]).strip()
        self.timeout = float(inputs["timeout"])
        if not self.event:
            return SkillResult.failure("no event to wait for (event is empty)")
        if not self.timeout >= 0.0:      # also catches NaN
            return SkillResult.failure(f"timeout must be a number of seconds >= 0, got "
                                       f"{inputs['timeout']!r}")
        self.t0 = self.ctx.time
        self.seen = len(self.ctx.user_events)    # what was said before the wait does not count
        self.paused_at: float | None = None
        return self.tick()

    def _heard(self) -> dict[str, Any] | None:
        """The first matching event since the wait started (None if none yet)."""
        new = self.ctx.user_events[self.seen:]
        return next((e for e in new if e.get("event") == self.event), None)

    def tick(self) -> SkillResult:
        heard = self._heard()
        if heard is not None:
            after = max(float(heard.get("t", self.t0)) - self.t0, 0.0)
            return SkillResult.success(f"the user said {self.event!r} after {after:.1f} s",
                                       said=True)
        waited = self.ctx.time - self.t0
        if self.paused_at is None and waited >= self.timeout - 1e-9:
            assumed = ASSUMED.get(self.event, "carrying on without it")
            return SkillResult.success(f"no {self.event!r} from the user in {self.timeout:g} s: "
                                       f"assuming {assumed}", said=False)
        return SkillResult.running(waited_s=round(waited, 3))

    def pause(self) -> None:
        """A paused task does not use up the user's time to answer."""
        if self.paused_at is None:
            self.paused_at = self.ctx.time

    def resume(self) -> None:
        if self.paused_at is not None:
            self.t0 += self.ctx.time - self.paused_at
            self.paused_at = None

    def halt(self) -> None:
        """Nothing moves while waiting: there is nothing to stop."""
        return None


def _point(value: Any) -> list[float] | None:
    """``value`` as three finite coordinates, None when it is not that."""
    try:
        xyz = [float(v) for v in value]
    except (TypeError, ValueError):
        return None
    return xyz if len(xyz) == 3 and all(math.isfinite(v) for v in xyz) else None


def camera_views(camera: RGBDCamera | None) -> dict[str, CameraView]:
    """The camera's named views (the world file's ``camera.views``); ``default`` is where it
    looked from when the world was built, unless the world names a view so."""
    if camera is None:
        return {}
    return dict(camera.views())


class LookAt(Skill):
    name = "lookAt"
    description = ("Point the head camera at a named view of the world file (camera.views), "
                   "or 'default'; the pan-tilt is modelled as instantaneous.")
    params = (Param("view", "str", "in", "a view name from camera.views, or 'default'"),)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        name = str(inputs["view"])
        camera = self.ctx.camera
        if camera is None:
            return SkillResult.failure("the robot has no camera to point")
        views = camera_views(camera)
        if name not in views:
            return SkillResult.failure(f"no camera view {name!r} (known: "
                                       f"{', '.join(sorted(views))})")
        view = views[name]
        position, target = _point(view.position), _point(view.look_at)
        if position is None or target is None:
            return SkillResult.failure(f"camera view {name!r} needs a position and a look_at "
                                       "of three numbers each")
        try:
            camera.point_at(view)
        except ValueError as exc:    # e.g. looking straight down its up vector
            return SkillResult.failure(f"cannot point the camera at view {name!r}: {exc}")
        return SkillResult.success(f"camera at view {name!r}: from {position} looking at "
                                   f"{target}")
