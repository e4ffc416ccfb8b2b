"""``adl-exec serve``: the executive waiting for commands (where a voice or BCI front end plugs in).

Commands arrive as text lines on standard input and on a local socket -- a UNIX socket (mode
0600: only this user) or TCP bound to 127.0.0.1 only, where a connection must first send
``auth TOKEN``.  Each command gets one JSON line back:

* a task phrase ("open the door") starts that task in the background; while one runs, a second
  is refused; an unknown phrase gets the closest known phrases as suggestions;
* ``stop`` brakes and safe-stops whatever runs, at once, and answers with the stop latency
  (stop command to arm at standstill, sim seconds) once the arm stands still;
* ``pause`` / ``resume``; ``done`` (the user signals "the bite is taken": passed on to the
  running task's skills, it never stops the task);
* ``status`` (running node, symbolic state, sim time, last outcome);
* ``help``; ``quit`` (stops a running task first).
"""

from __future__ import annotations

import json
import os
import secrets
import socket
import socketserver
import sys
import threading
from pathlib import Path
from typing import Any, TextIO

from adl_exec.console import ConsoleReporter
from adl_exec.controls import COMMANDS, Controls
from adl_exec.registry import SkillRegistry
from adl_exec.triggers import NoTaskMatch, discover_tasks, match_task

HELP = ("commands: a task phrase (e.g. 'open the door'), stop, pause, resume, "
        "done (the bite is taken), status, help, quit")


class Executive:
    """One task at a time, started by phrase, controlled by commands from any thread."""

    def __init__(self, trees_dir: str | Path, registry: SkillRegistry | None = None,
                 runs_root: str | Path = "runs", seed: int = 0, faults: list | None = None,
                 console: ConsoleReporter | None = None, **run_kwargs: Any) -> None:
        self.trees_dir = Path(trees_dir)
        self.registry = registry or SkillRegistry()
        self.runs_root, self.seed, self.faults = runs_root, seed, list(faults or [])
        self.console = console or ConsoleReporter(None)
        self.run_kwargs = run_kwargs
        self.lock = threading.Lock()
        self.controls: Controls | None = None
        self.thread: threading.Thread | None = None
        self.task = ""
        self.last: dict[str, Any] = {}
        self.closed = threading.Event()

    def running(self) -> bool:
        return self.thread is not None and self.thread.is_alive()

    def handle(self, line: str) -> dict[str, Any]:
        """Execute one command line; returns the JSON-able reply."""
        text = line.strip()
        word = text.lower()
        if not text:
            return {"ok": False, "error": "empty command", "help": HELP}
        if word in ("help", "?"):
            tasks = discover_tasks(self.trees_dir)
            return {"ok": True, "message": HELP,
                    "tasks": {t.task: t.triggers for t in tasks}}
        if word == "status":
            return self.status()
        if word in COMMANDS:
            return self.command(word)
        if word in ("quit", "exit"):
            reply = self.command("stop") if self.running() else {"ok": True}
            self.closed.set()
            return {**reply, "message": "bye"}
        return self.start(text)

    def status(self) -> dict[str, Any]:
        with self.lock:
            if self.running() and self.controls is not None:
                return {"ok": True, "running": True, "task": self.task,
                        **self.controls.status()}
            return {"ok": True, "running": False, "last": self.last}

    def command(self, word: str) -> dict[str, Any]:
        with self.lock:
            controls = self.controls if self.running() else None
        if controls is None:
            return {"ok": word == "stop", "message": f"nothing is running ({word} ignored)"}
        controls.send(word, source="the user (serve)")
        if word != "stop":
            return {"ok": True, "message": f"{word} sent to {self.task}"}
        result = controls.wait_stopped(15.0)
        if result is None:
            return {"ok": False, "error": "stop sent, but no standstill reported within 15 s"}
        return {"ok": True, "message": f"stopped {self.task}: arm at standstill",
                "latency_s": result.get("latency_s"), "stop": result}

    def start(self, text: str) -> dict[str, Any]:
        try:
            entry = match_task(text, discover_tasks(self.trees_dir))
        except NoTaskMatch as exc:
            return {"ok": False, "error": str(exc), "suggestions": exc.suggestions}
        with self.lock:
            if self.running():
                return {"ok": False, "error": f"refused: {self.task} is running; say 'stop' "
                                              "first or wait for it to finish"}
            self.controls = Controls()
            self.task = entry.task
            self.thread = threading.Thread(target=self._run, args=(entry.path, self.controls),
                                           name=f"task-{entry.task}", daemon=True)
            self.thread.start()
        return {"ok": True, "message": f"started {entry.task}", "task": entry.task}

    def _run(self, tree: Path, controls: Controls) -> None:
        from adl_exec.runner import run_task
        try:
            summary = run_task(tree, seed=self.seed, registry=self.registry,
                               runs_root=self.runs_root, console=self.console,
                               controls=controls, faults=self.faults, **self.run_kwargs)
            self.last = {k: summary.get(k) for k in ("task", "outcome", "success", "reason",
                                                     "stop", "out_dir", "sim_s")}
        except Exception as exc:   # bad files etc.: reported through status, never a crash
            self.last = {"task": self.task, "outcome": "crash", "reason": f"{exc}"}
        controls.report_stopped(controls.stop_result or {})

    def wait(self, timeout: float | None = None) -> None:
        t = self.thread
        if t is not None:
            t.join(timeout)


def _reply(reply: dict[str, Any]) -> str:
    return json.dumps(reply, default=str) + "\n"


class _Handler(socketserver.StreamRequestHandler):
    def handle(self) -> None:
        server: Any = self.server
        authed = server.token is None
        for raw in self.rfile:
            line = raw.decode("utf-8", "replace").strip()
            if not authed:
                if line == f"auth {server.token}":
                    authed = True
                    self.wfile.write(_reply({"ok": True, "message": "authenticated"}).encode())
                    continue
                self.wfile.write(_reply({"ok": False, "error": "send 'auth TOKEN' first"})
                                 .encode())
                return
            self.wfile.write(_reply(server.executive.handle(line)).encode())
            if server.executive.closed.is_set():
                return


class _Unix(socketserver.ThreadingMixIn, socketserver.UnixStreamServer):
    daemon_threads = True


class _TCP(socketserver.ThreadingMixIn, socketserver.TCPServer):
    daemon_threads = True
    allow_reuse_address = True


def open_listener(executive: Executive, unix_path: str | None = None, tcp_port: int | None = None,
                  token: str | None = None) -> tuple[socketserver.BaseServer, str]:
    """A socket server for ``executive``: (server, how to reach it).  TCP binds 127.0.0.1 only
    and always needs a token (a random one when none is given)."""
    if tcp_port is not None:
        server: Any = _TCP(("127.0.0.1", tcp_port), _Handler)
        server.token = token or secrets.token_hex(16)
        where = f"tcp 127.0.0.1:{server.server_address[1]} token {server.token}"
    else:
        path = Path(unix_path or f"/tmp/adl-exec-{os.getuid()}.sock")
        if path.exists():
            probe = socket.socket(socket.AF_UNIX)
            try:
                probe.connect(str(path))
            except OSError:
                path.unlink()          # a stale socket from a dead server
            else:
                probe.close()
                raise OSError(f"another adl-exec serve is listening on {path}")
        old = os.umask(0o177)
        try:
            server = _Unix(str(path), _Handler)
        finally:
            os.umask(old)
        server.token = token
        where = f"unix {path}"
    server.executive = executive
    threading.Thread(target=server.serve_forever, name="serve-socket", daemon=True).start()
    return server, where


def serve(executive: Executive, stdin: TextIO = sys.stdin, stdout: TextIO = sys.stdout,
          unix_path: str | None = None, tcp_port: int | None = None,
          token: str | None = None) -> int:
    """Serve until ``quit`` (or end of input with no socket); returns the exit code."""
    server, where = open_listener(executive, unix_path, tcp_port, token)
    stdout.write(_reply({"ok": True, "message": f"adl-exec serve: listening on {where}; "
                                                + HELP}))
    stdout.flush()
    try:
        for line in stdin:
            if not line.strip():
                continue
            stdout.write(_reply(executive.handle(line)))
            stdout.flush()
            if executive.closed.is_set():
                break
        else:                          # stdin closed: keep serving the socket until quit
            executive.closed.wait()
    except KeyboardInterrupt:
        executive.handle("stop")
    finally:
        if executive.running():
            executive.handle("stop")
            executive.wait(30)
        server.shutdown()
        server.server_close()
        if isinstance(server, _Unix):
            Path(server.server_address).unlink(missing_ok=True)
    return 0
