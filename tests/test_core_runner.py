"""run_task and ``adl-exec run`` end to end on fake skills and a fake backend."""

import io
import json

import pytest
from core_fakes import *  # noqa: F403  (pytest fixtures: backend, fixtures, registry, script)

from adl_exec import cli, runner
from adl_exec.console import ConsoleReporter
from adl_exec.runner import run_task


@pytest.fixture
def quiet():
    return ConsoleReporter(io.StringIO())


def go(fixtures, registry, backend, tmp_path, console, **kw):
    return run_task(fixtures / "door_task.yaml", registry=registry,
                    backend_factory=lambda world, path, seed, gui: backend,
                    runs_root=tmp_path / "runs", console=console, **kw)


def test_success_summary_and_files(fixtures, registry, backend, tmp_path, quiet, script):
    script.ticks["execute"] = 3
    s = go(fixtures, registry, backend, tmp_path, quiet, seed=7)
    assert s["success"] is True and s["outcome"] == "success" and s["reason"] == ""
    assert [a["name"] for a in s["actions"]] == ["grasp(handle, gripper, home, pose2, traj1)",
                                                "turn(handle, gripper, pose2, pose3, traj2, 45)"]
    assert s["measures"] == {"door_angle_deg": 21.5} and s["seed"] == 7
    assert s["sim_s"] == pytest.approx(0.12) and backend.closed
    out = tmp_path / "runs" / s["out_dir"].split("/")[-1]
    assert out.name.startswith("test_door-") and out.name.endswith("-seed7")
    assert json.loads((out / "summary.json").read_text())["success"] is True
    kinds = [json.loads(line)["kind"] for line in (out / "events.jsonl").read_text().splitlines()]
    assert kinds[0] == "run_start" and kinds[-1] == "run_end" and "verdict" in kinds
    assert "tick_status" in kinds and "skill_call" in kinds and "action" in kinds
    text = quiet.stream.getvalue()
    assert "grasp(handle, gripper, home, pose2, traj1)  RUNNING" in text
    assert "==== verdict: SUCCESS ====" in text and "door_angle_deg: 21.5" in text
    # a second run never overwrites the first
    s2 = go(fixtures, registry, backend, tmp_path, quiet, seed=7)
    assert s2["out_dir"] != s["out_dir"]


def test_failure_reason_and_sim_limit(fixtures, registry, backend, tmp_path, quiet, script):
    script.fail["isTurnPossible"] = "handle out of reach"
    s = go(fixtures, registry, backend, tmp_path, quiet)
    assert s["success"] is False and s["outcome"] == "failure"
    assert s["reason"] == ("check: isTurnPossible(traj2, pose3, handle, pose2, 45) failed: "
                           "handle out of reach")
    assert s["actions"][-1]["status"] == "failure"
    del script.fail["isTurnPossible"]
    script.ticks["execute"] = 10**6
    s = go(fixtures, registry, backend, tmp_path, quiet, sim_limit=0.5)
    assert s["reason"] == "task exceeded its sim-time limit of 0.5 s"
    assert script.halts == ["execute"] and backend.brakes >= 1


def test_the_world_sets_the_time_limits(fixtures, registry, backend, tmp_path, quiet, script):
    """A world's ``limits:`` bound the run unless the caller gives its own."""
    world = tmp_path / "world.yaml"
    world.write_text((fixtures / "world.yaml").read_text()
                     + "limits: {sim_s: 0.3, wall_s: 50}\n")
    script.ticks["execute"] = 10**6
    s = go(fixtures, registry, backend, tmp_path, quiet, world_path=world)
    assert s["reason"] == "task exceeded its sim-time limit of 0.3 s"
    assert 0.3 <= s["sim_s"] < 0.5
    assert runner.world_limits({"limits": {"sim_s": 900}}, None, 20.0) == (900.0, 20.0)
    assert runner.world_limits({}, None, None) == (300.0, 600.0)


def test_skill_exception_does_not_crash(fixtures, registry, backend, tmp_path, quiet, script):
    script.raises["detect_handle"] = ValueError("camera unplugged")
    s = go(fixtures, registry, backend, tmp_path, quiet)
    assert "skill detect_handle raised ValueError: camera unplugged" in s["reason"]
    events = (tmp_path / "runs").glob("*/events.jsonl")
    text = next(events).read_text()
    assert "Traceback" in text  # the traceback is kept in the log, not printed


def test_ctrl_c_halts_and_writes_summary(fixtures, registry, backend, tmp_path, quiet, script,
                                         monkeypatch):
    script.ticks["execute"] = 10**6
    calls = {"n": 0}
    real = backend.advance

    def advance(dt):
        calls["n"] += 1
        if calls["n"] == 5:
            raise KeyboardInterrupt
        real(dt)

    backend.advance = advance
    s = go(fixtures, registry, backend, tmp_path, quiet, out_dir=tmp_path / "out")
    assert s["interrupted"] and "Ctrl-C" in s["reason"]
    assert script.halts == ["execute"] and backend.brakes >= 1 and backend.closed
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["interrupted"]


def test_cli_run_exit_codes_and_json(fixtures, registry, backend, tmp_path, capsys, monkeypatch,
                                     script):
    monkeypatch.setattr(runner, "load_backend_factory", lambda name: lambda *a: backend)
    monkeypatch.chdir(tmp_path)
    rc = cli.main(["run", "please open the door", "--trees", str(fixtures), "--json"],
                  registry=registry)
    out = capsys.readouterr().out.strip().splitlines()
    assert rc == 0 and json.loads(out[-1])["task"] == "test_door"
    script.fail["graspHeld"] = "nothing held"
    rc = cli.main(["run", "open door", "--trees", str(fixtures)], registry=registry)
    assert rc == 1
    rc = cli.main(["run", "make coffee", "--trees", str(fixtures)], registry=registry)
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith('error: no task matches "make coffee"; did you mean: "')


def test_cli_tree_and_skills(fixtures, registry, capsys, tmp_path):
    assert cli.main(["tree", str(fixtures / "door_task.yaml"), "--dot", str(tmp_path / "t.dot")],
                    registry=registry) == 0
    out = capsys.readouterr().out
    assert "retry×3" in out and "grasp(handle, gripper, home, pose2, traj1)" in out
    assert "digraph" in (tmp_path / "t.dot").read_text()
    assert cli.main(["skills"], registry=registry) == 0
    out = capsys.readouterr().out
    assert "isMotionPossible(out traj: Trajectory, in start: Any, in goal: Any) — fake" in out


def test_a_skill_raising_on_resume_is_a_failure_not_a_crash(fixtures, registry, backend,
                                                            tmp_path, quiet, script):
    """A pause, then a resume that the running skill cannot honour (the motion cannot be
    re-timed): the skill is halted (the arm brakes) and fails with the error; the run ends
    as a reported failure, not a crash of the executive."""
    from adl_exec.faultspec import parse_fault_arg
    script.ticks["execute"] = 40
    script.raises["execute.resume"] = RuntimeError("no feasible time parameterisation")
    s = go(fixtures, registry, backend, tmp_path, quiet,
           faults=[parse_fault_arg("user.pause@t=0.1 resume_after=0.1")])
    assert s["outcome"] not in ("crash", "hang"), s["reason"]
    assert s["success"] is False
    assert "execute raised RuntimeError: no feasible time parameterisation" in s["reason"]
    assert "execute" in script.halts and backend.brakes >= 1
