"""``adl-exec serve``: the executive waiting for commands (where a voice or BCI front end plugs in).

Commands arrive as text lines on standard input and on a local socket -- a UNIX socket (mode
0600: only this user) or TCP bound to 127.0.0.1 only, where a connection must first send
``auth TOKEN``.  Each command gets one JSON line back:

* a task phrase ("open the door") starts that task in the background; while one runs, a second
  is refused; an unknown phrase gets the closest known phrases as suggestions; a tree path
  starts that tree only when it lies under the allowed folders;
* ``stop`` brakes and safe-stops whatever runs, at once, and answers with the stop latency
  (stop command to arm at standstill, sim seconds) once the arm stands still;
* ``pause`` / ``resume``; ``done`` (the user signals "the bite is taken": passed on to the
  running task's skills, it never stops the task);
* ``status`` (running node, symbolic state, sim time, last outcome);
* ``help``; ``quit`` (stops a running task first, then ends the server).

Safety rules (issue 13):

* tree, domain, world, subtree and fault files load only from the allowed folders (the
  project's ``trees/ domains/ worlds/ faults/``, the folders of files named on the command line
  and ``--allow DIR``); a refused or broken task is answered with file names and positions
  only -- never with text of a file or of an exception, which may quote one;
* a line is at most 64 KiB: on stdin a longer one is refused and serving goes on, on a socket
  it is refused and that connection closed (see adl_exec/serve_socket.py for the connection
  cap, the timeouts and the token rules);
* no input ends the server except ``quit``: typed on stdin, or sent by a socket client that
  is authenticated (TCP: it sent the token; UNIX: it could open the 0600 socket, so it runs as
  this user and could signal the process anyway).  Socket clients keep ``quit`` because a
  ``serve`` whose stdin is closed (a service) has no other clean way to end; a client that only
  wants to leave closes its connection.  Ctrl-C / SIGINT ends it too.
"""

from __future__ import annotations

import sys
import threading
from pathlib import Path
from typing import Any, TextIO

from adl_exec.confine import AllowedRoots, active_roots, check_path, current_roots
from adl_exec.console import ConsoleReporter
from adl_exec.controls import COMMANDS, Controls
from adl_exec.errors import SpecErrors
from adl_exec.registry import SkillRegistry
from adl_exec.serve_io import Limits, encode_reply, stream_lines
from adl_exec.serve_socket import close_listener, open_listener
from adl_exec.triggers import NoTaskMatch, discover_tasks, match_task
from adl_exec.watchdog import StopRequested

__all__ = ["HELP", "Executive", "Limits", "load_problem", "open_listener", "serve"]

HELP = ("commands: a task phrase (e.g. 'open the door'), stop, pause, resume, "
        "done (the bite is taken), status, help, quit")
ECHO_CHARS = 120
"""Longest piece of a client's own line repeated in a reply."""


def _short(text: str) -> str:
    return text if len(text) <= ECHO_CHARS else text[:ECHO_CHARS] + "..."


def _display(path: str | Path) -> str:
    """A path as the user would type it: relative to the working folder when under it."""
    p = Path(path)
    try:
        return str(p.resolve().relative_to(Path.cwd().resolve()))
    except (ValueError, OSError):
        return str(p)


def load_problem(tree: str | Path, exc: BaseException) -> str:
    """What a client is told when ``tree`` does not load: counts, file names and positions,
    never the errors' text (a SpecError may quote a line of whatever file it was pointed at)."""
    run = f"run `adl-exec validate {_display(tree)}`"
    if isinstance(exc, SpecErrors) and exc.errors:
        first = min(exc.errors, key=lambda e: (e.file, e.line, e.col))
        files = sorted({_display(e.file) for e in exc.errors})
        n = len(exc.errors)
        also = f"; files: {', '.join(files[:5])}" if len(files) > 1 else ""
        return (f"the task files have {n} error{'s' if n != 1 else ''} (first at "
                f"{_display(first.file)}:{first.line}:{first.col}{also}); {run}")
    return f"the task files could not be loaded ({type(exc).__name__}); {run}"


def _client_summary(summary: dict[str, Any]) -> dict[str, Any]:
    """The part of a run summary a client sees in ``status``; a crash's reason is cut before
    the exception text (kept in the run folder), which might quote a file."""
    last = {k: summary.get(k) for k in ("task", "outcome", "success", "reason", "stop",
                                         "out_dir", "sim_s")}
    if last.get("outcome") == "crash":
        head = str(last.get("reason") or "the run crashed").split(":")[0]
        last["reason"] = f"{head}; details in {last.get('out_dir')}/summary.json"
    return last


class Executive:
    """One task at a time, started by phrase, controlled by commands from any thread.

    ``roots`` are the folders task files may come from (default: the active roots, see
    adl_exec/confine.py); every load by this executive, also in its task threads, uses them."""

    def __init__(self, trees_dir: str | Path, registry: SkillRegistry | None = None,
                 runs_root: str | Path = "runs", seed: int = 0, faults: list | None = None,
                 console: ConsoleReporter | None = None, roots: AllowedRoots | None = None,
                 **run_kwargs: Any) -> None:
        self.trees_dir = Path(trees_dir)
        self.registry = registry or SkillRegistry()
        self.runs_root, self.seed, self.faults = runs_root, seed, list(faults or [])
        self.console = console or ConsoleReporter(None)
        self.roots = roots or current_roots().plus([self.trees_dir])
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
        """Execute one command line; returns the JSON-able reply.  Never raises: a command
        that fails unexpectedly is answered with the exception's type only."""
        try:
            return self._handle(line)
        except Exception as exc:
            return {"ok": False, "error": f"internal error ({type(exc).__name__}) while "
                                          "handling that command; the server goes on"}

    def _handle(self, line: str) -> dict[str, Any]:
        text = line.replace("\x00", "").strip()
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

    def _refuse_path(self, text: str) -> dict[str, Any] | None:
        """A refusal when ``text`` names a tree file outside the roots (before the file is
        even looked at, so the reply does not tell which files exist elsewhere)."""
        if Path(text).suffix not in (".yaml", ".yml"):
            return None
        try:
            check_path(text, self.roots, what="tree file")
        except SpecErrors:
            return {"ok": False, "error": f"refused: {_short(text)} is outside the allowed "
                    f"folders ({self.roots.describe()}); start serve with --allow DIR"}
        return None

    def start(self, text: str) -> dict[str, Any]:
        refused = self._refuse_path(text)
        if refused is not None:
            return refused
        try:
            entry = match_task(text, discover_tasks(self.trees_dir))
        except NoTaskMatch as exc:
            return {"ok": False, "error": f'no task matches "{_short(text)}"',
                    "suggestions": exc.suggestions}
        except (OSError, ValueError) as exc:     # e.g. a name too long for the file system
            return {"ok": False, "error": f"not a task phrase or tree file "
                                          f"({type(exc).__name__})"}
        with self.lock:
            if self.running():
                return {"ok": False, "error": f"refused: {self.task} is running; say 'stop' "
                                              "first or wait for it to finish"}
        problem = self._check_files(entry.path)
        if problem is not None:
            return {"ok": False, "error": problem, "task": entry.task}
        with self.lock:
            if self.running():
                return {"ok": False, "error": f"refused: {self.task} is running"}
            self.controls = Controls()
            self.task = entry.task
            self.thread = threading.Thread(target=self._run, args=(entry.path, self.controls),
                                           name=f"task-{entry.task}", daemon=True)
            self.thread.start()
        return {"ok": True, "message": f"started {entry.task}", "task": entry.task}

    def _check_files(self, tree: Path) -> str | None:
        """Validate the task's files before starting (answers the command itself)."""
        from adl_exec.schema import load_task
        try:
            with active_roots(self.roots):
                load_task(tree, self.registry, roots=self.roots)
        except Exception as exc:
            return load_problem(tree, exc)
        return None

    def _run(self, tree: Path, controls: Controls) -> None:
        from adl_exec.runner import run_task
        try:
            with active_roots(self.roots):
                summary = run_task(tree, seed=self.seed, registry=self.registry,
                                   runs_root=self.runs_root, console=self.console,
                                   controls=controls, faults=self.faults, **self.run_kwargs)
            self.last = _client_summary(summary)
        except StopRequested:      # stopped while the simulator was still starting
            self.last = {"task": self.task, "outcome": "safe_stop",
                         "reason": "stopped by the user (serve) before the task started"}
        except Exception as exc:   # bad files etc.: reported through status, never a crash
            self.last = {"task": self.task, "outcome": "crash",
                         "reason": load_problem(tree, exc)}
        finally:
            controls.report_stopped(controls.stop_result or {})

    def wait(self, timeout: float | None = None) -> None:
        t = self.thread
        if t is not None:
            t.join(timeout)


def _stdin_loop(executive: Executive, stdin: TextIO, stdout: TextIO, max_line: int) -> bool:
    """Answer stdin lines until ``quit`` (True) or end of input (False)."""
    source = getattr(stdin, "buffer", stdin)     # bytes when possible: bad UTF-8 is no error
    for line in stream_lines(source, max_line):
        if line is None:
            reply = {"ok": False, "error": f"line longer than {max_line} bytes refused"}
        elif not line:
            continue
        else:
            reply = executive.handle(line)
        stdout.write(encode_reply(reply))
        stdout.flush()
        if executive.closed.is_set():
            return True
    return False


def serve(executive: Executive, stdin: TextIO = sys.stdin, stdout: TextIO = sys.stdout,
          unix_path: str | None = None, tcp_port: int | None = None,
          token: str | None = None, limits: Limits | None = None,
          token_file: str | Path | None = None) -> int:
    """Serve until ``quit`` (or end of input with no socket); returns the exit code."""
    limits = limits or Limits()
    server, where = open_listener(executive, unix_path, tcp_port, token, limits, token_file)
    stdout.write(encode_reply({"ok": True, "message": f"adl-exec serve: listening on {where}; "
                               f"files from {executive.roots.describe()}; " + HELP}))
    stdout.flush()
    try:
        if not _stdin_loop(executive, stdin, stdout, limits.max_line_bytes):
            executive.closed.wait()    # stdin closed: keep serving the socket until quit
    except KeyboardInterrupt:
        executive.handle("stop")
    finally:
        if executive.running():
            executive.handle("stop")
            executive.wait(30)
        close_listener(server)
    return 0
