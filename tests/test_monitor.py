"""The monitor's server without a browser or a simulator: token, loopback, stream, attribution,
replay, the buttons' path to Controls."""

from __future__ import annotations

import json
import socket
import threading
import time
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from adl_exec.controls import Controls
from adl_exec.monitor.app import make_app
from adl_exec.monitor.hub import Attributor, EventHub
from adl_exec.monitor.probe import _points, project
from adl_exec.monitor.server import Monitor, controls_sender, loopback_socket, replay

TOKEN = "t0k3n-for-the-tests-0123456789"

TREE = {"kind": "tree", "nodes": [
    {"id": "r", "name": "root", "kind": "Sequence", "parent": None, "depth": 0,
     "children": ["a", "b"]},
    {"id": "a", "name": "grasp(handle)", "kind": "ActionBehaviour", "parent": "r", "depth": 1,
     "children": [], "skills": ["execute", "isGraspPossible"]},
    {"id": "b", "name": "senseDoor", "kind": "SkillLeaf", "parent": "r", "depth": 1,
     "children": [], "skills": ["senseDoor"]}]}


def _status(node: str, status: str) -> dict:
    return {"kind": "tick_status", "id": node, "node": node, "status": status}


def _call(skill: str) -> dict:
    return {"kind": "skill_call", "skill": skill, "call": skill, "status": "success"}


def _run_log(path: Path) -> Path:
    events = [{"kind": "run_start", "task": "t", "t_sim": None}, TREE,
              _status("r", "RUNNING"), _status("a", "RUNNING"), _call("isGraspPossible"),
              _call("execute"), _call("senseDoor"), _status("a", "SUCCESS"),
              _status("b", "SUCCESS"), _status("r", "SUCCESS"),
              {"kind": "run_end", "outcome": "success"}]
    path.mkdir(parents=True, exist_ok=True)
    log = path / "events.jsonl"
    log.write_text("".join(json.dumps({"t_wall": i, "t_sim": 0.02 * i, **e}) + "\n"
                           for i, e in enumerate(events)))
    return path


def test_every_route_needs_the_token(tmp_path: Path) -> None:
    hub = EventHub()
    hub.load(_run_log(tmp_path / "run") / "events.jsonl")
    sent: list[str] = []
    client = TestClient(make_app(hub, TOKEN, lambda w: sent.append(w) or {"ok": True}))
    routes = [("get", "/"), ("get", "/static/monitor.js"), ("get", "/api/info"),
              ("get", "/api/events"), ("get", "/api/stream"), ("post", "/api/control/stop"),
              ("get", "/api/file/0/snapshot_start.png")]
    for method, path in routes:
        assert getattr(client, method)(path).status_code == 403, path
        assert getattr(client, method)(path + "?token=wrong-token-of-same-size-xx").status_code \
            == 403, path
    assert client.get("/?token=" + TOKEN).status_code == 200
    assert client.get("/static/monitor.js", headers={"X-Token": TOKEN}).status_code == 200
    got = client.get("/api/events?since=3&token=" + TOKEN).json()
    assert [e["seq"] for e in got] == list(range(3, 11))
    assert client.post("/api/control/stop?token=" + TOKEN).json() == {"ok": True}
    assert sent == ["stop"]
    assert client.post("/api/control/explode?token=" + TOKEN).status_code == 404
    assert client.get("/api/file/0/events.jsonl?token=" + TOKEN).status_code == 404
    assert client.get("/api/file/0/../../etc/passwd?token=" + TOKEN).status_code == 404


def test_replay_has_no_controls(tmp_path: Path) -> None:
    mon = replay(_run_log(tmp_path / "run"))
    client = TestClient(make_app(mon.hub, mon.token, None, "replay"))
    assert client.get(f"/api/info?token={mon.token}").json()["controls"] == []
    assert client.post(f"/api/control/stop?token={mon.token}").status_code == 409
    mon.web.sock.close()
    with pytest.raises(ValueError, match="no events.jsonl"):
        replay(tmp_path)


def test_skill_calls_go_to_the_leaf_that_made_them(tmp_path: Path) -> None:
    hub = EventHub()
    hub.load(_run_log(tmp_path / "run") / "events.jsonl")
    calls = {e["skill"]: e.get("node_id") for e in hub.events if e["kind"] == "skill_call"}
    # grasp runs when its checks are logged; senseDoor starts and ends within one tick, so
    # its call waits for senseDoor's status line instead of going to the still-running grasp
    assert calls == {"isGraspPossible": "a", "execute": "a", "senseDoor": "b"}
    b_done = next(e for e in hub.events if e.get("id") == "b")
    assert b_done["calls"] == [6]


def test_attributor_waits_for_a_leaf_that_is_not_running_yet() -> None:
    att = Attributor()
    att.feed(TREE)
    call = {**_call("isGraspPossible"), "seq": 1}
    att.feed(call)
    assert "node_id" not in call
    status = _status("a", "SUCCESS")
    att.feed(status)
    assert call["node_id"] == "a" and status["calls"] == [1]


def test_hub_follows_a_growing_log_until_the_run_ends(tmp_path: Path) -> None:
    log = tmp_path / "events.jsonl"
    hub = EventHub()
    hub.follow(log)                                  # the file does not exist yet
    lines = _run_log(tmp_path / "src").joinpath("events.jsonl").read_text().splitlines(True)
    with open(log, "w") as fh:
        for line in lines:
            fh.write(line[: len(line) // 2])         # half a line is never read as a record
            fh.flush()
            time.sleep(0.002)
            fh.write(line[len(line) // 2:])
            fh.flush()
    assert hub.wait_idle(5.0)
    assert [e["kind"] for e in hub.events] == [json.loads(s)["kind"] for s in lines]
    assert hub.events[-1]["kind"] == "run_end"


def test_server_listens_on_loopback_only() -> None:
    mon = Monitor(None).start()
    try:
        host, port = mon.web.sock.getsockname()
        assert host == "127.0.0.1" and port > 0
        assert mon.url.startswith(f"http://127.0.0.1:{port}/?token=")
        assert len(mon.token) >= 24
        with socket.create_connection(("127.0.0.1", port), timeout=2) as s:
            s.sendall(b"GET /api/info HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
            assert s.recv(64).startswith(b"HTTP/1.1 403")
    finally:
        mon.close()
    with pytest.raises(ValueError):
        loopback_socket(70000)


def test_buttons_use_the_runs_controls() -> None:
    controls = Controls()
    send = controls_sender(controls)
    assert send("pause")["message"].startswith("nothing is running")
    assert controls.poll() == []
    controls.publish(running=True)
    assert send("pause") == {"ok": True, "message": "pause sent"}

    def loop() -> None:        # the run loop's side: take the stop, report the standstill
        while not controls.stop_requested():
            time.sleep(0.005)
        controls.report_stopped({"latency_s": 0.31, "source": "the user (monitor)"})
    t = threading.Thread(target=loop)
    t.start()
    reply = send("stop")
    t.join()
    assert reply["ok"] and reply["latency_s"] == 0.31
    assert [(c, s) for c, s, _ in controls.poll()] == [("pause", "the user (monitor)"),
                                                       ("stop", "the user (monitor)")]


def test_perception_points_are_projected() -> None:
    import numpy as np
    K = np.array([[500.0, 0, 320], [0, 500.0, 240], [0, 0, 1]])
    T_world_cam = np.eye(4)
    assert project(K, T_world_cam, np.array([0.1, -0.2, 2.0])) == (345.0, 190.0)
    assert project(K, T_world_cam, np.array([0.0, 0.0, -1.0])) is None
    found = dict(_points({"handle": {"pivot": [1, 2, 3], "length": 0.1, "kind": "lever"},
                          "door": {"normal": [0, 0, 1.0], "flag": [True, False, True]}}))
    assert found == {"handle.pivot": [1.0, 2.0, 3.0], "door.normal": [0.0, 0.0, 1.0]}


def test_samples_read_the_world_without_closing_a_bite() -> None:
    import numpy as np

    from adl_exec.monitor.probe import measure

    class Door:
        kind = "articulated"

        def measures(self) -> dict:
            return {"door_angle_deg": 12.5, "door_max_angle_deg": 20.0, "door_unlatched": True}

    class Scorer:
        kind = "bite_scorer"

        def tilt_deg(self) -> float:
            return 3.0

        def on_spoon(self) -> np.ndarray:
            return np.array([True, False, True])

        def head_clearance(self, body: int) -> float:
            return 0.2 if body == 7 else -1.0

        def measures(self) -> dict:           # the scorer's summary closes the current bite
            raise AssertionError("a sample must not ask the bite scorer for its summary")

    class Robot:
        body = 7

        def joint_state(self) -> tuple:
            return np.zeros(7), np.array([0.1, -0.5, 0, 0, 0, 0, 0.2])

    class Backend:
        robot = Robot()
        entities = {"door": Door(), "feeding": Scorer()}

    assert measure(Backend()) == {
        "joint_speed_max_rad_s": 0.5, "joint_speeds_rad_s": [0.1, -0.5, 0, 0, 0, 0, 0.2],
        "door_angle_deg": 12.5, "spoon_tilt_deg": 3.0, "food_on_spoon": 2,
        "head_clearance_m": 0.2}
