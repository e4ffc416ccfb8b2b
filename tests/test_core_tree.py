"""Composites and decorators built from YAML, ticked against a fake sim clock."""

import textwrap

import numpy as np
import pytest
from core_fakes import *  # noqa: F403  (pytest fixtures: backend, fixtures, registry, script)
from py_trees.common import Status as PT

from adl_exec.builder import build
from adl_exec.schema import load_task
from adl_exec.skill import SkillContext
from adl_exec.skillcall import Runtime
from adl_exec.state import WorldState, ground


def make(tmp_path, fixtures, registry, backend, tree: str,
         init="[Empty(gripper), At(gripper, home)]"):
    p = tmp_path / "t.yaml"
    p.write_text(f"task: t\ndomain: {fixtures / 'domain.yaml'}\nworld: {fixtures / 'world.yaml'}\n"
                 f"init: {init}\ntree:\n" + textwrap.indent(textwrap.dedent(tree), "  "))
    (tmp_path / "sub_grasp.yaml").write_text((fixtures / "sub_grasp.yaml").read_text())
    spec = load_task(p, registry)
    rt = Runtime(registry, SkillContext(clock=backend), spec.domain,
                 WorldState(ground(c) for c in spec.init), backend=backend, evaluator=backend)
    rt.bindings.bind("home", np.zeros(7), "JointConfig")
    return build(spec.root, rt), rt


def run(root, backend, limit=500):
    for _ in range(limit):
        root.tick_once()
        if root.status != PT.RUNNING:
            break
        backend.advance(0.02)
    return root.status


def test_retry_succeeds_after_failures(tmp_path, fixtures, registry, backend, script):
    root, _ = make(tmp_path, fixtures, registry, backend,
                   "retry: {times: 3, child: {skill: detect_handle}}")
    assert root.name == "retry×3"
    orig = script.fail
    orig["detect_handle"] = "no handle"
    root.tick_once()
    assert root.status == PT.RUNNING and "attempt 1 failed: detect_handle: no handle" in \
        root.feedback_message
    del orig["detect_handle"]
    assert run(root, backend) == PT.SUCCESS
    calls = [c for c in script.calls if c[0] == "detect_handle"]
    assert len(calls) == 2


def test_retry_gives_up_with_reason(tmp_path, fixtures, registry, backend, script):
    script.fail["detect_handle"] = "no handle"
    root, _ = make(tmp_path, fixtures, registry, backend,
                   "retry: {times: 2, child: {skill: detect_handle}}")
    assert run(root, backend) == PT.FAILURE
    assert root.feedback_message == "failed 2 times; last: detect_handle: no handle"


def test_sim_timeout_halts_child(tmp_path, fixtures, registry, backend, script):
    script.ticks["countTo"] = 10_000
    root, _ = make(tmp_path, fixtures, registry, backend, """\
        sequence:
          - skill: detect_handle
          - action: grasp(handle, gripper, home, pose2, traj1)
          - timeout: {seconds: 1.0, child: {skill: countTo, in: {n: 5}}}
        """)
    assert run(root, backend) == PT.FAILURE
    assert root.children[2].name == "timeout 1s"
    assert root.children[2].feedback_message == "timed out after 1 s (sim time)"
    assert backend.time == pytest.approx(1.0, abs=0.03)
    assert script.halts == ["countTo"] and backend.brakes == 1


def test_repeat(tmp_path, fixtures, registry, backend, script):
    root, _ = make(tmp_path, fixtures, registry, backend,
                   "repeat: {times: 3, child: {wait: {seconds: 0.1}}}")
    assert root.name == "repeat×3"
    assert run(root, backend) == PT.SUCCESS
    assert backend.time == pytest.approx(0.3, abs=0.07)


def test_wait_uses_sim_time(tmp_path, fixtures, registry, backend):
    root, _ = make(tmp_path, fixtures, registry, backend, "wait: {seconds: 0.5}")
    assert root.name == "wait 0.5s"
    assert run(root, backend) == PT.SUCCESS and backend.time == pytest.approx(0.5, abs=0.021)


def test_guard_halts_child_when_condition_becomes_false(tmp_path, fixtures, registry, backend,
                                                        script):
    script.ticks["execute"] = 10_000
    root, rt = make(tmp_path, fixtures, registry, backend, """\
        guard:
          condition: Empty(gripper)
          child: {action: "moveTo(gripper, home, home, traj9)"}
        """)
    for _ in range(5):
        root.tick_once()
        backend.advance(0.02)
    assert root.status == PT.RUNNING
    rt.state.atoms.discard(("Empty", ("gripper",)))
    root.tick_once()
    assert root.status == PT.FAILURE
    assert root.feedback_message == "guard Empty(gripper) no longer holds"
    assert script.halts == ["execute"] and backend.brakes == 1
    assert root.children[0].status == PT.INVALID


def test_include_with_params(tmp_path, fixtures, registry, backend, script):
    root, rt = make(tmp_path, fixtures, registry, backend, """\
        sequence:
          - skill: detect_handle
          - include: {file: sub_grasp.yaml, params: {thing: handle, start: home}}
        """)
    assert run(root, backend) == PT.SUCCESS
    assert root.children[1].name == "grasp_it(thing=handle, start=home)"
    assert ("In", ("handle", "gripper")) in rt.state.atoms
    assert rt.bindings.type_of("gpose") == "Grasp"


def test_parallel_all_and_one(tmp_path, fixtures, registry, backend):
    root, _ = make(tmp_path, fixtures, registry, backend, """\
        parallel:
          policy: all
          children: [{wait: {seconds: 0.2}}, {wait: {seconds: 0.4}}]
        """)
    assert run(root, backend) == PT.SUCCESS and backend.time == pytest.approx(0.4, abs=0.03)
    backend.time = 0.0
    root, _ = make(tmp_path, fixtures, registry, backend, """\
        parallel:
          policy: one
          children: [{wait: {seconds: 0.2}}, {wait: {seconds: 5}}]
        """)
    assert run(root, backend) == PT.SUCCESS and backend.time == pytest.approx(0.2, abs=0.03)
    assert root.children[1].status == PT.INVALID  # the slower child was halted


def test_fallback_and_reactive(tmp_path, fixtures, registry, backend, script):
    root, _ = make(tmp_path, fixtures, registry, backend, """\
        fallback:
          - condition: not Empty(gripper)
          - skill: detect_handle
        """)
    assert run(root, backend) == PT.SUCCESS
    root, rt = make(tmp_path, fixtures, registry, backend, """\
        reactive_sequence:
          - condition: Empty(gripper)
          - wait: {seconds: 10}
        """)
    root.tick_once()
    rt.state.atoms.clear()
    root.tick_once()
    assert root.status == PT.FAILURE
