"""``serve --monitor``: the URL comes first, the page's stream carries each task the server
starts, and its Stop button is serve's own ``stop`` (the Executive's command)."""

from __future__ import annotations

import json
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _get(url: str) -> list[dict]:
    with urllib.request.urlopen(url, timeout=10) as r:
        return json.load(r)


def test_serve_monitor_streams_the_task_and_stops_it_as_serve_does(tmp_path: Path) -> None:
    proc = subprocess.Popen([sys.executable, "-m", "adl_exec.cli", "serve", "--monitor",
                             "--socket", str(tmp_path / "s.sock"), "--trees",
                             str(ROOT / "trees")], cwd=tmp_path, stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    assert proc.stdin is not None and proc.stdout is not None
    try:
        url = proc.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:") and "/?token=" in url
        base, token = url.split("/?token=")
        assert json.loads(proc.stdout.readline())["ok"]          # serve's own banner next
        proc.stdin.write("open the door\n")
        proc.stdin.flush()
        assert json.loads(proc.stdout.readline())["message"] == "started open_door"
        for _ in range(600):                                    # until the first action ends
            events = _get(f"{base}/api/events?token={token}")
            if any(e["kind"] == "action" for e in events):
                break
            time.sleep(0.1)
        req = urllib.request.Request(f"{base}/api/control/stop?token={token}", method="POST")
        with urllib.request.urlopen(req, timeout=30) as r:
            reply = json.load(r)
        assert reply["ok"] and reply["message"] == "stopped open_door: arm at standstill"
        assert reply["stop"]["source"] == "the user (serve)"
        assert reply["latency_s"] is not None
        for _ in range(300):
            events = _get(f"{base}/api/events?token={token}")
            if events[-1]["kind"] == "run_end":
                break
            time.sleep(0.1)
        kinds = [e["kind"] for e in events]
        assert kinds[0] == "run_start" and "tree" in kinds
        assert kinds.index("stop") < kinds.index("standstill") < kinds.index("verdict")
        assert events[-1] == {**events[-1], "kind": "run_end", "outcome": "safe_stop"}
        log = Path(events[0]["tree"]).name
        assert log == "open_door.yaml"
        proc.stdin.write("quit\n")
        proc.stdin.flush()
        assert proc.wait(timeout=60) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
