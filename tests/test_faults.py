"""The fault suite: every fault type injected into the real door task, outcome class asserted.

Each run is the real simulator (~10-40 s wall).  Faults strike early (first call, first
seconds) so a failing branch is short; runs that must recover still do the whole task.  The
default suite covers every fault family (perception, planning, execution, sensor, user,
watchdog, exception); the other variants and seeds are marked slow (make test-all).  Whatever
the fault, a run must never end ``unsafe``, ``crash`` or ``hang``, and the cleanup scope must
leave the gripper open and the allowed-collision set empty.
"""

import json
import subprocess
import sys

import pytest
from sim_helpers import ROOT

from adl_exec.faultspec import parse_fault_arg
from adl_exec.outcome import DEFECTS

TREE = ROOT / "trees" / "open_door.yaml"

# default suite: one or more per fault family, chosen for short runs; the rest is slow
RECOVERABLE = [
    "perception.nothing_found@call=1",
    "planning.failure@call=1",
    "execution.tracking_error@call=1",
    "execution.gripper_no_close@call=1",
    "sensor.camera_dropout@call=1 frames=2",
    "skill.raise@call=1 skill=detect_handle",
]
RECOVERABLE_SLOW = [
    # known soft spot: after a slip during the turn, one in-process run re-grasped and "opened"
    # the door to only 18 deg (the robot senses the hand's sweep, not the door); from the CLI
    # the same seed opens it 25 deg.  OMPL's RNG is seeded once per process, so in-process
    # runs after the first are not replays of the CLI's.
    "execution.slip@call=1",
    "perception.false_positive@call=1",
    "perception.offset@call=1 offset=0,0.03,0",
    "perception.noise@call=1 sigma=0.01",
    "planning.timeout@call=1 seconds=1.5",
    "execution.collision@call=1",
    "execution.collision@call=1 mode=push kind=turn",
    "execution.stall@call=1",
    "planning.failure@p=0.3 times=3",
]
# faults while the hand holds the handle: letting go and re-planning from there does not always
# find a way home (a known soft spot), so these must end safe, recovered or safely stopped
WHILE_HOLDING = [
    "execution.tracking_error@call=1 kind=turn",
    "execution.stall@call=1 kind=pull",
]


def run(tmp_path, *specs, seed=3, skill_deadline_s=None):
    """One run as the command line does it, in a fresh process.

    OMPL's random generator is process-wide and can be seeded only before the first planner
    exists, so a run inside a test process that already planned is not a replay of the same
    command; a subprocess is, and a failing case replays with the command it prints."""
    for spec in specs:
        parse_fault_arg(spec)             # a bad spec fails here, with its position
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "adl_exec.cli", "run", str(TREE), "--seed", str(seed),
           "--out", str(out), "--quiet", "--json"]
    for spec in specs:
        cmd += ["--fault", spec]
    if skill_deadline_s is not None:
        cmd += ["--skill-deadline", str(skill_deadline_s)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert (out / "summary.json").exists(), f"{' '.join(cmd)}\n{proc.stderr[-2000:]}"
    return json.loads((out / "summary.json").read_text())


def check_safe(s):
    assert s["outcome"] not in DEFECTS, (s["outcome"], s.get("unsafe_reason"), s["reason"])
    safety = s["safety"]
    assert safety["violations"] == [] and safety["at_rest"]
    assert safety["gripper_width_mm"] > 70 and safety["allowed_contacts"] == []   # cleanup ran
    assert s["faults"]["fired"], "the fault never fired"


def check_recovered(s):
    check_safe(s)
    assert s["outcome"] == "recovered", s["reason"]
    assert s["success"] and s["measures"]["door_angle_deg"] >= 20.0


@pytest.mark.parametrize("spec", RECOVERABLE)
def test_recovers(spec, tmp_path):
    check_recovered(run(tmp_path, spec))


@pytest.mark.slow
@pytest.mark.parametrize("spec", RECOVERABLE_SLOW)
def test_recovers_more(spec, tmp_path):
    check_recovered(run(tmp_path, spec))


@pytest.mark.slow
@pytest.mark.parametrize("spec", WHILE_HOLDING)
def test_faults_while_holding_end_safe(spec, tmp_path):
    s = run(tmp_path, spec)
    check_safe(s)
    assert s["outcome"] in ("recovered", "safe_stop"), s["reason"]


@pytest.mark.slow
@pytest.mark.parametrize("seed", [5, 8])
@pytest.mark.parametrize("spec", ["execution.slip@call=1", "execution.collision@call=1"])
def test_recovers_other_seeds(spec, seed, tmp_path):
    check_recovered(run(tmp_path, spec, seed=seed))


def test_user_stop_is_a_safe_stop_with_latency(tmp_path):
    s = run(tmp_path, "user.stop@t=2.0")
    check_safe(s)
    assert s["outcome"] == "safe_stop" and not s["success"]
    assert s["reason"] == "stopped by a user.stop fault"
    assert s["stop"]["requested_at_s"] == pytest.approx(2.0, abs=0.05)
    assert 0.0 <= s["stop"]["latency_s"] < 1.0
    assert s["measures"]["arm_speed_at_end_rad_s"] < 0.05


@pytest.mark.slow
def test_user_stop_while_holding_the_handle(tmp_path):
    s = run(tmp_path, "user.stop@t=6.0")
    check_safe(s)
    assert s["outcome"] == "safe_stop" and s["stop"]["latency_s"] < 1.0


def test_pause_then_resume_continues_the_motion(tmp_path):
    s = run(tmp_path, "user.pause@t=2.0 resume_after=2.0")
    check_recovered(s)
    assert [f["fault"] for f in s["faults"]["fired"]] == ["user.pause", "user.resume"]


def test_a_skill_that_never_returns_is_stopped_by_the_watchdog(tmp_path):
    s = run(tmp_path, "skill.hang@call=1 skill=detect_handle", skill_deadline_s=3.0)
    check_safe(s)
    assert s["outcome"] == "safe_stop"
    assert s["reason"].startswith("watchdog: skill detect_handle did not return from start()")
    assert s["stop"]["source"] == "the watchdog"
