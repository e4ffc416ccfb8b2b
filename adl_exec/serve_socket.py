"""The socket side of ``adl-exec serve``: capped, timed, bounded and authenticated.

* at most ``Limits.max_clients`` connections are served at once (a semaphore taken before a
  thread is started); a further one gets ``{"ok": false, "error": ...}`` at once and is closed,
  so 300 idle connections cost at most ``max_clients`` threads;
* a connection that needs a token must send ``auth TOKEN`` within ``auth_timeout_s``; after
  that it is dropped when no complete line arrives for ``idle_timeout_s``;
* a line over ``max_line_bytes`` gets an error reply and the connection is closed (the line is
  never held whole in memory);
* tokens are compared with ``hmac.compare_digest``;
* nothing a peer sends (bad UTF-8, NUL bytes, huge lines, abrupt disconnects) ends the server;
  only an authenticated ``quit`` does (see adl_exec/serve.py).
"""

from __future__ import annotations

import contextlib
import os
import socket
import socketserver
import threading
from pathlib import Path
from typing import Any, Protocol

from adl_exec.serve_auth import TokenSource, tokens_match
from adl_exec.serve_io import (
    Limits,
    LineTimeout,
    LineTooLong,
    SocketLines,
    decode_line,
    encode_reply,
)


class Handles(Protocol):
    """What the listener needs of the executive."""

    closed: threading.Event

    def handle(self, line: str) -> dict[str, Any]: ...


def _send(sock: socket.socket, reply: dict[str, Any], timeout_s: float) -> None:
    sock.settimeout(timeout_s)
    sock.sendall(encode_reply(reply).encode("utf-8"))


def _close_politely(sock: socket.socket, limits: Limits) -> None:
    """End the connection after an error reply so the peer reads the reply and then EOF (a
    close with unread input would reset it): shut our side, throw away at most one more line's
    worth of input for at most a second, in a fixed buffer."""
    sock.shutdown(socket.SHUT_WR)
    sock.settimeout(1.0)
    chunk = bytearray(SocketLines.CHUNK)
    budget = limits.max_line_bytes
    with contextlib.suppress(OSError):
        while budget > 0:
            n = sock.recv_into(chunk)
            if n == 0:
                break
            budget -= n


class _Handler(socketserver.BaseRequestHandler):
    """One connection: optional ``auth TOKEN`` line, then one JSON reply per command line."""

    def handle(self) -> None:
        with contextlib.suppress(OSError):   # a peer that vanished: nothing left to tell it
            self._serve()

    def _serve(self) -> None:
        server: Any = self.server
        limits: Limits = server.limits
        sock: socket.socket = self.request
        lines = SocketLines(sock, limits.max_line_bytes)
        authed = server.token is None
        while not server.executive.closed.is_set():
            try:
                raw = lines.readline(limits.idle_timeout_s if authed else limits.auth_timeout_s)
            except LineTooLong:
                _send(sock, {"ok": False, "error": f"line longer than {limits.max_line_bytes} "
                             "bytes; connection closed"}, limits.send_timeout_s)
                _close_politely(sock, limits)
                return
            except LineTimeout:
                why = (f"idle for {limits.idle_timeout_s:g} s" if authed
                       else f"no 'auth TOKEN' within {limits.auth_timeout_s:g} s")
                _send(sock, {"ok": False, "error": f"timed out: {why}; connection closed"},
                      limits.send_timeout_s)
                _close_politely(sock, limits)
                return
            if raw is None:
                return
            line = decode_line(raw)
            if not authed:
                word, _, given = line.partition(" ")
                if word.lower() == "auth" and tokens_match(given.strip(), server.token):
                    authed = True
                    _send(sock, {"ok": True, "message": "authenticated"}, limits.send_timeout_s)
                    continue
                _send(sock, {"ok": False, "error": "send 'auth TOKEN' first; connection closed"},
                      limits.send_timeout_s)
                _close_politely(sock, limits)
                return
            if not line:
                continue
            _send(sock, server.executive.handle(line), limits.send_timeout_s)


class _Capped:
    """Mixin: a semaphore of ``limits.max_clients`` slots, taken before a thread starts."""

    daemon_threads = True
    request_queue_size = 64     # kernel backlog: a burst of connects waits, not EAGAIN
    limits: Limits
    slots: threading.BoundedSemaphore

    def process_request(self, request: Any, client_address: Any) -> None:
        if not self.slots.acquire(blocking=False):
            with contextlib.suppress(OSError):     # refused on the accept thread, never blocks
                request.setblocking(False)
                request.send(encode_reply({"ok": False, "error": "too many connections "
                                           f"(at most {self.limits.max_clients}); try later"})
                             .encode("utf-8"))
            self.shutdown_request(request)  # type: ignore[attr-defined]
            return
        try:
            super().process_request(request, client_address)  # type: ignore[misc]
        except BaseException:
            self.slots.release()
            raise

    def process_request_thread(self, request: Any, client_address: Any) -> None:
        try:
            super().process_request_thread(request, client_address)  # type: ignore[misc]
        finally:
            self.slots.release()


class UnixServer(_Capped, socketserver.ThreadingMixIn, socketserver.UnixStreamServer):
    pass


class TCPServer(_Capped, socketserver.ThreadingMixIn, socketserver.TCPServer):
    allow_reuse_address = True


def _bind_unix(path: Path) -> UnixServer:
    """A UNIX socket server at ``path``, mode 0600; a stale socket of a dead server is
    replaced, a live one is an error."""
    if path.exists():
        probe = socket.socket(socket.AF_UNIX)
        try:
            probe.connect(str(path))
        except OSError:
            path.unlink()
        else:
            raise OSError(f"another adl-exec serve is listening on {path}")
        finally:
            probe.close()
    old = os.umask(0o177)
    try:
        return UnixServer(str(path), _Handler)
    finally:
        os.umask(old)


def open_listener(executive: Handles, unix_path: str | None = None,
                  tcp_port: int | None = None, token: str | None = None,
                  limits: Limits | None = None, token_file: str | Path | None = None,
                  ) -> tuple[socketserver.BaseServer, str]:
    """A socket server for ``executive``, serving on its own thread: (server, how to reach it).

    TCP binds 127.0.0.1 only and always needs a token (generated into a 0600 file when none is
    given); a UNIX socket needs one only when given.  ``server.tokens.cleanup()`` removes a
    generated token file."""
    limits = limits or Limits()
    server: Any
    tokens = TokenSource(token, token_file, generate=tcp_port is not None)
    try:
        if tcp_port is not None:
            server = TCPServer(("127.0.0.1", tcp_port), _Handler)
            where = f"tcp 127.0.0.1:{server.server_address[1]}"
        else:
            path = Path(unix_path or f"/tmp/adl-exec-{os.getuid()}.sock")
            server = _bind_unix(path)
            where = f"unix {path}"
    except BaseException:
        tokens.cleanup()            # no generated token file left behind by a failed bind
        raise
    server.tokens, server.token = tokens, tokens.token
    server.limits, server.executive = limits, executive
    server.slots = threading.BoundedSemaphore(limits.max_clients)
    threading.Thread(target=server.serve_forever, name="serve-socket", daemon=True).start()
    return server, f"{where} ({tokens.describe()})"


def close_listener(server: socketserver.BaseServer) -> None:
    """Stop accepting, close, remove the UNIX socket file and a generated token file."""
    server.shutdown()
    server.server_close()
    if isinstance(server, UnixServer):
        Path(server.server_address).unlink(missing_ok=True)  # type: ignore[arg-type]  # a path
    tokens = getattr(server, "tokens", None)
    if tokens is not None:
        tokens.cleanup()
