"""The monitor's web server: uvicorn on 127.0.0.1 only, on a thread, with a random token.

``Monitor`` runs hub, app and server in this process: ``replay`` uses it (no run competes for
the interpreter) and so do the tests; a live run uses ``proc.LiveMonitor``, which runs the
same pieces in a child process.  ``controls_sender`` is what the buttons of ``run --monitor``
call: the run's ``Controls``, as serve's commands use them.
"""

from __future__ import annotations

import secrets
import socket
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import uvicorn

from adl_exec.controls import Controls
from adl_exec.monitor.app import make_app
from adl_exec.monitor.hub import EventHub
from adl_exec.monitor.probe import RunProbe

HOST = "127.0.0.1"      # loopback only: the page can stop the arm


def loopback_socket(port: int = 0) -> socket.socket:
    """A listening TCP socket on 127.0.0.1:``port`` (0: a free port)."""
    if not 0 <= port <= 65535:
        raise ValueError(f"--port {port}: expected a port number 0..65535")
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((HOST, port))
    except OSError as exc:
        sock.close()
        raise OSError(f"cannot listen on {HOST}:{port}: {exc.strerror}") from exc
    sock.listen(64)
    return sock


class WebServer:
    """uvicorn serving ``app`` on a loopback socket, on a daemon thread."""

    def __init__(self, app: Any, port: int = 0) -> None:
        self.sock = loopback_socket(port)
        self.port = int(self.sock.getsockname()[1])
        config = uvicorn.Config(app, log_level="warning", access_log=False, lifespan="off",
                                timeout_graceful_shutdown=1)
        self.server = uvicorn.Server(config)
        self.thread = threading.Thread(target=self.server.run, kwargs={"sockets": [self.sock]},
                                       name="monitor-http", daemon=True)

    def start(self, timeout: float = 10.0) -> None:
        self.thread.start()
        t0 = time.monotonic()
        while not self.server.started and time.monotonic() - t0 < timeout:
            if not self.thread.is_alive():
                raise RuntimeError("the monitor's web server did not start")
            time.sleep(0.01)

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(5.0)
        self.sock.close()


class Monitor:
    """A live monitor: one hub, one web server, a probe to hand to ``run_task``."""

    def __init__(self, control: Callable[[str], dict[str, Any]] | None, port: int = 0,
                 token: str | None = None, mode: str = "live", camera: bool = True) -> None:
        self.token = token or secrets.token_urlsafe(24)
        self.hub = EventHub()
        self.probe = RunProbe(on_attach=lambda out: self.hub.follow(out / "events.jsonl"),
                              camera=camera)
        self.web = WebServer(make_app(self.hub, self.token, control, mode), port)

    @property
    def url(self) -> str:
        return f"http://{HOST}:{self.web.port}/?token={self.token}"

    def start(self) -> Monitor:
        self.web.start()
        return self

    def close(self, linger_s: float = 0.0) -> None:
        """Stop serving (after ``linger_s`` wall seconds, so a page sees the run's end)."""
        self.hub.wait_idle(5.0)
        if linger_s > 0:
            time.sleep(linger_s)
        self.hub.stop_following()
        self.web.stop()


def controls_sender(controls: Controls) -> Callable[[str], dict[str, Any]]:
    """The buttons of ``run --monitor``: the run's own Controls, as serve's commands use them
    (a stop answers once the arm stands still, with the measured latency)."""
    def send(word: str) -> dict[str, Any]:
        status = controls.status()
        if not status.get("running"):
            return {"ok": word == "stop", "message": f"nothing is running ({word} ignored)"}
        controls.send(word, source="the user (monitor)")
        if word != "stop":
            return {"ok": True, "message": f"{word} sent"}
        result = controls.wait_stopped(15.0)
        if result is None:
            return {"ok": False, "error": "stop sent, but no standstill reported within 15 s"}
        return {"ok": True, "message": "stopped: arm at standstill",
                "latency_s": result.get("latency_s"), "stop": result}
    return send


def replay(run_dir: str | Path, port: int = 0, token: str | None = None) -> Monitor:
    """A monitor serving a finished run's events.jsonl (no simulator, no controls)."""
    run = Path(run_dir)
    log = run / "events.jsonl"
    if not log.is_file():
        raise ValueError(f"{run}: no events.jsonl in this folder (is it a run folder?)")
    mon = Monitor(None, port, token, mode="replay")
    mon.hub.load(log)
    return mon
