"""Start campaign trials as children of a fork server that has imported the project once.

A trial is still an ``adl-exec run`` in a process of its own (a crash, a segfault or a hang
takes only that trial), but instead of a new interpreter that imports numpy, pybullet,
open3d, OMPL, pinocchio and every plug-in (~2-3 CPU s per trial), it is forked from
multiprocessing's ``forkserver`` process, which imported them once
(adl_exec/campaign_preload.py) and holds no simulator, thread or open file of a trial.  The
child runs ``adl_exec.cli.main`` with the trial's arguments, working folder and
environment, its output going to ``trial.log`` in the trial's folder.

The server starts on the first trial with this process's environment and the trial's passed
environment (campaign.PASSED_ENV) applied, so thread settings that libraries read when they
are imported are the driver's on every backend (a Ray worker sets OMP_NUM_THREADS=1).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import resource
import sys
import threading
from multiprocessing.context import ForkServerContext
from pathlib import Path

_LOCK = threading.Lock()
_CTX: ForkServerContext | None = None


def _apply_env(env: tuple[tuple[str, str | None], ...]) -> None:
    for key, value in env:
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


def context(env: tuple[tuple[str, str | None], ...]) -> ForkServerContext:
    """The forkserver context, its server to preload the project (started on first use)."""
    global _CTX
    with _LOCK:
        if _CTX is None:
            _apply_env(env)          # the server inherits this process's environment
            ctx = mp.get_context("forkserver")
            assert isinstance(ctx, ForkServerContext)
            # each child re-runs the driver's main script as __mp_main__ (multiprocessing's
            # rule; guarded mains only import): in a Ray worker that imports ray, so the
            # server imports it too
            ctx.set_forkserver_preload(["adl_exec.campaign_preload",
                                        *(["ray"] if "ray" in sys.modules else [])])
            _CTX = ctx
        return _CTX


def trial_child(argv: list[str], cwd: str, env: tuple[tuple[str, str | None], ...],
                log: str) -> None:
    """In the forked child: the trial's folder, environment and log, then ``adl-exec``."""
    os.chdir(cwd)
    _apply_env(env)
    Path(log).parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    os.close(fd)
    from adl_exec.cli import main
    try:
        code = main(argv)
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(
            resource.RUSAGE_CHILDREN)   # a forked child's usage starts at zero
        cpu = me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime
        Path(log).with_suffix(".cpu").write_text(f"{cpu:.3f}\n")
    sys.exit(code)


def run_forked(argv: list[str], cwd: str, env: tuple[tuple[str, str | None], ...], log: str,
               timeout_s: float) -> tuple[int | None, float | None]:
    """Run ``adl-exec argv`` in a forked child: its exit code (negative: killed by that
    signal; None when it outlived ``timeout_s`` and was killed) and its CPU seconds (None if
    it did not get to write them)."""
    proc = context(env).Process(target=trial_child, args=(argv, cwd, env, log),
                                daemon=False)
    proc.start()
    proc.join(timeout_s)
    if proc.is_alive():
        proc.kill()
        proc.join()
        return None, None
    try:
        cpu: float | None = float(Path(log).with_suffix(".cpu").read_text())
    except (OSError, ValueError):
        cpu = None
    return proc.exitcode, cpu
