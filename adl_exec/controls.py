"""The command channel between a running task and whoever may stop it (a user, a front end).

Any thread may ``send`` ``stop``, ``pause`` or ``resume`` -- or ``done``, a user event ("the
bite is taken") that never stops the task but lands in the skills' user-event inbox; the run
loop ``poll``s between ticks -- it never blocks on a command -- and ``publish``es its status
(running node, symbolic state, sim time) for ``status`` queries.  ``wait_stopped`` lets the
sender learn the measured stop latency once the arm is at a standstill.
"""

from __future__ import annotations

import queue
import threading
import time
from typing import Any, ClassVar

CONTROL_COMMANDS = ("stop", "pause", "resume")   # act on the run itself
USER_EVENTS = ("done",)                          # only reported to the skills
COMMANDS = CONTROL_COMMANDS + USER_EVENTS


class Controls:
    """Thread-safe commands in, status out, for one task at a time."""

    COMMANDS: ClassVar[tuple[str, ...]] = COMMANDS

    def __init__(self) -> None:
        self._q: queue.SimpleQueue = queue.SimpleQueue()
        self._lock = threading.Lock()
        self._status: dict[str, Any] = {"running": False}
        self._stopped = threading.Event()
        self._stop_pending = threading.Event()
        self.stop_result: dict[str, Any] = {}

    def send(self, command: str, source: str = "user") -> None:
        if command not in COMMANDS:
            raise ValueError(f"unknown command {command!r} (expected one of {COMMANDS})")
        if command == "stop":
            self._stopped.clear()
            self._stop_pending.set()
        self._q.put((command, source, time.time()))

    def stop_requested(self) -> bool:
        """A stop is waiting (cheap; polled while the tick thread waits for a skill)."""
        return self._stop_pending.is_set()

    def poll(self) -> list[tuple[str, str, float]]:
        out = []
        while True:
            try:
                out.append(self._q.get_nowait())
            except queue.Empty:
                return out

    def publish(self, **status: Any) -> None:
        with self._lock:
            self._status = dict(status)

    def status(self) -> dict[str, Any]:
        with self._lock:
            return dict(self._status)

    def acknowledge_stop(self) -> None:
        """The run took the stop in hand (halts may now call skills again)."""
        self._stop_pending.clear()

    def report_stopped(self, result: dict[str, Any]) -> None:
        self._stop_pending.clear()
        self.stop_result = dict(result)
        self._stopped.set()

    def wait_stopped(self, timeout: float) -> dict[str, Any] | None:
        return dict(self.stop_result) if self._stopped.wait(timeout) else None
