"""The live monitor's web side in its own process, so the page keeps up with the run.

Skill code holds the interpreter lock for long stretches (a planning call: up to ~0.9 s
measured on the door task), so a web server thread in the run's process answers late.  The
server, the hub and the stream therefore run in a child process (``multiprocessing``, spawn),
which reads the run's events.jsonl as it grows; a pipe carries ``follow PATH`` (a new run
started) to it and each button press back to the run's process, where ``control`` (the run's
``Controls`` or serve's ``Executive.command``) executes it and the reply goes back to the page.
"""

from __future__ import annotations

import itertools
import multiprocessing as mp
import secrets
import threading
import time
from collections.abc import Callable
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from adl_exec.monitor.probe import RunProbe

START_TIMEOUT_S = 60.0     # wall s for the child to import the web stack and listen
REPLY_TIMEOUT_S = 30.0     # wall s a button waits for the run's answer (a stop: standstill)


def _child(token: str, port: int, conn: Connection) -> None:
    """The child process: serve the page until told to close (or the parent goes away)."""
    from adl_exec.monitor.app import make_app
    from adl_exec.monitor.hub import EventHub
    from adl_exec.monitor.server import WebServer

    hub = EventHub()
    send_lock, slots_lock = threading.Lock(), threading.Lock()
    slots: dict[int, tuple[threading.Event, dict[str, Any]]] = {}
    ids = itertools.count()

    def send(msg: tuple) -> None:
        with send_lock:
            conn.send(msg)

    def control(word: str) -> dict[str, Any]:
        rid, done = next(ids), threading.Event()
        slot: dict[str, Any] = {}
        with slots_lock:
            slots[rid] = (done, slot)
        send(("control", rid, word))
        if not done.wait(REPLY_TIMEOUT_S):
            return {"ok": False, "error": f"{word} sent; the run did not answer in "
                                          f"{REPLY_TIMEOUT_S:g} s"}
        return slot["reply"]

    try:
        web = WebServer(make_app(hub, token, control), port)
    except OSError as exc:
        send(("error", str(exc)))
        return
    web.start()
    send(("port", web.port))
    linger = 0.0
    try:
        while True:
            msg = conn.recv()
            if msg[0] == "follow":
                hub.follow(Path(msg[1]))
            elif msg[0] == "reply":
                with slots_lock:
                    done, slot = slots.pop(msg[1], (threading.Event(), {}))
                slot["reply"] = msg[2]
                done.set()
            elif msg[0] == "close":
                linger = float(msg[1])
                break
    except (EOFError, OSError):       # the run's process has gone: stop serving
        pass
    hub.wait_idle(5.0)
    time.sleep(linger)
    hub.stop_following()
    web.stop()


class LiveMonitor:
    """The run's side: a probe to hand to ``run_task`` and the child that serves the page."""

    def __init__(self, control: Callable[[str], dict[str, Any]], port: int = 0,
                 token: str | None = None, camera: bool = True) -> None:
        if not 0 <= port <= 65535:
            raise ValueError(f"--monitor-port {port}: expected a port number 0..65535")
        self.token = token or secrets.token_urlsafe(24)
        self.control = control
        ctx = mp.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_child, args=(self.token, port, child),
                                name="adl-exec-monitor", daemon=True)
        self.port = 0
        self._lock = threading.Lock()
        self.probe = RunProbe(on_attach=lambda out: self._send(("follow",
                                                                str(out / "events.jsonl"))),
                              camera=camera)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}/?token={self.token}"

    def _send(self, msg: tuple) -> None:
        with self._lock:
            self.conn.send(msg)

    def start(self) -> LiveMonitor:
        self.proc.start()
        if not self.conn.poll(START_TIMEOUT_S):
            self.proc.terminate()
            raise RuntimeError("the monitor's web server did not start")
        kind, value = self.conn.recv()
        if kind != "port":
            self.proc.join(5)
            raise OSError(f"monitor: {value}")
        self.port = int(value)
        threading.Thread(target=self._serve_buttons, name="monitor-buttons",
                         daemon=True).start()
        return self

    def _serve_buttons(self) -> None:
        try:
            while True:
                kind, rid, word = self.conn.recv()
                if kind == "control":   # each on its own thread: a stop waits for standstill
                    threading.Thread(target=self._press, args=(rid, word), daemon=True).start()
        except (EOFError, OSError, ValueError):
            return

    def _press(self, rid: int, word: str) -> None:
        try:
            reply = self.control(word)
        except Exception as exc:
            reply = {"ok": False, "error": f"internal error ({type(exc).__name__})"}
        try:
            self._send(("reply", rid, reply))
        except (OSError, ValueError):
            pass

    def close(self, linger_s: float = 0.0) -> None:
        """Stop serving once the page has seen the run's end (after ``linger_s`` more s)."""
        try:
            self._send(("close", linger_s))
        except (OSError, ValueError):
            pass
        self.proc.join(10.0 + linger_s)
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(5)
        self.conn.close()
