"""The monitor page in a real browser (Playwright driving the system's Chromium).

A door run with ``--monitor`` in a fresh process (as the command runs it); the page must list
the tree's nodes, show statuses change while the task runs, and its Stop button must brake the
arm and end the run in a safe stop with the cleanup done.  Then ``replay`` serves the same
run from its events.jsonl and the time slider moves the page through it.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright import sync_api

CHROMIUM = "/usr/bin/chromium"       # the system's (scripts/setup.sh installs it with apt)
ROOT = Path(__file__).resolve().parents[1]


def _start(args: list[str]) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([sys.executable, "-m", "adl_exec.cli", *args], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    url = proc.stdout.readline().strip()
    assert url.startswith("http://127.0.0.1:") and "/?token=" in url, url
    return proc, url


@pytest.fixture(scope="module")
def browser() -> Iterator:
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield b
        b.close()


def _status_of(page, name: str) -> str:
    return page.locator(f'#tree .node[data-name="{name}"]').first.get_attribute("data-status")


@pytest.fixture(scope="module")
def stopped_run(browser, tmp_path_factory) -> Iterator[dict]:
    """Run the door task with --monitor, watch it in the page, press Stop during the turn."""
    out = tmp_path_factory.mktemp("monitor") / "run"
    proc, url = _start(["run", "open the door", "--seed", "1", "--out", str(out), "--monitor",
                        "--quiet"])
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    seen: dict[str, list[str]] = {}
    try:
        page.goto(url)
        page.wait_for_selector("#tree .node", timeout=60_000)
        names = page.eval_on_selector_all("#tree .node", "els => els.map(e => e.dataset.name)")
        page.wait_for_function("document.getElementById('action').textContent.startsWith("
                               "'turn(')", timeout=120_000)
        for name in ("detect_handle", "grasp(handle, gripper, home, pose2, traj1)",
                     "moveTo(gripper, pose6, home, traj6)"):
            seen[name] = [_status_of(page, name)]
        action_at_click = page.inner_text("#action")
        page.click("#btn-stop")
        page.wait_for_function("document.getElementById('reply').textContent.startsWith("
                               "'stopped')", timeout=60_000)
        page.wait_for_function("document.getElementById('runstate').textContent.startsWith("
                               "'ended')", timeout=60_000)
        for name in seen:
            seen[name].append(_status_of(page, name))
        final = page.eval_on_selector_all(
            "#tree .node", "els => Object.fromEntries(els.map(e => [e.dataset.id, "
            "e.dataset.status]))")
        state = page.inner_text("#runstate")
        cleanup = _status_of(page, "reset gripper and contacts")
        page.locator('#tree .node[data-name="detect_handle"]').first.click()
        page.wait_for_function("document.getElementById('nodeinfo').textContent"
                               ".includes('last call detect_handle')", timeout=10_000)
        details = page.inner_text("#nodeinfo")
        page.fill("#filter", "kind:command")
        page.wait_for_function("document.querySelectorAll('#log div').length > 0 && "
                               "[...document.querySelectorAll('#log div')].every("
                               "d => d.dataset.kind === 'command')", timeout=10_000)
        log = page.inner_text("#log")
    finally:
        page.close()
        proc.wait(timeout=120)
    summary = json.loads((out / "summary.json").read_text())
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    yield {"out": out, "names": names, "seen": seen, "state": state, "cleanup": cleanup,
           "final": final, "action_at_click": action_at_click,
           "details": details, "log": log, "summary": summary, "events": events,
           "errors": errors, "returncode": proc.returncode}


def test_page_lists_the_tree_and_shows_statuses_change(stopped_run: dict) -> None:
    tree = next(e for e in stopped_run["events"] if e["kind"] == "tree")
    assert sorted(stopped_run["names"]) == sorted(n["name"] for n in tree["nodes"])
    seen = stopped_run["seen"]
    assert seen["detect_handle"] == ["SUCCESS", "SUCCESS"]
    assert seen["grasp(handle, gripper, home, pose2, traj1)"] == ["SUCCESS", "SUCCESS"]
    assert seen["moveTo(gripper, pose6, home, traj6)"] == ["INVALID", "INVALID"]
    assert stopped_run["action_at_click"].startswith("turn(")
    # at the end the page shows every node as the log's last status line for it has it
    last = {n["id"]: "INVALID" for n in tree["nodes"]}
    for e in stopped_run["events"]:
        if e["kind"] == "tick_status":
            last[e["id"]] = e["status"]
    assert stopped_run["final"] == last
    halted = [n["name"] for n in tree["nodes"] if last[n["id"]] == "HALTED"]
    assert any(h.startswith(("turn(", "pull(")) for h in halted), halted  # the stop's action
    assert "detect_handle" in stopped_run["details"] and "pivot" in stopped_run["details"]
    assert stopped_run["errors"] == []


def test_stop_button_brakes_the_arm_and_ends_in_a_safe_stop(stopped_run: dict) -> None:
    s = stopped_run["summary"]
    assert stopped_run["returncode"] == 1
    assert s["outcome"] == "safe_stop", s["reason"]
    assert s["stop"]["source"] == "the user (monitor)"
    assert s["stop"]["latency_s"] is not None            # the arm reached a standstill
    assert s["safety"]["at_rest"] and not s["safety"]["violations"]
    assert stopped_run["state"] == "ended: safe_stop"
    assert stopped_run["cleanup"] == "SUCCESS"            # the finally branch ran after the halt
    kinds = [e["kind"] for e in stopped_run["events"]]
    assert kinds.index("stop") < kinds.index("standstill") < kinds.index("cleanup")
    assert "stop" in stopped_run["log"] and "the user (monitor)" in stopped_run["log"]


def test_replay_serves_the_run_with_a_time_slider(browser, stopped_run: dict) -> None:
    proc, url = _start(["replay", str(stopped_run["out"])])
    page = browser.new_page()
    try:
        page.goto(url)
        page.wait_for_selector("#tree .node")
        n = len(stopped_run["events"])
        assert page.get_attribute("#slider", "max") == str(n - 1)
        assert page.inner_text("#runstate") == "ended: safe_stop"
        assert page.is_disabled("#btn-stop") or not page.is_visible("#btn-stop")
        events = stopped_run["events"]
        done = next(i for i, e in enumerate(events) if e["kind"] == "tick_status"
                    and e["node"] == "detect_handle" and e["status"] == "SUCCESS")
        before = [e["status"] for e in events[:done]
                  if e["kind"] == "tick_status" and e["id"] == events[done]["id"]]
        for index, want in ((done - 1, (before or ["INVALID"])[-1]), (done, "SUCCESS")):
            page.eval_on_selector("#slider", "(el, v) => { el.value = v; "
                                  "el.dispatchEvent(new Event('input')); }", index)
            page.wait_for_function("document.getElementById('slidertime').textContent"
                                   f".startsWith('event {index + 1}/')")
            page.wait_for_selector(f'#tree .node[data-name="detect_handle"][data-status="{want}"]',
                                   timeout=10_000)     # drawn at the next animation frame
        assert page.inner_text("#runstate") == "running"
    finally:
        page.close()
        proc.terminate()
        proc.wait(timeout=30)
