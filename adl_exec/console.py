"""Live console output: one line per node status change, and the verdict block at the end."""

from __future__ import annotations

import sys
from typing import Any, TextIO

_COLORS = {"SUCCESS": "\033[32m", "FAILURE": "\033[31m", "RUNNING": "\033[33m",
           "HALTED": "\033[35m"}
_RESET = "\033[0m"


class ConsoleReporter:
    """Writes to ``stream`` (None: silent; by default the ``sys.stdout`` of when it is made,
    not of when this module was imported); colours only when the stream is a terminal."""

    def __init__(self, stream: TextIO | None | str = "stdout",
                 color: bool | None = None) -> None:
        if isinstance(stream, str):
            stream = sys.stdout
        self.stream = stream
        isatty = getattr(stream, "isatty", lambda: False)
        self.color = bool(stream is not None and isatty()) if color is None else color

    def _paint(self, text: str, key: str) -> str:
        return f"{_COLORS[key]}{text}{_RESET}" if self.color and key in _COLORS else text

    def write(self, line: str = "") -> None:
        if self.stream is not None:
            self.stream.write(line + "\n")
            self.stream.flush()

    def status(self, t_sim: float, t_wall: float, depth: int, name: str, status: str,
               reason: str = "") -> None:
        tail = f" ({reason})" if reason else ""
        self.write(f"[ sim {t_sim:7.2f}s | wall {t_wall:6.1f}s ] {'  ' * depth}{name}  "
                   f"{self._paint(status, status)}{tail}")

    def verdict(self, summary: dict[str, Any]) -> None:
        ok = summary.get("success")
        head = self._paint("SUCCESS" if ok else "FAILURE", "SUCCESS" if ok else "FAILURE")
        self.write("")
        self.write(f"==== verdict: {head} ====")
        if not ok:
            self.write(f"reason: {summary.get('reason', '')}")
        self.write(f"task {summary.get('task')}  seed {summary.get('seed')}  "
                   f"sim {summary.get('sim_s', 0):.2f} s  wall {summary.get('wall_s', 0):.2f} s")
        actions = summary.get("actions") or []
        if actions:
            width = max(len(a["name"]) for a in actions)
            self.write(f"  {'action':<{width}}  {'status':<8} {'sim s':>8} {'wall s':>8}")
            for a in actions:
                self.write(f"  {a['name']:<{width}}  {a['status']:<8} {a['sim_s']:>8.2f} "
                           f"{a['wall_s']:>8.2f}" + (f"  {a['reason']}" if a.get("reason") else ""))
        measures = summary.get("measures") or {}
        if measures:
            self.write("measures:")
            for k, v in measures.items():
                self.write(f"  {k}: {v}")
        self.write(f"out: {summary.get('out_dir')}")
