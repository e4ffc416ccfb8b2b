"""Obstacles carried along in the checks of a planned motion (a door swung with the hand that
pulls it, a drawer's face slid with it), put back where they were afterwards."""

from __future__ import annotations

from collections.abc import Iterable
from types import TracebackType

from adl_exec.geometry import Pose
from skills.motion.scene import PlanningScene


class CarriedObstacles:
    """``with CarriedObstacles(scene, names, keep) as rest:`` -- ``rest`` holds each obstacle's
    pose at the start; on exit they are put back, unless ``keep`` (the plan's end is what the
    robot now believes) -- and always when planning raised, so a failed plan moves nothing."""

    def __init__(self, scene: PlanningScene, names: Iterable[str], keep: bool) -> None:
        self.scene, self.keep = scene, keep
        self.rest: dict[str, Pose] = {n: scene.pose_of(n) for n in names
                                      if n in scene.obstacles}

    def __enter__(self) -> dict[str, Pose]:
        return self.rest

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is not None or not self.keep:
            for name, pose in self.rest.items():
                self.scene.move(name, pose)
