"""The command-line side of the monitor: ``--monitor`` for run and serve, and ``replay``.

Each prints the page's URL (``http://127.0.0.1:PORT/?token=...``) as its first line of output.
"""

from __future__ import annotations

import argparse
import sys
import threading
from collections.abc import Callable
from typing import Any

from adl_exec.controls import Controls

LINGER_S = 0.5    # wall s the page keeps its server after a run ends (it sees the verdict)


def add_monitor_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--monitor", action="store_true",
                   help="serve a live page of the run on 127.0.0.1 (the URL, with a random "
                   "token, is the first line printed)")
    p.add_argument("--monitor-port", type=int, default=0, metavar="P",
                   help="with --monitor: the port (default: a free one)")


def add_replay_parser(sub: Any) -> None:
    rp = sub.add_parser("replay", help="serve the monitor page of a finished run")
    rp.add_argument("run_dir", metavar="RUN_DIR", help="a run folder (with events.jsonl)")
    rp.add_argument("--port", type=int, default=0, help="port on 127.0.0.1 (default: free)")


def _announce(url: str) -> None:
    sys.stdout.write(url + "\n")
    sys.stdout.flush()


class RunMonitor:
    """``run --monitor``: the page's buttons drive this run's Controls."""

    def __init__(self, port: int = 0) -> None:
        from adl_exec.monitor.proc import LiveMonitor
        from adl_exec.monitor.server import controls_sender
        self.controls = Controls()
        self.monitor = LiveMonitor(controls_sender(self.controls), port).start()
        _announce(self.monitor.url)

    def run_kwargs(self) -> dict[str, Any]:
        """What ``run_task`` gets: the probe (follows the run) and the shared Controls."""
        return {"monitor": self.monitor.probe, "controls": self.controls}

    def close(self) -> None:
        self.monitor.close(LINGER_S)


def run_monitor(args: argparse.Namespace) -> RunMonitor | None:
    return RunMonitor(args.monitor_port) if getattr(args, "monitor", False) else None


def serve_monitor(args: argparse.Namespace, command: Callable[[str], dict[str, Any]]
                  ) -> dict[str, Any]:
    """``serve --monitor``: the ``run_task`` keywords for the Executive (empty without it);
    the buttons call ``command`` (the Executive's, as typed commands do)."""
    if not getattr(args, "monitor", False):
        return {}
    from adl_exec.monitor.proc import LiveMonitor
    mon = LiveMonitor(command, args.monitor_port).start()
    _announce(mon.url)
    return {"monitor": mon.probe}


def cmd_replay(args: argparse.Namespace) -> int:
    """Serve a finished run until interrupted (Ctrl-C)."""
    from adl_exec.monitor.server import replay
    mon = replay(args.run_dir, args.port).start()
    _announce(mon.url)
    print(f"replaying {len(mon.hub.events)} events of {args.run_dir}; Ctrl-C ends",
          file=sys.stderr)
    try:
        threading.Event().wait()
    finally:
        mon.close()
    return 0
