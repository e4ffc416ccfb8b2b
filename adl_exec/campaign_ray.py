"""Campaign trials as Ray tasks: on a local Ray cluster this command starts, or on a running one.

The cluster is the one ``address`` names, else ``RAY_ADDRESS``'s, else a new local cluster of
``workers`` CPUs that lives as long as the campaign.  Each trial is one Ray task of one CPU
that runs the same ``run_trial`` as the local backend (an ``adl-exec run`` child process, with
the driver's PASSED_ENV), so a seed gives the same trial on either backend.  On a cluster of
several machines every node needs this project installed at the same paths and the campaign
folder on a shared disk (the trials write their run folders there; their summaries come back
through Ray).  A task Ray loses (its worker or node died) is recorded as that trial's
``crash`` with Ray's reason; it is not retried.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable
from typing import Any

from adl_exec.campaign import Trial, run_trial


def _connect(workers: int, address: str | None) -> bool:
    """Join or start a cluster; True when this call started (and so must stop) it."""
    try:
        import ray
    except ImportError as exc:
        raise LookupError("--backend ray needs Ray: pip install 'adl-exec[ray]' (or pip "
                          "install ray), then start or join a cluster") from exc
    if ray.is_initialized():
        return False
    target = address or os.environ.get("RAY_ADDRESS") or None
    try:
        if target:
            ray.init(address=target, log_to_driver=False, logging_level=logging.WARNING)
        else:
            ray.init(num_cpus=max(1, workers), include_dashboard=False, log_to_driver=False,
                     logging_level=logging.WARNING)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        where = f"the Ray cluster at {target}" if target else "a local Ray cluster"
        raise LookupError(f"could not start or join {where}: {exc}") from exc
    return True


def _lost(trial: Trial, exc: Exception) -> dict[str, Any]:
    """The record of a trial whose Ray task never returned a summary."""
    return {"trial": trial.index, "seed": trial.seed, "out_dir": trial.out, "success": False,
            "actions": [], "measures": {}, "faults": {"counts": {}}, "stop": None,
            "outcome": "crash", "wall_s": None, "perception": [],
            "reason": f"Ray task lost: {type(exc).__name__}: {str(exc)[-300:]}"}


def run_ray(trials: list[Trial], workers: int, on_done: Callable[[dict], None],
            address: str | None = None) -> list[dict[str, Any]]:
    """Run the trials as Ray tasks; ``on_done`` sees each result as it arrives."""
    started = _connect(workers, address)   # first: a missing Ray is a LookupError
    import ray

    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(run_trial)
        pending = {remote.remote(t): t for t in trials}
        results: list[dict[str, Any]] = []
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            trial = pending.pop(done[0])
            try:
                res = ray.get(done[0])
            except ray.exceptions.RayError as exc:
                res = _lost(trial, exc)
            results.append(res)
            on_done(res)
        return results
    finally:
        if started:
            ray.shutdown()
