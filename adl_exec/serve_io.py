"""Bounded line input for ``adl-exec serve``: no client line may cost more than a fixed memory.

A command is one short line; a line longer than ``Limits.max_line_bytes`` is refused without
ever being held whole in memory (a 200 MB line costs one 64 KiB buffer, not 200 MB), and every
read on a socket has a deadline so an idle or slow peer cannot keep a connection slot forever.
"""

from __future__ import annotations

import json
import socket
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import IO, Any

MAX_LINE_BYTES = 64 * 1024
"""Longest command line accepted, bytes without the newline (a phrase is < 200)."""


@dataclass(frozen=True)
class Limits:
    """What one ``serve`` allows a socket peer; all durations in wall seconds."""

    max_line_bytes: int = MAX_LINE_BYTES
    max_clients: int = 8          # concurrent connections; further ones are refused at once
    auth_timeout_s: float = 5.0   # from connect to a complete ``auth TOKEN`` line
    idle_timeout_s: float = 300.0  # longest wait for the next complete line once authenticated
    send_timeout_s: float = 10.0  # a peer that does not read its replies is dropped


class LineTooLong(Exception):
    """The peer sent more than ``max_line_bytes`` without a newline."""


class LineTimeout(Exception):
    """No complete line arrived before the deadline."""


def encode_reply(reply: dict[str, Any]) -> str:
    """One JSON line (the whole protocol is JSON lines)."""
    return json.dumps(reply, default=str) + "\n"


def decode_line(raw: bytes | str) -> str:
    """Text of one line: malformed UTF-8 becomes U+FFFD, NUL bytes are dropped."""
    text = raw.decode("utf-8", "replace") if isinstance(raw, bytes) else raw
    return text.replace("\x00", "").strip()


class SocketLines:
    """Reads newline-ended lines from a connected socket, each within a deadline.

    The buffer never holds more than ``max_line_bytes`` plus one receive chunk, and the deadline
    is for the whole line (a peer dribbling one byte a second still times out)."""

    CHUNK = 4096

    def __init__(self, sock: socket.socket, max_line_bytes: int) -> None:
        self.sock = sock
        self.max_line_bytes = max_line_bytes
        self.buffer = bytearray()
        self.chunk = bytearray(self.CHUNK)

    def readline(self, timeout_s: float) -> bytes | None:
        """The next line without its newline; None at end of stream (a last unterminated
        line is returned first).  Raises LineTooLong or LineTimeout."""
        deadline = time.monotonic() + timeout_s
        scanned = 0
        while True:
            end = self.buffer.find(b"\n", scanned)
            if end >= 0:
                if end > self.max_line_bytes:
                    raise LineTooLong
                line = bytes(self.buffer[:end])
                del self.buffer[:end + 1]
                return line
            if len(self.buffer) > self.max_line_bytes:
                raise LineTooLong
            scanned = len(self.buffer)
            left = deadline - time.monotonic()
            if left <= 0:
                raise LineTimeout
            self.sock.settimeout(left)
            try:
                n = self.sock.recv_into(self.chunk)
            except TimeoutError as exc:
                raise LineTimeout from exc
            if n == 0:
                if not self.buffer:
                    return None
                line = bytes(self.buffer)
                self.buffer.clear()
                return line
            self.buffer += memoryview(self.chunk)[:n]


def stream_lines(stream: IO[Any], max_line: int = MAX_LINE_BYTES) -> Iterator[str | None]:
    """Lines of a text or binary stream (stdin); None stands for a line over ``max_line``
    characters/bytes, whose rest is read and thrown away in ``max_line`` pieces."""
    while True:
        raw = stream.readline(max_line + 1)
        if not raw:
            return
        newline = "\n" if isinstance(raw, str) else b"\n"
        if len(raw) > max_line and not raw.endswith(newline):
            while raw and not raw.endswith(newline):    # skip to the end of this line
                raw = stream.readline(max_line)
            yield None
            continue
        yield decode_line(raw)
