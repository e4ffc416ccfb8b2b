"""The monitor's copy of the event stream: events.jsonl, read as it grows, fanned out to pages.

The hub follows the run's ``events.jsonl`` (the file the console's run also writes, so the
page shows exactly what the log records), numbers every record (``seq``, over all runs the
hub has followed) and wakes every subscriber (an SSE stream on an asyncio loop).  It adds one
derived field: which tree node a ``skill_call`` belongs to (``node_id`` on the call when a
running leaf may call that skill, else ``calls`` on the leaf's next ``tick_status``), so a
click on a node can show its last call.  ``load`` reads a finished run for a replay.
"""

from __future__ import annotations

import asyncio
import json
import threading
import time
from pathlib import Path
from typing import Any

POLL_S = 0.005            # wall s between looks at a file that has not grown
LINE_LIMIT = 4 << 20      # bytes: a longer line is cut off and reported as broken


class Attributor:
    """Matches skill calls to the leaf that made them, from the ``tree`` and ``tick_status``
    events alone (skill_call records name the skill, not the node)."""

    def __init__(self) -> None:
        self.nodes: dict[str, dict[str, Any]] = {}
        self.running: list[str] = []           # leaf ids, oldest first
        self.pending: list[dict[str, Any]] = []

    def _fits(self, leaf: str, call: dict[str, Any]) -> bool:
        node = self.nodes.get(leaf, {})
        skills = node.get("skills")
        return skills is None or call.get("skill") in skills or call.get("call") == node.get(
            "name")

    def feed(self, rec: dict[str, Any]) -> None:
        """Annotate ``rec`` in place (before it is published)."""
        kind = rec.get("kind")
        if kind == "tree":
            self.nodes = {n["id"]: n for n in rec.get("nodes", [])}
            self.running, self.pending = [], []
        elif kind == "skill_call":
            leaf = next((n for n in reversed(self.running) if self._fits(n, rec)), None)
            if leaf is not None:
                rec["node_id"] = leaf
            else:
                self.pending.append(rec)
        elif kind == "tick_status" and rec.get("id") in self.nodes:
            nid = rec["id"]
            if self.nodes[nid].get("children"):
                return
            if rec.get("status") == "RUNNING":
                if nid not in self.running:
                    self.running.append(nid)
            elif nid in self.running:
                self.running.remove(nid)
            mine = [c for c in self.pending if self._fits(nid, c)]
            if mine:
                self.pending = [c for c in self.pending if c not in mine]
                rec["calls"] = [c["seq"] for c in mine]
                for c in mine:
                    c["node_id"] = nid


class EventHub:
    """All events seen so far, in order, and the subscribers waiting for more."""

    def __init__(self) -> None:
        self.events: list[dict[str, Any]] = []
        self.lock = threading.Lock()
        self.runs: list[Path] = []
        self._subs: set[tuple[asyncio.AbstractEventLoop, asyncio.Event]] = set()
        self._attr = Attributor()
        self._follower: threading.Thread | None = None
        self._stop = threading.Event()

    # --- input ---------------------------------------------------------------------------
    def publish(self, rec: dict[str, Any]) -> None:
        with self.lock:
            rec["seq"] = len(self.events)
            rec.setdefault("run", len(self.runs) - 1)
            self._attr.feed(rec)
            self.events.append(rec)
            subs = list(self._subs)
        for loop, ev in subs:
            try:
                loop.call_soon_threadsafe(ev.set)
            except RuntimeError:        # that loop has closed
                self._subs.discard((loop, ev))

    def _line(self, raw: bytes) -> None:
        try:
            rec = json.loads(raw)
        except ValueError:
            rec = {"kind": "error", "where": "monitor", "error": "unreadable line in events.jsonl"}
        if isinstance(rec, dict):
            self.publish(rec)

    def load(self, path: Path) -> int:
        """Read a finished run's events.jsonl (a replay); the number of records read."""
        self.runs.append(Path(path).parent)
        n0 = len(self.events)
        with open(path, "rb") as fh:
            for raw in fh:
                if raw.strip():
                    self._line(raw)
        return len(self.events) - n0

    def follow(self, path: Path) -> None:
        """Read ``path`` as it grows, on a thread, until its ``run_end`` (or ``close``)."""
        self.stop_following()
        self._stop.clear()
        self.runs.append(Path(path).parent)
        self._follower = threading.Thread(target=self._tail, args=(Path(path),),
                                          name="monitor-tail", daemon=True)
        self._follower.start()

    def _tail(self, path: Path) -> None:
        buf = b""
        fh = None
        while not self._stop.is_set():
            if fh is None:
                try:
                    fh = open(path, "rb")      # noqa: SIM115 - held open while it grows
                except FileNotFoundError:
                    time.sleep(POLL_S)
                    continue
            chunk = fh.read(1 << 16)
            if not chunk:
                time.sleep(POLL_S)
                continue
            buf += chunk
            *lines, buf = buf.split(b"\n")
            if len(buf) > LINE_LIMIT:
                buf = b""
                self._line(b"not json")
            ended = False
            for raw in lines:
                if raw.strip():
                    self._line(raw)
                    ended = ended or b'"kind": "run_end"' in raw
            if ended:
                break
        if fh is not None:
            fh.close()

    def stop_following(self, timeout: float = 2.0) -> None:
        t = self._follower
        if t is not None and t.is_alive():
            self._stop.set()
            t.join(timeout)
        self._follower = None

    def wait_idle(self, timeout: float) -> bool:
        """Block until the follower has read its run's end (tests, the replay)."""
        t = self._follower
        if t is not None:
            t.join(timeout)
            return not t.is_alive()
        return True

    # --- output --------------------------------------------------------------------------
    def since(self, seq: int) -> list[dict[str, Any]]:
        with self.lock:
            return self.events[max(seq, 0):]

    def subscribe(self) -> tuple[asyncio.AbstractEventLoop, asyncio.Event]:
        sub = (asyncio.get_running_loop(), asyncio.Event())
        with self.lock:
            self._subs.add(sub)
        return sub

    def unsubscribe(self, sub: tuple[asyncio.AbstractEventLoop, asyncio.Event]) -> None:
        with self.lock:
            self._subs.discard(sub)
