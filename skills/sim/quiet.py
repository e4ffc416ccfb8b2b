"""Silence C-level output (pybullet's and the EGL plugin's banners) around a call.

Those libraries printf straight to file descriptors 1 and 2, past Python's sys.stdout, which
would interleave their banners with the live tree print-out and the `--json` line.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
from collections.abc import Iterator


def _libc_flush() -> None:
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):
        pass


@contextlib.contextmanager
def quiet_c_output() -> Iterator[None]:
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    with open(os.devnull, "w") as null:
        _libc_flush()
        for fd in saved:
            os.dup2(null.fileno(), fd)
        try:
            yield
        finally:
            _libc_flush()   # C stdio buffers when fd 1 is a pipe: flush into /dev/null first
            for fd, copy in saved.items():
                os.dup2(copy, fd)
                os.close(copy)
