"""Tokens for ``adl-exec serve``: long enough, compared in constant time, never printed.

A token named on the command line is the user's own, so the banner never repeats it.  A token
``serve`` generates has to reach the user somehow; it is written to a file only this user can
read (mode 0600, in ``$XDG_RUNTIME_DIR`` or a fresh private temporary folder) and the banner
prints the path, not the token: standard output is often logged (journals, CI, shared
terminals) while the file has the same trust boundary as the 0600 UNIX socket.
"""

from __future__ import annotations

import hmac
import os
import secrets
import stat
import tempfile
from pathlib import Path

MIN_TOKEN_BYTES = 16
"""Shortest token accepted (16 bytes: guessing it over a local socket is hopeless)."""


class TokenError(ValueError):
    """A token or token file that does not meet the rules (the CLI turns it into exit 2)."""


def check_token(token: str, where: str = "--token") -> str:
    """``token`` when it is at least MIN_TOKEN_BYTES bytes of visible characters."""
    size = len(token.encode("utf-8"))
    if size < MIN_TOKEN_BYTES:
        raise TokenError(f"{where} must be at least {MIN_TOKEN_BYTES} bytes, found {size} "
                         "(leave it out and serve generates one)")
    if any(c.isspace() or not c.isprintable() for c in token):
        raise TokenError(f"{where} must not contain spaces or control characters")
    return token


def tokens_match(given: str, token: str) -> bool:
    """Constant-time comparison (its time does not tell how many characters were right)."""
    return hmac.compare_digest(given.encode("utf-8"), token.encode("utf-8"))


def read_token_file(path: Path) -> str:
    """The token kept in ``path``, which only its owner may read."""
    mode = path.stat().st_mode
    if not stat.S_ISREG(mode):
        raise TokenError(f"token file {path} is not a regular file")
    if mode & 0o077:
        raise TokenError(f"token file {path} can be read by others (mode {mode & 0o777:o}); "
                         f"run chmod 600 {path}")
    return check_token(path.read_text(encoding="utf-8").strip(), f"the token in {path}")


def write_token_file(path: Path, token: str) -> None:
    """Create ``path`` (mode 0600, never following a symlink, never over an existing file)."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
    fd = os.open(path, flags, 0o600)
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(token + "\n")


def _private_dir() -> tuple[Path, bool]:
    """A folder only this user can enter: (folder, whether serve created it)."""
    run = os.environ.get("XDG_RUNTIME_DIR")
    if run:
        p = Path(run)
        try:
            st = p.stat()
        except OSError:
            st = None
        if st is not None and stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid() \
                and not st.st_mode & 0o077:
            return p, False
    return Path(tempfile.mkdtemp(prefix="adl-exec-")), True


class TokenSource:
    """Where the token of one ``serve`` comes from, and what to clean up at the end."""

    def __init__(self, token: str | None = None, token_file: str | Path | None = None,
                 generate: bool = False, port: int = 0) -> None:
        self.token: str | None = None
        self.file: Path | None = None
        self.given = token is not None
        self._remove: list[Path] = []
        if token is not None:
            self.token = check_token(token)
        elif token_file is not None:
            self.file = Path(token_file)
            if self.file.exists():
                self.token = read_token_file(self.file)
                self.given = True
            else:                       # kept after serve ends: the user named the file
                self.token = secrets.token_hex(MIN_TOKEN_BYTES)
                write_token_file(self.file, self.token)
        elif generate:
            folder, made = _private_dir()
            self.file = folder / f"adl-exec-{os.getpid()}.token"
            self.file.unlink(missing_ok=True)   # a stale one in our own private folder
            self.token = secrets.token_hex(MIN_TOKEN_BYTES)
            write_token_file(self.file, self.token)
            self._remove = [self.file, folder] if made else [self.file]

    def describe(self) -> str:
        """For the banner: how a client learns the token, never the token itself."""
        if self.token is None:
            return "no token needed"
        if self.file is not None and not self.given:
            return f"send 'auth TOKEN' first; the token is in {self.file} (mode 0600)"
        where = f"in {self.file}" if self.file is not None else "given with --token"
        return f"send 'auth TOKEN' first (the token {where})"

    def cleanup(self) -> None:
        """Remove a generated token file in the default place (and the folder serve made)."""
        for p in self._remove:
            try:
                p.rmdir() if p.is_dir() else p.unlink(missing_ok=True)
            except OSError:
                pass
