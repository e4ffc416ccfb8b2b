"""Fault files and --fault strings: parsing, positioned errors, seeded triggers, injection."""

import numpy as np
import pytest

from adl_exec.errors import SpecErrors
from adl_exec.faults import FaultInjector, perturb_outputs
from adl_exec.faultspec import FAULT_TYPES, check_faults, load_faults, parse_fault_arg
from adl_exec.yamlpos import parse_yaml


class Events:
    def __init__(self):
        self.log = []

    def event(self, kind, **fields):
        self.log.append((kind, fields))


def plan(text):
    errors = SpecErrors()
    p = check_faults(parse_yaml(text, "f.yaml"), errors)
    return p, errors


def test_standard_file_covers_every_fault_type():
    p = load_faults("faults/standard.yaml")
    assert p.pick == "one"
    kinds = {f.name for f in p.faults} - {"none"}
    assert kinds == set(FAULT_TYPES) - {"user.resume"}     # resume: via user.pause resume_after
    assert any(f.param("resume_after") for f in p.faults if f.name == "user.pause")


def test_yaml_errors_are_positioned():
    _, errors = plan("faults:\n  - fault: perception.ofset\n  - fault: user.stop\n"
                     "    at: {call: 1}\n  - fault: skill.hang\n  - fault: execution.slip\n"
                     "    after: fast\n")
    text = str(errors)
    assert "f.yaml:2:12: error: found unknown fault type 'perception.ofset'" in text
    assert "did you mean 'perception.offset'?" in text
    assert "f.yaml:4:" in text and "user commands come at a sim time" in text
    assert "f.yaml:5:" in text and "without 'skill:'" in text
    assert "f.yaml:7:12:" in text and "a number for after" in text


def test_cli_syntax():
    f = parse_fault_arg("perception.offset@call=2 offset=0,0.05,0 times=2")
    assert f.trigger.call == 2 and f.times == 2 and f.param("offset") == [0, 0.05, 0]
    assert parse_fault_arg("user.stop@t=3.5").trigger.sim_time == 3.5
    assert parse_fault_arg("planning.failure@p=0.5").trigger.probability == 0.5
    with pytest.raises(SpecErrors) as exc:
        parse_fault_arg("execution.slp@call=1")
    assert "--fault:1:1:" in str(exc.value) and "execution.slip" in str(exc.value)
    with pytest.raises(SpecErrors) as exc:
        parse_fault_arg("execution.slip@call=1 aftr=2")
    assert "--fault:1:23:" in str(exc.value) and "did you mean 'after'?" in str(exc.value)


def test_triggers_call_probability_time_and_logging():
    faults = [parse_fault_arg("perception.nothing_found@call=2"),
              parse_fault_arg("planning.failure@p=0.5 times=100"),
              parse_fault_arg("user.stop@t=1.0")]
    ev = Events()
    inj = FaultInjector(faults, seed=4, events=ev)
    assert inj.on_call("detect_handle", {}, 0.0) is None
    assert inj.on_call("detect_handle", {}, 0.0).name == "perception.nothing_found"
    assert inj.on_call("detect_handle", {}, 0.0) is None          # times: 1
    hits = [inj.on_call("isMotionPossible", {}, 0.0) is not None for _ in range(200)]
    assert 60 < sum(hits) <= 100
    again = FaultInjector(faults, seed=4)
    again.on_call("detect_handle", {}, 0.0)
    again.on_call("detect_handle", {}, 0.0)
    assert hits == [again.on_call("isMotionPossible", {}, 0.0) is not None for _ in range(200)]
    assert inj.on_tick(0.5) == [] and inj.on_tick(1.0) == ["stop"] and inj.on_tick(2) == []
    assert [k for k, _ in ev.log].count("fault") == len(inj.fired)
    assert inj.counts()["user.stop"] == 1


def test_sim_faults_go_to_the_backend_and_kind_filters():
    class Backend:
        injected = []

        def inject(self, effect, params):
            self.injected.append((effect, params["kind"]))
            return "ok"

    class Traj:
        def __init__(self, kind):
            self.kind = kind

    b = Backend()
    inj = FaultInjector([parse_fault_arg("execution.slip@call=1")], backend=b)
    assert inj.on_call("execute", {"traj": Traj("free+approach")}, 0.0) is None
    assert b.injected == []
    inj.on_call("execute", {"traj": Traj("turn")}, 0.0)
    assert b.injected == [("slip", "turn")] and inj.fired[0]["applied"]


def test_output_perturbations():
    class Handle:
        def __init__(self):
            self.pivot = np.array([1.0, 0.0, 1.0])
            self.axis = np.array([-1.0, 0.0, 0.0])

    out = {"handle": Handle()}
    f = parse_fault_arg("perception.offset@call=1 offset=0,0.03,0")
    new, done = perturb_outputs(f, out, np.random.default_rng(0))
    assert np.allclose(new["handle"].pivot, [1.0, 0.03, 1.0])
    assert np.allclose(out["handle"].pivot, [1.0, 0.0, 1.0])       # the original is untouched
    new, _ = perturb_outputs(parse_fault_arg("perception.false_positive@call=1"), out,
                             np.random.default_rng(0))
    assert np.isclose(np.linalg.norm(new["handle"].pivot - out["handle"].pivot), 0.25)
