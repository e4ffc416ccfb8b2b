"""The run's event log: JSON lines, each written and flushed at once so a crash loses nothing.

Each line goes to the file in a single ``write`` system call on an ``O_APPEND`` descriptor
(no user-space buffer), under a lock (watchdog threads log too), so a process killed at any
moment -- even by SIGKILL -- leaves only complete lines behind.
"""

from __future__ import annotations

import json
import os
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from adl_exec.state import describe


class EventLog:
    """Append-only JSON-lines log implementing the EventSink protocol of ``adl_exec.skill``.

    ``sim_clock`` returns the backend's simulated time (set once the backend exists).
    """

    def __init__(self, path: str | Path, sim_clock: Callable[[], float] | None = None,
                 fsync: bool = False) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fd: int | None = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        self._lock = threading.Lock()
        self.sim_clock = sim_clock
        self.fsync = fsync

    def _sim_time(self) -> float | None:
        if self.sim_clock is None:
            return None
        try:
            return round(float(self.sim_clock()), 6)
        except Exception:
            return None

    def event(self, kind: str, **fields: Any) -> None:
        record = {"t_wall": round(time.time(), 6), "t_sim": self._sim_time(), "kind": kind}
        record.update({k: v for k, v in fields.items() if k not in record})
        data = (json.dumps(record, default=lambda v: describe(v), allow_nan=True) + "\n").encode()
        with self._lock:
            if self._fd is None:
                return
            view = memoryview(data)
            while view:                 # one call for any sane line; loop only if cut short
                view = view[os.write(self._fd, view):]
            if self.fsync:
                os.fsync(self._fd)

    def close(self) -> None:
        with self._lock:
            if self._fd is not None:
                os.close(self._fd)
                self._fd = None

    def __enter__(self) -> EventLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
