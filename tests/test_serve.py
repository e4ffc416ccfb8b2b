"""adl-exec serve over its UNIX socket (and TCP with a token): start, status, refuse, stop."""

import io
import json
import socket
import time

import pytest
from sim_helpers import ROOT

from adl_exec.serve import Executive, open_listener


class Client:
    def __init__(self, family, address):
        self.sock = socket.socket(family, socket.SOCK_STREAM)
        self.sock.settimeout(60)
        self.sock.connect(address)
        self.file = self.sock.makefile("rwb")

    def ask(self, line):
        self.file.write((line + "\n").encode())
        self.file.flush()
        return json.loads(self.file.readline())

    def close(self):
        self.file.close()
        self.sock.close()


@pytest.fixture
def served(tmp_path):
    exe = Executive(ROOT / "trees", runs_root=tmp_path / "runs")
    server, _ = open_listener(exe, unix_path=str(tmp_path / "s.sock"))
    yield exe, Client(socket.AF_UNIX, str(tmp_path / "s.sock"))
    if exe.running():
        exe.handle("stop")
    exe.wait(60)
    server.shutdown()
    server.server_close()


def test_unknown_phrase_and_nothing_running(served):
    exe, c = served
    r = c.ask("make me a coffee")
    assert not r["ok"] and r["suggestions"] and "no task matches" in r["error"]
    r = c.ask("open the dor")
    assert not r["ok"] and "open the door" in r["suggestions"]
    assert c.ask("status") == {"ok": True, "running": False, "last": {}}
    assert "nothing is running" in c.ask("pause")["message"]
    c.close()


def test_start_status_refuse_stop(served):
    exe, c = served
    assert c.ask("open the door") == {"ok": True, "message": "started open_door",
                                      "task": "open_door"}
    r = c.ask("please open the door")
    assert not r["ok"] and r["error"].startswith("refused: open_door is running")
    deadline = time.time() + 120
    while time.time() < deadline:     # stop at any moment must work: even mid-planning
        st = c.ask("status")
        if st.get("node") and st.get("node") != "open door safely":
            break
        time.sleep(0.2)
    assert st["running"] and st["task"] == "open_door" and st["node"]
    assert isinstance(st["state"], list) and "sim_time" in st
    r = c.ask("stop")
    assert r["ok"] and 0.0 <= r["latency_s"] < 1.0
    exe.wait(60)
    last = c.ask("status")["last"]
    assert last["outcome"] == "safe_stop" and last["stop"]["source"] == "the user (serve)"
    c.close()


def test_tcp_needs_the_token(tmp_path):
    exe = Executive(ROOT / "trees", runs_root=tmp_path / "runs")
    server, where = open_listener(exe, tcp_port=0, token="s3cret-s3cret-s3cret")
    try:
        host, port = server.server_address
        assert host == "127.0.0.1"
        c = Client(socket.AF_INET, (host, port))
        assert not c.ask("status")["ok"]
        c.close()
        c = Client(socket.AF_INET, (host, port))
        assert c.ask("auth s3cret-s3cret-s3cret")["ok"] and c.ask("status")["running"] is False
        c.close()
    finally:
        server.shutdown()
        server.server_close()


def test_stdin_loop(tmp_path):
    from adl_exec.serve import serve
    exe = Executive(ROOT / "trees", runs_root=tmp_path / "runs")
    out = io.StringIO()
    serve(exe, stdin=io.StringIO("help\nstatus\nquit\n"), stdout=out,
          unix_path=str(tmp_path / "t.sock"))
    replies = [json.loads(line) for line in out.getvalue().splitlines()]
    assert "listening on unix" in replies[0]["message"]
    assert "open_door" in replies[1]["tasks"] and replies[2]["running"] is False
    assert replies[3]["message"] == "bye"
