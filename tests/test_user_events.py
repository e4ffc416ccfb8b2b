"""User events (``done``), the simulated user, the evaluator's action hook, union param types and
the user skills (waitForUser, lookAt) -- on fake skills and a fake backend."""

import io
import json
import math
import time
from importlib.metadata import entry_points
from types import SimpleNamespace

import numpy as np
import pybullet as p
import pytest
from core_fakes import *  # noqa: F403  (pytest fixtures: backend, fixtures, registry, script)
from core_fakes import FakeBackend

from adl_exec.action import ActionBehaviour
from adl_exec.console import ConsoleReporter
from adl_exec.controls import Controls
from adl_exec.errors import SpecErrors
from adl_exec.grammar import Lit, Sym, parse_call
from adl_exec.interfaces import CameraView
from adl_exec.registry import SKILL_GROUP, SkillRegistry
from adl_exec.runner import run_task
from adl_exec.schema import arg_problem, load_domain, load_task
from adl_exec.serve import HELP, Executive
from adl_exec.skill import Param, Skill, SkillContext, SkillResult, Status, types_compatible
from adl_exec.skillcall import Runtime
from adl_exec.state import WorldState, ground
from skills.sim.camera import RGBDCamera
from skills.sim.devices import SimCamera, SimClock
from skills.user import LookAt, WaitForUser


class Recorder:
    def __init__(self) -> None:
        self.events: list[tuple[str, dict]] = []

    def event(self, kind: str, **fields) -> None:
        self.events.append((kind, fields))

    def kinds(self, kind: str) -> list[dict]:
        return [f for k, f in self.events if k == kind]


def wait_task(tmp_path, fixtures, timeout=10, then: str = "") -> object:
    """A task that waits for the user's 'done' (then, optionally, more YAML children)."""
    t = tmp_path / "feed_task.yaml"
    t.write_text(f"""task: feed
triggers: ["feed me"]
domain: {fixtures / 'domain.yaml'}
world: {fixtures / 'world.yaml'}
tree:
  sequence:
    name: wait for the bite
    children:
      - skill: waitForUser
        in: {{event: "'done'", timeout: {timeout}}}
        out: {{said: said}}
{then}""")
    return t


@pytest.fixture
def user_registry(script):
    from core_fakes import make_skills
    return SkillRegistry([*make_skills(script), WaitForUser, LookAt], discover=False)


@pytest.fixture
def quiet():
    return ConsoleReporter(io.StringIO())


def go(task, registry, backend, tmp_path, console, **kw):
    return run_task(task, registry=registry, backend_factory=lambda world, path, seed, gui: backend,
                    runs_root=tmp_path / "runs", console=console, **kw)


def events_of(summary) -> list[dict]:
    path = f"{summary['out_dir']}/events.jsonl"
    return [json.loads(line) for line in open(path).read().splitlines()]


def wait_calls(summary) -> list[dict]:
    return [e for e in events_of(summary) if e["kind"] == "skill_call"
            and e["skill"] == "waitForUser" and e["status"] != "running"]


class SaysAt(FakeBackend):
    """A backend with a simulated user who says ``words`` at sim time ``at``."""

    def __init__(self, at: float, words: list[str]) -> None:
        super().__init__()
        self.at, self.words, self.heard = at, list(words), 0

    def user_commands(self) -> list[str]:
        self.heard += 1
        if self.words and self.time >= self.at - 1e-9:
            out, self.words = self.words, []
            return out
        return []


# ---- 1-3: done through Controls, serve and a simulated user


def test_controls_accept_done_and_still_refuse_nonsense():
    c = Controls()
    assert "done" in Controls.COMMANDS and "stop" in Controls.COMMANDS
    c.send("done", source="me")
    assert [cmd[:2] for cmd in c.poll()] == [("done", "me")]
    assert not c.stop_requested()
    with pytest.raises(ValueError, match="unknown command 'finished'"):
        c.send("finished")


def test_simulated_done_reaches_the_waiting_skill(fixtures, user_registry, tmp_path, quiet):
    backend = SaysAt(1.0, ["done"])
    s = go(wait_task(tmp_path, fixtures), user_registry, backend, tmp_path, quiet)
    assert s["success"] and s["outcome"] == "success" and s["stop"] is None
    (call,) = wait_calls(s)
    assert call["outputs"] == {"said": True}
    assert call["reason"] == "the user said 'done' after 1.0 s"
    assert s["sim_s"] == pytest.approx(1.0, abs=0.05) and backend.heard >= 50
    (cmd,) = [e for e in events_of(s) if e["kind"] == "command"]
    assert cmd["command"] == "done" and cmd["source"] == "the user (simulated)"


def test_done_sent_before_the_wait_does_not_count(fixtures, user_registry, tmp_path, quiet):
    controls = Controls()
    controls.send("done", source="early bird")
    s = go(wait_task(tmp_path, fixtures, timeout=0.5), user_registry, FakeBackend(), tmp_path,
           quiet, controls=controls)
    assert s["success"]
    (call,) = wait_calls(s)
    assert call["outputs"] == {"said": False}
    assert call["reason"] == "no 'done' from the user in 0.5 s: assuming the bite is taken"


def test_done_never_stops_and_lands_in_the_inbox(fixtures, user_registry, tmp_path, quiet,
                                                 script):
    """A done while the arm moves is only noted: the door task goes on to success."""
    controls = Controls()
    script.ticks["execute"] = 20
    seen: list[list[dict]] = []

    class Spy(FakeBackend):
        def advance(self, seconds):
            super().advance(seconds)
            if abs(self.time - 0.1) < 1e-6:
                controls.send("done", source="the user (serve)")

    backend = Spy()
    real = user_registry.get("execute")

    class Execute(real):
        def tick(self):
            seen.append(list(self.ctx.user_events))
            return super().tick()

    user_registry.add(Execute)
    s = go(fixtures / "door_task.yaml", user_registry, backend, tmp_path, quiet,
           controls=controls)
    assert s["success"] and s["stop"] is None and backend.brakes == 0
    assert seen[0] == [] and seen[-1] == [{"event": "done", "t": pytest.approx(0.1),
                                           "source": "the user (serve)"}]


def test_simulated_user_may_say_stop(fixtures, user_registry, tmp_path, quiet):
    s = go(wait_task(tmp_path, fixtures), user_registry, SaysAt(0.5, ["stop"]), tmp_path, quiet)
    assert not s["success"] and s["stop"]["source"] == "the user (simulated)"
    assert s["stop"]["requested_at_s"] == pytest.approx(0.5)
    assert s["reason"] == "stopped by the user (simulated)"


def test_a_broken_simulated_user_is_logged_not_fatal(fixtures, user_registry, tmp_path, quiet):
    class Mumbles(FakeBackend):
        def user_commands(self):
            raise RuntimeError("microphone unplugged")

    s = go(wait_task(tmp_path, fixtures, timeout=0.2), user_registry, Mumbles(), tmp_path, quiet)
    assert s["success"]
    errors = [e for e in events_of(s) if e["kind"] == "error"]
    assert errors and errors[0]["where"] == "user_commands"


def test_serve_done(fixtures, user_registry, tmp_path):
    trees = tmp_path / "trees"
    trees.mkdir()
    wait_task(trees, fixtures, timeout=100)

    class Slow(FakeBackend):
        def advance(self, seconds):
            time.sleep(0.001)
            super().advance(seconds)

    exe = Executive(trees, registry=user_registry, runs_root=tmp_path / "runs",
                    backend_factory=lambda *a: Slow())
    assert "done" in HELP and "done" in exe.handle("help")["message"]
    assert exe.handle("done") == {"ok": False, "message": "nothing is running (done ignored)"}
    assert exe.handle("feed me")["ok"]
    deadline = time.time() + 30
    while time.time() < deadline and not exe.status().get("sim_time"):
        time.sleep(0.01)
    assert exe.handle("done") == {"ok": True, "message": "done sent to feed"}
    exe.wait(30)
    assert exe.last["outcome"] == "success" and exe.last["sim_s"] < 50
    (call,) = wait_calls(exe.last)
    assert call["outputs"] == {"said": True}


# ---- 4: the evaluator's per-action hook


@pytest.fixture
def rt(registry, fixtures):
    class Books(FakeBackend):
        def __init__(self):
            super().__init__()
            self.notes: list[tuple] = []

        def note_action(self, name, status, **info):
            self.notes.append((name, status, info))

    domain = load_domain(fixtures / "domain.yaml", registry)
    state = WorldState([ground(parse_call("Empty(gripper)")),
                        ground(parse_call("At(gripper, home)"))])
    books = Books()
    r = Runtime(registry, SkillContext(clock=books, events=Recorder()), domain, state,
                backend=books, evaluator=books)
    r.bindings.bind("home", np.zeros(7), "JointConfig")
    r.bindings.bind("handle", "H", "HandleEstimate")
    return r


def grasp(rt):
    args = tuple(Sym(s) for s in ("handle", "gripper", "home", "pose2", "traj1"))
    return ActionBehaviour("grasp(handle, ...)", rt, rt.domain.actions["grasp"], args)


def tick_until_done(node, backend, limit=50):
    for _ in range(limit):
        node.tick_once()
        if node.status.name != "RUNNING":
            break
        backend.advance(0.02)
    return node.status.name


def test_note_action_start_and_end(rt, script):
    script.ticks["execute"] = 2
    assert tick_until_done(grasp(rt), rt.backend) == "SUCCESS"
    assert rt.evaluator.notes == [("grasp", "start", {}),
                                    ("grasp", "success", {"sim_s": pytest.approx(0.04)})]
    rt.state.atoms.add(("Empty", ("gripper",)))
    rt.state.atoms.add(("At", ("gripper", "home")))
    script.fail["graspHeld"] = "nothing held"
    assert tick_until_done(grasp(rt), rt.backend) == "FAILURE"
    assert rt.evaluator.notes[-1][:2] == ("grasp", "failure")


def test_note_action_halted(rt, script):
    script.ticks["execute"] = 100
    node = grasp(rt)
    for _ in range(3):
        node.tick_once()
    node.stop(type(node.status).INVALID)
    assert [n[1] for n in rt.evaluator.notes] == ["start", "halted"]


def test_a_broken_note_action_never_breaks_the_tree(rt, script):
    def boom(name, status, **info):
        raise RuntimeError("evaluator bug")

    rt.evaluator.note_action = boom
    assert tick_until_done(grasp(rt), rt.backend) == "SUCCESS"
    errors = rt.ctx.events.kinds("error")
    assert len(errors) == 2 and errors[0]["where"] == "note_action"
    assert errors[0]["action"] == "grasp" and "evaluator bug" in errors[0]["error"]


def test_no_note_action_is_fine(registry, backend, fixtures):
    domain = load_domain(fixtures / "domain.yaml", registry)
    state = WorldState([ground(parse_call("Empty(gripper)")),
                        ground(parse_call("At(gripper, home)"))])
    r = Runtime(registry, SkillContext(clock=backend), domain, state, backend=backend,
                evaluator=backend)
    r.bindings.bind("home", np.zeros(7), "JointConfig")
    r.bindings.bind("handle", "H", "HandleEstimate")
    assert tick_until_done(grasp(r), backend) == "SUCCESS"


# ---- 5: union types


def test_types_compatible_with_unions():
    assert types_compatible("Pose", "Pose|JointConfig")
    assert types_compatible("JointConfig", "Pose|JointConfig")
    assert not types_compatible("Trajectory", "Pose|JointConfig")
    assert types_compatible("Trajectory", "Pose|Any") and types_compatible("Any", "Pose|Grasp")
    assert types_compatible("Pose|Grasp", "Grasp|Pose|HeldObject")
    assert not types_compatible("Pose|Grasp", "Pose")      # it might be a Grasp
    assert types_compatible("Pose", "Pose") and types_compatible("Pose", "Any")


def test_arg_problem_messages_for_unions():
    goal = Param("goal", "Pose|JointConfig")
    assert arg_problem(Sym("q"), goal, {"q": "JointConfig"}) is None
    assert arg_problem(Sym("t"), goal, {"t": "Trajectory"}) == (
        "symbol 't' of type Trajectory", "Pose or JointConfig for input 'goal'")
    assert arg_problem(Sym("u"), goal, {})[1].startswith(
        "a Pose or JointConfig value for input 'goal'")
    three = Param("x", "float|str|Pose")
    assert arg_problem(Lit(3), three, {}) is None and arg_problem(Lit("a"), three, {}) is None
    found, expected = arg_problem(Lit(True), three, {})
    assert found.endswith("(bool)") and expected == "float, str or Pose for input 'x'"


def test_registry_accepts_known_unions_only(script):
    class Either(Skill):
        name = "either"
        params = (Param("goal", "Pose|JointConfig"), Param("held", "HeldObject"),
                  Param("mouth", "MouthEstimate|FoodCheck"))

        def start(self, inputs):
            return SkillResult.success()

    class Typo(Skill):
        name = "typo"
        params = (Param("goal", "Pose|JointConfg"),)

    reg = SkillRegistry([Either], discover=False)
    assert "either" in reg
    with pytest.raises(ValueError, match="unknown type 'Pose|JointConfg'"):
        reg.add(Typo)


def test_union_input_validates_in_a_tree(tmp_path, fixtures, script):
    class Reach(Skill):
        name = "reach"
        params = (Param("goal", "Pose|Trajectory"),)

        def start(self, inputs):
            return SkillResult.success()

    from core_fakes import make_skills
    reg = SkillRegistry([*make_skills(script), Reach], discover=False)
    t = tmp_path / "t.yaml"
    body = """task: t
domain: {d}
world: {w}
tree:
  sequence:
    - skill: isMotionPossible
      in: {{start: home, goal: home}}
    - skill: reach
      in: {{goal: {goal}}}
"""
    t.write_text(body.format(d=fixtures / "domain.yaml", w=fixtures / "world.yaml", goal="traj"))
    load_task(t, reg)
    t.write_text(body.format(d=fixtures / "domain.yaml", w=fixtures / "world.yaml", goal="home"))
    with pytest.raises(SpecErrors) as info:
        load_task(t, reg)
    assert "found symbol 'home' of type JointConfig, expected Pose or Trajectory for input " \
           "'goal' of reach" in str(info.value)


# ---- 6: the user skills


def ctx_with(backend=None, camera=None) -> SkillContext:
    """A skill context on a fake clock (the FakeBackend), with a camera when given."""
    return SkillContext(clock=backend if backend is not None else FakeBackend(), camera=camera)


def drive(skill, inputs, backend, limit=10_000, dt=0.02, each=None):
    r = skill.start(inputs)
    n = 0
    while r.status == Status.RUNNING and n < limit:
        backend.advance(dt)
        n += 1
        if each:
            each(n)
        r = skill.tick()
    return r


def test_wait_for_user_hears_done_and_ignores_other_events():
    ctx = ctx_with()
    b = ctx.clock
    ctx.user_events.append({"event": "done", "t": 0.0, "source": "before"})
    w = WaitForUser(ctx)

    def say(n):
        if n == 10:
            ctx.user_events.append({"event": "more", "t": b.time, "source": "u"})
        if n == 50:
            ctx.user_events.append({"event": "done", "t": b.time, "source": "u"})

    r = drive(w, {"event": "done", "timeout": 10.0}, b, each=say)
    assert r.status == Status.SUCCESS and r.outputs == {"said": True}
    assert r.reason == "the user said 'done' after 1.0 s"
    assert len(ctx.user_events) == 3     # read, never consumed


def test_wait_for_user_times_out_with_said_false():
    ctx = ctx_with()
    r = drive(WaitForUser(ctx), {"event": "done", "timeout": 10}, ctx.clock)
    assert r.status == Status.SUCCESS and r.outputs == {"said": False}
    assert r.reason == "no 'done' from the user in 10 s: assuming the bite is taken"
    assert ctx.clock.time == pytest.approx(10.0, abs=0.021)
    r = WaitForUser(ctx).start({"event": "done", "timeout": 0})
    assert r.status == Status.SUCCESS and r.outputs == {"said": False}


@pytest.mark.parametrize("timeout", [-1.0, math.nan])
def test_wait_for_user_bad_timeout(timeout):
    r = WaitForUser(ctx_with()).start({"event": "done", "timeout": timeout})
    assert r.status == Status.FAILURE and "timeout must be a number of seconds >= 0" in r.reason


def test_wait_for_user_pause_does_not_use_up_the_time():
    ctx = ctx_with()
    b = ctx.clock
    w = WaitForUser(ctx)
    assert w.start({"event": "done", "timeout": 1.0}).status == Status.RUNNING
    b.advance(0.5)
    w.pause()
    b.advance(5.0)
    w.resume()
    assert w.tick().status == Status.RUNNING
    b.advance(0.5)
    assert w.tick().outputs == {"said": False}
    w.halt()
    assert b.brakes == 0


class CameraStub:
    """A camera head that records where it was pointed (the RGBDCamera protocol's views)."""

    name = "stub"

    def __init__(self, cfg: dict) -> None:
        self.poses: list[tuple] = []
        own = {"position": cfg["position"], "look_at": cfg["look_at"]}
        self._views = {k: CameraView(tuple(v.get("position", ())), tuple(v.get("look_at", ())))
                       for k, v in {"default": own, **cfg["views"]}.items()}

    def views(self):
        return dict(self._views)

    def point_at(self, view) -> None:
        if list(view.position) == list(view.look_at):
            raise ValueError("camera looks at its own position")
        self.poses.append((list(view.position), list(view.look_at)))


CAMERA = {"position": [-0.35, 0.0, 1.55], "look_at": [0.75, 0.0, 0.95],
          "views": {"plate": {"position": [0.0, 0.0, 1.5], "look_at": [0.5, 0.2, 0.8]},
                    "user": {"position": [0.0, 0.0, 1.5], "look_at": [0.0, 0.9, 1.2]},
                    "broken": {"position": [0.0, 0.0]},
                    "blind": {"position": [1, 1, 1], "look_at": [1, 1, 1]}}}


def test_look_at_named_and_default_views():
    b = FakeBackend()
    b.camera = CameraStub(CAMERA)
    skill = LookAt(ctx_with(b, camera=b.camera))
    t0 = b.time
    r = skill.start({"view": "plate"})
    assert r.status == Status.SUCCESS and "plate" in r.reason
    assert skill.start({"view": "default"}).status == Status.SUCCESS
    assert b.camera.poses == [([0.0, 0.0, 1.5], [0.5, 0.2, 0.8]),
                              ([-0.35, 0.0, 1.55], [0.75, 0.0, 0.95])]
    assert b.time == t0       # instantaneous pan-tilt


def test_look_at_failures_name_the_problem():
    b = FakeBackend()
    b.camera = CameraStub(CAMERA)
    skill = LookAt(ctx_with(b, camera=b.camera))
    r = skill.start({"view": "spoon"})
    assert r.status == Status.FAILURE
    assert r.reason == "no camera view 'spoon' (known: blind, broken, default, plate, user)"
    assert "needs a position and a look_at" in skill.start({"view": "broken"}).reason
    assert "cannot point the camera" in skill.start({"view": "blind"}).reason
    assert b.camera.poses == []
    r = LookAt(ctx_with(FakeBackend())).start({"view": "user"})
    assert r.status == Status.FAILURE and "no camera" in r.reason


def test_look_at_moves_the_real_camera():
    client = p.connect(p.DIRECT)
    try:
        b = FakeBackend()
        b.camera = RGBDCamera(client, {"width": 32, "height": 24, **CAMERA},
                              np.random.default_rng(0))
        robot_clock = SimpleNamespace(t=0.0, dt=1 / 240)
        views = {"user": CAMERA["views"]["user"]}
        head = SimCamera(b.camera, SimClock(robot_clock), views)  # type: ignore[arg-type]
        assert LookAt(ctx_with(b, camera=head)).start({"view": "user"}).status == \
            Status.SUCCESS
        assert b.camera.position.tolist() == [0.0, 0.0, 1.5]
        assert b.camera.look_at.tolist() == [0.0, 0.9, 1.2]
        # the camera looks along +y now: its optical axis (z) is the view direction
        z = b.camera.T_world_cam[:3, 2]
        assert z @ np.array([0.0, 0.9, -0.3]) / np.linalg.norm([0.0, 0.9, -0.3]) == \
            pytest.approx(1.0)
    finally:
        p.disconnect(client)


def test_user_skills_are_registered_plugins():
    """Their entry points load the classes and pass the registry's checks (without importing
    every other plug-in, which takes long)."""
    eps = {ep.name: ep for ep in entry_points(group=SKILL_GROUP)}
    for name, cls in (("waitForUser", WaitForUser), ("lookAt", LookAt)):
        assert eps[name].load() is cls
        assert SkillRegistry([cls], discover=False).get(name) is cls
