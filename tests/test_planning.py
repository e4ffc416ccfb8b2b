"""Planning from a goal (unified-planning + pyperplan) on fake skills: PDDL out and back,
plans as short as the hand-written trees, the plan: node, replanning, unreachable goals."""

from __future__ import annotations

import json

import pddl
import pytest
from core_fakes import *  # noqa: F403  (pytest fixtures: backend, fixtures, registry, script)
from core_fakes import FIXTURES, Script, make_skills

from adl_exec.console import ConsoleReporter
from adl_exec.errors import SpecErrors
from adl_exec.grammar import parse_call
from adl_exec.planning.model import model_domain
from adl_exec.planning.plan_tree import causal_links, invalidated_by
from adl_exec.planning.planner import solve
from adl_exec.planning.problem import PlanTask
from adl_exec.registry import SkillRegistry
from adl_exec.runner import run_task
from adl_exec.schema import load_domain, load_task
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.state import ground

PLANNING = FIXTURES / "planning"
INIT = {ground(parse_call(a)) for a in ("Empty(gripper)", "At(gripper, home)")}


class CurrentPose(Skill):
    name = "currentPose"
    description = "fake: the arm's configuration"
    params = (Param("pose", "JointConfig", "out"),)

    def start(self, inputs):
        return SkillResult.success(pose=[0.0] * 7)


class ArmAt(Skill):
    name = "armAt"
    description = "fake: the arm is at a configuration"
    params = (Param("pose", "JointConfig"),)

    def start(self, inputs):
        return SkillResult.success()


@pytest.fixture
def preg(script: Script) -> SkillRegistry:
    return SkillRegistry([*make_skills(script), CurrentPose, ArmAt], discover=False)


def plan(registry, goal, atoms=INIT, bound=None):
    dm = model_domain(load_domain(PLANNING / "domain.yaml", registry), registry)
    return solve(dm, PlanTask(set(atoms), [parse_call(g) for g in goal],
                              bound or {"home": "JointConfig"}, ["gripper"]))


def run_plan(tmp_path, preg, backend, tree=PLANNING / "plan_task.yaml"):
    return run_task(tree, registry=preg, backend_factory=lambda *a: backend,
                    out_dir=tmp_path / "run", console=ConsoleReporter(None))


def events(tmp_path, kind):
    lines = (tmp_path / "run" / "events.jsonl").read_text().splitlines()
    return [e for e in map(json.loads, lines) if e["kind"] == kind]


def test_door_plan_is_the_hand_written_sequence(preg):
    result = plan(preg, ["DoorOpen(door)"])
    assert [str(s) for s in result.steps] == [
        "perceiveDoor(handle, door)",
        "grasp(handle, gripper, home, grasp_p2, grasp_traj)",
        "turn(handle, gripper, grasp_p2, turn_p2, turn_traj, 45)",
        "pull(door, handle, gripper, turn_p2, pull_p2, pull_traj, 25)"]


def test_known_objects_are_not_perceived_again(preg):
    atoms = INIT | {("Known", ("handle",)), ("Known", ("door",))}
    result = plan(preg, ["DoorOpen(door)"], atoms, {"home": "JointConfig",
                                                    "handle": "HandleEstimate",
                                                    "door": "DoorEstimate"})
    assert [s.action for s in result.steps] == ["grasp", "turn", "pull"]


def test_lost_grasp_plans_let_go_and_regrasp(preg):
    """After a slip during turn: the hand holds nothing, and the arm is not where any
    symbol says (the turn's body moved it): let go, go home, grasp again."""
    atoms = {("At", ("gripper", "somewhere")), ("Known", ("handle",)), ("Known", ("door",))}
    bound = {"home": "JointConfig", "handle": "HandleEstimate", "door": "DoorEstimate",
             "grasp_p2": "Grasp"}
    result = plan(preg, ["DoorOpen(door)"], atoms, bound)
    assert [str(s) for s in result.steps][:2] == [
        "letGo(gripper, somewhere, home, letGo_here, letGo_back, letGo_traj, letGo_home_traj)",
        "grasp(handle, gripper, home, grasp_p2, grasp_traj)"]
    assert [s.action for s in result.steps][2:] == ["turn", "pull"]


def test_causal_links_tell_which_steps_a_failure_invalidates(preg):
    result = plan(preg, ["DoorOpen(door)", "Empty(gripper)"])
    dm = model_domain(load_domain(PLANNING / "domain.yaml", preg), preg)
    links = causal_links(result.steps, dm)
    names = [s.action for s in result.steps]
    assert names == ["perceiveDoor", "grasp", "turn", "pull", "release"]
    assert any(lk.supplier == 0 and lk.consumer == 1 and lk.atom == ("Known", ("handle",))
               for lk in links)
    assert invalidated_by(2, links) == [3, 4]      # turn fails: pull and release are void
    assert invalidated_by(0, links) == [1, 2, 3, 4]


def test_unreachable_goal(preg):
    result = plan(preg, ["DoorOpen(door)", "Turned(door)"])
    assert not result.found and result.steps is None


def test_plan_node_runs_the_plan(tmp_path, preg, backend, script):
    summary = run_plan(tmp_path, preg, backend)
    assert summary["success"], summary["reason"]
    # release + moveTo home: letGo (open, back off, plan home from where the arm is)
    assert [a["name"].split("(")[0] for a in summary["actions"]] == [
        "perceiveDoor", "grasp", "turn", "pull", "letGo"]
    (p,) = events(tmp_path, "plan")
    assert p["status"].startswith("solved") and len(p["steps"]) == 5
    assert "DoorOpen(door)" in summary["state"] and "At(gripper, home)" in summary["state"]
    # the steps run the domain's lifecycle: checks, run, verify sensors
    names = [c[0] for c in script.calls]
    assert names[:2] == ["detect_handle", "updatePlanningScene"]
    assert "graspHeld" in names and "doorOpened" in names


def test_failing_step_resenses_and_replans(tmp_path, preg, backend, script):
    """turn fails once (a slip: the fingers hold nothing): In(handle, gripper) is sensed
    false, and the replan lets go and grasps again before turning."""
    cls = preg.get("graspHeld")
    real_start = cls.start
    calls = {"n": 0}

    def start(self, inputs):    # 1: grasp's verify; 2: turn's verify; 3: the re-sensing
        calls["n"] += 1
        if calls["n"] in (2, 3):
            return SkillResult.failure("fingers closed on nothing")
        return real_start(self, inputs)
    cls.start = start
    turned = preg.get("handleTurned")
    turned_start = turned.start

    def turned_now(self, inputs):    # as the real sensor: turned *and still holding*
        if calls["n"] in (2, 3):
            return SkillResult.failure("not holding the handle")
        return turned_start(self, inputs)
    turned.start = turned_now
    summary = run_plan(tmp_path, preg, backend)
    assert summary["success"], summary["reason"]
    acts = [(a["name"].split("(")[0], a["status"]) for a in summary["actions"]]
    assert ("turn", "failure") in acts
    after = [n for n, s in acts[acts.index(("turn", "failure")) + 1:]]
    assert after[:3] == ["letGo", "grasp", "turn"]
    (rp,) = events(tmp_path, "replan")
    assert "turn(" in rp["why"] and "In(handle, gripper)" in rp["sensing"]
    assert rp["dropped"] == ["At(gripper, grasp_p2) -> At(gripper, somewhere)"]
    plans = events(tmp_path, "plan")
    assert len(plans) == 2 and plans[1]["why"] == rp["why"]
    (failed,) = events(tmp_path, "plan_step_failed")
    assert failed["invalidates"][0].startswith("pull(")


def test_replans_run_out_then_safe_reported_stop(tmp_path, preg, backend, script):
    script.fail["isPullPossible"] = "the door does not move"
    script.fail["doorOpened"] = "the door is shut"      # the re-sensing sees it shut
    summary = run_plan(tmp_path, preg, backend)
    assert not summary["success"]
    assert "gave up after 2 replan(s)" in summary["reason"]
    assert "the door does not move" in summary["reason"]
    assert len(events(tmp_path, "replan")) == 2
    assert events(tmp_path, "plan_stop")


def test_unreachable_goal_is_reported_before_anything_moves(tmp_path, preg, backend, script):
    tree = tmp_path / "t.yaml"
    tree.write_text((PLANNING / "plan_task.yaml").read_text()
                    .replace("domain: domain.yaml", f"domain: {PLANNING / 'domain.yaml'}")
                    .replace("world: world.yaml", f"world: {PLANNING / 'world.yaml'}")
                    .replace("[DoorOpen(door), Empty(gripper), At(gripper, home)]",
                             "[DoorOpen(door), Turned(door)]"))
    summary = run_plan(tmp_path, preg, backend, tree)
    assert not summary["success"]
    assert "unreachable" in summary["reason"] and "Turned(door)" in summary["reason"]
    assert script.calls == [] and summary["actions"] == []


def test_plan_node_errors_are_positioned(tmp_path, preg):
    bad = tmp_path / "bad.yaml"
    bad.write_text((PLANNING / "plan_task.yaml").read_text()
                   .replace("domain: domain.yaml", f"domain: {PLANNING / 'domain.yaml'}")
                   .replace("world: world.yaml", f"world: {PLANNING / 'world.yaml'}")
                   .replace("DoorOpen(door), Empty", "DoorOpn(door), Empty")
                   .replace("replans: 2", "replans: -1, engine: fastdownward"))
    with pytest.raises(SpecErrors) as exc:
        load_task(bad, preg)
    text = str(exc.value)
    assert "bad.yaml:8:" in text and "unknown predicate 'DoorOpn'" in text
    assert "a number of replans" in text
    assert "expected pyperplan or fast-downward (did you mean 'fast-downward'?)" in text


def test_pddl_written_parses_back_and_solves(tmp_path, preg):
    from adl_exec.planning.pddl_writer import write_pddl
    spec = load_task(PLANNING / "plan_task.yaml", preg)
    files = write_pddl(spec.domain, preg, tmp_path, spec)
    assert sorted(f.name for f in files) == ["domain.pddl", "problem.pddl"]
    dom = pddl.parse_domain(tmp_path / "domain.pddl")
    prob = pddl.parse_problem(tmp_path / "problem.pddl")
    assert {a.name.lower() for a in dom.actions} >= {"grasp", "turn", "pull", "perceivedoor"}
    assert len(prob.goal.operands) == 3
    # a standard planner accepts the files: pyperplan on the written text
    from unified_planning.engines import CompilationKind
    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import Compiler, OneshotPlanner
    problem = PDDLReader().parse_problem(str(tmp_path / "domain.pddl"),
                                         str(tmp_path / "problem.pddl"))
    kind = CompilationKind.NEGATIVE_CONDITIONS_REMOVING
    with Compiler(problem_kind=problem.kind, compilation_kind=kind) as c:
        compiled = c.compile(problem, kind).problem
    with OneshotPlanner(name="pyperplan", params={"search": "bfs"}) as planner:
        result = planner.solve(compiled)
    assert len(result.plan.actions) == 5


def test_cli_pddl_writes_files_and_rejects_bad_goals(tmp_path, preg, capsys):
    from adl_exec.cli import main
    out = tmp_path / "pddl"
    assert main(["pddl", str(PLANNING / "domain.yaml"), "--tree",
                 str(PLANNING / "plan_task.yaml"), "-o", str(out)], registry=preg) == 0
    assert (out / "domain.pddl").is_file() and (out / "problem.pddl").is_file()
    assert pddl.parse_problem(out / "problem.pddl").name
    assert main(["pddl", str(PLANNING / "domain.yaml"), "-o", str(tmp_path / "d")],
                registry=preg) == 0
    assert sorted(p.name for p in (tmp_path / "d").iterdir()) == ["domain.pddl"]
    capsys.readouterr()
    assert main(["pddl", str(PLANNING / "domain.yaml"), "--tree",
                 str(PLANNING / "plan_task.yaml"), "--goal", "DoorOpen(door), Turned(x, y)",
                 "-o", str(out)], registry=preg) == 2
    err = capsys.readouterr().err
    assert "--goal:1:17: error: found Turned(x, y) with 2 argument(s), expected 1" in err


def test_cli_run_goal_plans_with_the_task_of_the_world(tmp_path, preg, backend, monkeypatch,
                                                        capsys):
    from adl_exec import runner
    from adl_exec.cli import main
    monkeypatch.setattr(runner, "load_backend_factory", lambda name: lambda *a: backend)
    code = main(["run", "--goal", "DoorOpen(door)", "--world", str(PLANNING / "world.yaml"),
                 "--trees", str(PLANNING), "--out", str(tmp_path / "run"), "--json"],
                registry=preg)
    out = capsys.readouterr().out
    assert code == 0, out
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["task"] == "test_plan_door_goal"
    assert [a["name"].split("(")[0] for a in summary["actions"]] == [
        "perceiveDoor", "grasp", "turn", "pull"]
    (p,) = events(tmp_path, "plan")
    assert p["goal"] == "DoorOpen(door)" and len(p["steps"]) == 4


def test_pyperplans_own_parser_solves_a_written_strips_problem(tmp_path, preg):
    """Without negative goals the files are plain STRIPS + typing: the pyperplan command
    (its own PDDL parser, not unified-planning's) solves them."""
    import subprocess
    import sys
    from pathlib import Path

    from adl_exec.planning.pddl_writer import write_pddl
    spec = load_task(PLANNING / "plan_task.yaml", preg)
    write_pddl(spec.domain, preg, tmp_path, spec, [parse_call("DoorOpen(door)")])
    exe = Path(sys.executable).parent / "pyperplan"
    done = subprocess.run([str(exe), str(tmp_path / "domain.pddl"), str(tmp_path / "problem.pddl")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    plan = (tmp_path / "problem.pddl.soln").read_text().split("\n")
    assert [p.strip("()").split()[0] for p in plan if p.strip()] == [
        "perceivedoor", "grasp", "turn", "pull"]
