"""SIGKILL in the middle of a run leaves an events.jsonl whose every line is complete JSON."""

import json
import os
import signal
import subprocess
import sys
import time

from sim_helpers import ROOT


def test_sigkill_leaves_complete_lines(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "adl_exec.cli", "run", "open the door",
                             "--seed", "3", "--out", str(out), "--quiet"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    log = out / "events.jsonl"
    try:
        deadline = time.time() + 120
        while time.time() < deadline:     # kill once the arm is moving (mid-way)
            if log.exists() and '"skill": "execute"' in log.read_text():
                break
            time.sleep(0.05)
        else:
            raise AssertionError("the run never reached its first motion")
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(30)
    assert proc.returncode == -signal.SIGKILL
    raw = log.read_bytes()
    assert raw.endswith(b"\n")
    lines = raw.decode().splitlines()
    kinds = [json.loads(line)["kind"] for line in lines]      # every line parses
    assert kinds[0] == "run_start" and "skill_call" in kinds and "run_end" not in kinds
    assert not (out / "summary.json").exists()
