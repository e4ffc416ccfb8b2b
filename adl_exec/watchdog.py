"""Watchdogs outside the tree: skill calls with a wall-clock deadline, and a tick-loop monitor.

A skill that never returns from ``start`` would block the tick thread, and with it every
chance to brake.  So skill starts and ticks run on a worker thread and the tick thread waits
at most a deadline; past it, ``SkillHung`` (a BaseException, so no ``except Exception`` in a
behaviour swallows it) reaches the run loop, which brakes and ends the run as a safe stop.
The stuck worker is abandoned (a daemon thread) and a fresh one serves later calls.

The worker thread is also the run's "sim thread": the backend is built on it and every skill
runs on it, because an EGL rendering context (the headless camera) only works on the thread
that created it.  Plain physics calls (step, brake) are safe from the tick thread while the
worker waits.

``StallMonitor`` watches the loop itself: if no heartbeat arrives for ``stall_s`` wall
seconds, it calls ``on_stall`` from its own thread (the loop is stuck, so nobody else can).
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable
from typing import Any


class SkillHung(BaseException):  # noqa: N818 - it is a condition, not an error class
    """A skill did not answer within its wall-clock deadline."""

    def __init__(self, skill: str, phase: str, seconds: float) -> None:
        self.skill, self.phase, self.seconds = skill, phase, seconds
        super().__init__(f"watchdog: skill {skill} did not return from {phase}() within "
                         f"{seconds:g} s (wall); motion braked")


class StopRequested(BaseException):  # noqa: N818
    """A stop command arrived while the tick thread waited for a skill: stop now, not later."""


class _Box:
    __slots__ = ("done", "error", "value")

    def __init__(self) -> None:
        self.done = threading.Event()
        self.value: Any = None
        self.error: BaseException | None = None


class _Worker:
    def __init__(self) -> None:
        self.jobs: queue.SimpleQueue = queue.SimpleQueue()
        self.thread = threading.Thread(target=self._loop, name="skill-worker", daemon=True)
        self.thread.start()

    def _loop(self) -> None:
        while True:
            job = self.jobs.get()
            if job is None:
                return
            fn, box = job
            try:
                box.value = fn()
            except BaseException as exc:  # handed back to the caller, re-raised there
                box.error = exc
            box.done.set()


class DeadlineRunner:
    """Runs callables on a worker thread with a deadline (seconds of wall time)."""

    def __init__(self, start_deadline_s: float = 20.0, tick_deadline_s: float = 5.0,
                 interrupt: Callable[[], bool] | None = None) -> None:
        self.start_deadline_s = start_deadline_s
        self.tick_deadline_s = tick_deadline_s
        self.interrupt = interrupt      # True when a stop must not wait for the skill
        self._worker: _Worker | None = None
        self.replaced = False      # a worker was abandoned: the sim thread is gone
        self._pending: _Box | None = None

    def call(self, fn: Callable[[], Any], skill: str, phase: str,
             deadline: float | None = None) -> Any:
        if deadline is None:
            deadline = self.start_deadline_s if phase == "start" else self.tick_deadline_s
        if self._pending is not None:   # a call a stop left running: let it finish first
            late, self._pending = self._pending, None
            if not late.done.wait(deadline):
                self._abandon()
                raise SkillHung(skill, "an interrupted call", deadline)
        if self._worker is None:
            self._worker = _Worker()
        box = _Box()
        self._worker.jobs.put((fn, box))
        t_end = time.monotonic() + deadline
        while not box.done.wait(min(0.05, max(0.0, t_end - time.monotonic()))):
            if self.interrupt is not None and self.interrupt():
                self._pending = box    # a long planner must not delay a stop: brake now,
                raise StopRequested()  # the next call waits for it (same sim thread)
            if time.monotonic() >= t_end:
                self._abandon()        # it may never come back
                raise SkillHung(skill, phase, deadline)
        if box.error is not None:
            raise box.error
        return box.value

    def _abandon(self) -> None:
        self._worker = None
        self._pending = None
        self.replaced = True

    def drain(self, timeout: float) -> None:
        """Wait for a call a stop interrupted (so the backend can close on its own thread)."""
        if self._pending is not None:
            if self._pending.done.wait(timeout):
                self._pending = None
            else:
                self._abandon()

    def close(self) -> None:
        if self._worker is not None:
            self._worker.jobs.put(None)
            self._worker = None


class StallMonitor:
    """Calls ``on_stall(seconds)`` once if ``beat()`` is not called for ``stall_s`` seconds."""

    def __init__(self, stall_s: float, on_stall: Callable[[float], None]) -> None:
        self.stall_s = stall_s
        self.on_stall = on_stall
        self.fired = False
        self._last = time.monotonic()
        self._paused = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="stall-monitor", daemon=True)

    def start(self) -> StallMonitor:
        self._thread.start()
        return self

    def beat(self) -> None:
        self._last = time.monotonic()

    def _loop(self) -> None:
        period = min(1.0, self.stall_s / 4)
        while not self._stop.wait(period):
            idle = time.monotonic() - self._last
            if idle > self.stall_s and not self.fired:
                self.fired = True
                self.on_stall(idle)

    def stop(self) -> None:
        self._stop.set()
