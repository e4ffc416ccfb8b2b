"""The action lifecycle, skill leaves and the shared skill-call runner, on fake skills."""

import numpy as np
import py_trees
import pytest
from core_fakes import *  # noqa: F403  (pytest fixtures: backend, fixtures, registry, script)
from py_trees.common import Status as PT

from adl_exec.action import ActionBehaviour, ConditionLeaf, SkillLeaf
from adl_exec.grammar import Lit, Sym, parse_call
from adl_exec.schema import load_domain
from adl_exec.skill import SkillContext
from adl_exec.skillcall import Runtime
from adl_exec.state import WorldState, ground


@pytest.fixture
def rt(registry, backend, fixtures):
    domain = load_domain(fixtures / "domain.yaml", registry)
    state = WorldState([ground(parse_call("Empty(gripper)")),
                        ground(parse_call("At(gripper, home)"))])
    r = Runtime(registry, SkillContext(clock=backend), domain, state, backend=backend,
                evaluator=backend)
    r.bindings.bind("home", np.zeros(7), "JointConfig")
    r.bindings.bind("handle", "H", "HandleEstimate")
    return r


def grasp(rt):
    args = tuple(Sym(s) for s in ("handle", "gripper", "home", "pose2", "traj1"))
    return ActionBehaviour("grasp(...)", rt, rt.domain.actions["grasp"], args)


def run(node, backend, limit=50):
    for _ in range(limit):
        node.tick_once()
        if node.status != PT.RUNNING:
            return node.status
        backend.advance(0.02)
    return node.status


def test_success_binds_outputs_and_applies_effects(rt, backend, script):
    script.ticks["execute"] = 2
    node = grasp(rt)
    assert run(node, backend) == PT.SUCCESS
    assert rt.state.describe() == ["At(gripper, pose2)", "In(handle, gripper)"]
    assert rt.bindings.type_of("pose2") == "Grasp" and rt.bindings.type_of("traj1") == "Trajectory"
    names = [c[0] for c in script.calls]
    assert names == ["isGraspPossible", "isMotionPossible", "openGripper", "execute",
                     "closeGripper", "graspHeld"]
    # Symbol params get the name; bound symbols their value; the grasp output feeds the goal
    assert dict(script.calls)["openGripper"] == {"gripper": "gripper"}
    assert dict(script.calls)["isMotionPossible"]["goal"] == "grasp"
    assert dict(script.calls)["graspHeld"] == {"obj": "H", "gripper": "gripper"}
    (rec,) = rt.actions
    assert rec["status"] == "success" and rec["sim_s"] == pytest.approx(0.04)


def test_precondition_failure(rt, backend):
    rt.state.atoms.discard(("Empty", ("gripper",)))
    node = grasp(rt)
    assert run(node, backend) == PT.FAILURE
    assert node.feedback_message == "precondition Empty(gripper) does not hold"


def test_check_failure(rt, backend, script):
    script.fail["isMotionPossible"] = "no collision-free path"
    node = grasp(rt)
    assert run(node, backend) == PT.FAILURE
    assert node.feedback_message == ("check: isMotionPossible(traj1, home, pose2) failed: "
                                     "no collision-free path")
    assert "openGripper" not in [c[0] for c in script.calls]
    assert rt.state.describe() == ["At(gripper, home)", "Empty(gripper)"]


def test_run_failure(rt, backend, script):
    script.fail["execute"] = "tracking error 0.2 rad"
    node = grasp(rt)
    assert run(node, backend) == PT.FAILURE
    assert node.feedback_message == "run: execute(traj1) failed: tracking error 0.2 rad"


def test_verify_failure(rt, backend, script):
    script.fail["graspHeld"] = "fingers closed on nothing (width 0.001 m)"
    node = grasp(rt)
    assert run(node, backend) == PT.FAILURE
    assert node.feedback_message == ("verify: In(handle, gripper) failed: graspHeld: fingers "
                                     "closed on nothing (width 0.001 m)")
    assert rt.actions[-1]["status"] == "failure"


def test_skill_exception_becomes_failure(rt, backend, script):
    script.raises["isGraspPossible"] = ValueError("bad handle")
    node = grasp(rt)
    assert run(node, backend) == PT.FAILURE
    assert "skill isGraspPossible raised ValueError: bad handle" in node.feedback_message


def test_unbound_input_is_named(rt, backend):
    node = SkillLeaf("execute", rt, "execute", {"traj": Sym("nothing")}, {})
    assert run(node, backend) == PT.FAILURE
    assert "symbol 'nothing' is not bound" in node.feedback_message


def test_halt_during_run_halts_skill_and_brakes(rt, backend, script):
    script.ticks["execute"] = 100
    node = grasp(rt)
    for _ in range(3):
        node.tick_once()
        backend.advance(0.02)
    assert node.status == PT.RUNNING and "execute" in node.feedback_message
    node.stop(PT.INVALID)
    assert script.halts == ["execute"] and backend.brakes == 1
    assert rt.actions[-1]["status"] == "halted"


def test_skill_leaf_binds_outputs_per_out_mapping(rt, backend, script):
    node = SkillLeaf("detect", rt, "detect_handle", {}, {"handle": "h2"})
    assert run(node, backend) == PT.SUCCESS
    assert rt.bindings.get("h2") == "handle" and rt.bindings.type_of("door") == "DoorEstimate"
    node = SkillLeaf("count", rt, "countTo", {"n": Lit(3)}, {})
    script.ticks["countTo"] = 2
    assert run(node, backend) == PT.SUCCESS and script.calls[-1] == ("countTo", {"n": 3})


def test_condition_uses_sensor_or_state(rt, backend, script):
    assert run(ConditionLeaf("c", rt, parse_call("Empty(gripper)")), backend) == PT.SUCCESS
    assert run(ConditionLeaf("c", rt, parse_call("not Empty(gripper)")), backend) == PT.FAILURE
    script.fail["graspHeld"] = "nothing held"
    node = ConditionLeaf("c", rt, parse_call("In(handle, gripper)"))
    assert run(node, backend) == PT.FAILURE and "graspHeld: nothing held" in node.feedback_message


def test_world_state_apply_and_copy():
    s = WorldState()
    s.apply([parse_call("Empty(g)"), parse_call("At(g, 1)")])
    c = s.copy()
    s.apply([parse_call("not Empty(g)")])
    assert c.holds(parse_call("Empty(g)")) and not s.holds(parse_call("Empty(g)"))
    assert s.holds(parse_call("At(g, 1)")) and s.holds(parse_call("not Empty(g)"))


def test_describe_values():
    from dataclasses import dataclass

    from adl_exec.state import describe

    @dataclass
    class D:
        a: float
        b: np.ndarray

    class L:
        def to_log(self):
            return {"x": 1}

    assert describe(np.array([1.234567, 2.0])) == [1.23457, 2.0]
    assert describe(D(1.0, np.zeros(2))) == {"a": 1.0, "b": [0.0, 0.0]}
    assert describe(L()) == {"x": 1}
    assert describe(np.zeros(100))["shape"] == [100]
    assert len(describe(list(range(50)))) == 13


def test_retry_and_repeat_over_py_trees():
    """The builder's Retry/Repeat (adl_exec.decorators) on the installed py_trees: a child that
    fails twice then succeeds, ticked to the end."""
    from adl_exec.decorators import Repeat, Retry

    def run(root: py_trees.behaviour.Behaviour) -> list[PT]:
        out: list[PT] = []
        while not out or out[-1] == PT.RUNNING:
            root.tick_once()
            out.append(root.status)
        return out

    def child(*queue: PT) -> py_trees.behaviour.Behaviour:
        return py_trees.behaviours.StatusQueue("c", list(queue), None)

    F, S, R = PT.FAILURE, PT.SUCCESS, PT.RUNNING
    assert run(Retry("r", child(F, F, S), num_failures=3)) == [R, R, S]
    short = Retry("r", child(F, F, S), num_failures=2)
    assert run(short) == [R, F] and short.feedback_message.startswith("failed 2 times")
    assert run(Repeat("p", child(S, S), num_success=2)) == [R, S]
    again = Repeat("p", child(S, F), num_success=2)
    assert run(again) == [R, F] and again.feedback_message.startswith("failed in round 2")
