"""The run's event log: JSON lines, each written and flushed at once so a crash loses nothing."""

from __future__ import annotations

import json
import os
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
        self._file = self.path.open("a", encoding="utf-8")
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
        line = json.dumps(record, default=lambda v: describe(v), allow_nan=True)
        if self._file.closed:
            return
        self._file.write(line + "\n")
        self._file.flush()
        if self.fsync:
            os.fsync(self._file.fileno())

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()

    def __enter__(self) -> EventLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
