"""Which folders spec files may be loaded from, and a bounded, non-blocking way to read them.

A tree names its domain, world and subtree files by path, and a fault file can be named too;
without a limit a tree (or a ``serve`` client) could make the loader read any file on the
machine and echo it back in an error.  ``AllowedRoots`` is the set of folders files may come
from: the project's own ``trees/ domains/ worlds/ faults/`` (and ``tests/fixtures``), the
folders of files the user names on the command line, and folders given with ``--allow DIR``.

Refusals are positioned ``SpecError``s at the reference (``file:line:col`` of the ``domain:``
or ``include:`` value) and never quote the refused file: only its path is named.
"""

from __future__ import annotations

import contextlib
import os
import stat
import threading
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

from adl_exec.errors import SpecError, SpecErrors

PROJECT_ROOT = Path(__file__).resolve().parent.parent
PROJECT_FOLDERS = ("trees", "domains", "worlds", "faults", "tests/fixtures")
ENV_ALLOW = "ADL_EXEC_ALLOW"  # os.pathsep-separated folders, inherited by campaign trials
MAX_FILE_BYTES = 1 << 20      # 1 MiB: the shipped spec files are under 5 KiB


class UnreadableFile(SpecErrors):
    """A file that was refused or could not be read (its one error is at the file's 1:1).

    Callers that follow a reference (``domain:``, ``include:``) re-point the error at the
    reference, where the author can fix it."""

    @property
    def reason(self) -> str:
        return self.errors[0].found if self.errors else "cannot read file"


@dataclass(frozen=True)
class AllowedRoots:
    """Folders (resolved, absolute) under which spec files may be loaded, subfolders included."""

    roots: tuple[Path, ...]

    def __init__(self, roots: Iterable[str | Path]) -> None:
        clean = []
        for r in roots:
            text = str(r)
            if not text or "\0" in text:
                continue
            p = Path(os.path.abspath(text)).resolve()
            if p not in clean:
                clean.append(p)
        object.__setattr__(self, "roots", tuple(clean))

    def plus(self, dirs: Iterable[str | Path] = (), files: Iterable[str | Path | None] = ()
             ) -> AllowedRoots:
        """These roots, the folders ``dirs`` and the folders holding ``files``."""
        extra = [*dirs, *(Path(os.path.abspath(str(f))).parent for f in files
                          if f is not None and "\0" not in str(f))]
        return AllowedRoots([*self.roots, *extra])

    def allows(self, path: str | Path) -> bool:
        """True when ``path`` (symlinks resolved) lies under one of the roots."""
        text = str(path)
        if "\0" in text:
            return False
        try:
            real = Path(os.path.abspath(text)).resolve()
        except (OSError, RuntimeError):   # a name too long, a symlink loop: not allowed
            return False
        return any(real == r or real.is_relative_to(r) for r in self.roots)

    def describe(self) -> str:
        return ", ".join(str(r) for r in self.roots) or "(none)"


def default_roots(named_files: Iterable[str | Path | None] = (),
                  allow: Iterable[str | Path] = ()) -> AllowedRoots:
    """The project's spec folders (those that exist), ``$ADL_EXEC_ALLOW``, the folders of
    ``named_files`` (files the user named explicitly) and the ``allow`` folders."""
    project = [PROJECT_ROOT / f for f in PROJECT_FOLDERS if (PROJECT_ROOT / f).is_dir()]
    env = [d for d in os.environ.get(ENV_ALLOW, "").split(os.pathsep) if d]
    return AllowedRoots(project).plus([*env, *allow], named_files)


_active: list[AllowedRoots] = []
_lock = threading.Lock()


@contextlib.contextmanager
def active_roots(roots: AllowedRoots) -> Iterator[AllowedRoots]:
    """Make ``roots`` the process-wide roots for loads that are not given roots explicitly
    (a command sets them once for its whole run, also for loads in other threads)."""
    with _lock:
        _active.append(roots)
    try:
        yield roots
    finally:
        with _lock:
            _active.remove(roots)


def current_roots(named_files: Iterable[str | Path | None] = ()) -> AllowedRoots:
    """The active roots if a command set them, else ``default_roots(named_files)``."""
    with _lock:
        if _active:
            return _active[-1]
    return default_roots(named_files)


def refusal(file: str, line: int, col: int, path: str | Path, roots: AllowedRoots,
            what: str = "file") -> SpecError | None:
    """The error for loading ``path`` from ``file:line:col``, or None when it is allowed.

    Only the path is named, never anything read from it."""
    text = str(path)
    if "\0" in text:
        return SpecError(file, line, col, f"a {what} path with a NUL character",
                         "a plain file path")
    if not roots.allows(text):
        return SpecError(file, line, col, f"{what} {text!r} outside the allowed folders",
                         "a file under " + roots.describe(),
                         "add its folder with --allow DIR")
    return None


def check_path(path: str | Path, roots: AllowedRoots, file: str = "", line: int = 1,
               col: int = 1, what: str = "file") -> Path:
    """``path`` when it lies under ``roots``; otherwise raise a positioned SpecErrors at
    ``file:line:col`` (default: the path itself, 1:1) that does not quote the file."""
    err = refusal(file or str(path).replace("\0", "\\0"), line, col, path, roots, what)
    if err is not None:
        raise UnreadableFile([err])
    return Path(path)


def read_text_bounded(path: str | Path, limit: int = MAX_FILE_BYTES) -> str:
    """The UTF-8 text of a regular file of at most ``limit`` bytes.

    Opened non-blocking, so a FIFO cannot stall the loader; devices (``/dev/zero``),
    folders and sockets are refused before anything is read.  Raises ``UnreadableFile``
    (at the file's 1:1) or a positioned SpecErrors for bytes that are not UTF-8."""
    name = str(path)
    if "\0" in name:
        raise UnreadableFile([SpecError(name.replace("\0", "\\0"), 1, 1,
                                        "a file path with a NUL character", "a plain path")])
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise UnreadableFile([SpecError(name, 1, 1, f"cannot read file: "
                                        f"{exc.strerror or exc}")]) from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise UnreadableFile([SpecError(name, 1, 1, "a path that is not a regular file",
                                            "a YAML file")])
        if info.st_size > limit:
            raise UnreadableFile([SpecError(name, 1, 1, f"a file of {info.st_size} bytes",
                                            f"at most {limit} bytes")])
        data = b""
        while len(data) <= limit:
            chunk = os.read(fd, limit + 1 - len(data))
            if not chunk:
                break
            data += chunk
    except OSError as exc:
        raise UnreadableFile([SpecError(name, 1, 1, f"cannot read file: "
                                        f"{exc.strerror or exc}")]) from None
    finally:
        os.close(fd)
    if len(data) > limit:
        raise UnreadableFile([SpecError(name, 1, 1, "a file that grew past the size limit",
                                        f"at most {limit} bytes")])
    return decode_utf8(data, name)


def decode_utf8(data: bytes, name: str) -> str:
    """Decode UTF-8; a bad byte is an error at its line and column (the byte is not shown)."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = data[:exc.start]
        line = before.count(b"\n") + 1
        col = len(before[before.rfind(b"\n") + 1:].decode("utf-8", "replace")) + 1
        raise SpecErrors([SpecError(name, line, col, f"a byte that is not UTF-8 "
                                    f"(0x{data[exc.start]:02x})", "UTF-8 text")]) from None
