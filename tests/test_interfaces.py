"""The skills' seams: perception without a simulator, motion against a fake arm, and no
attribute path from a skill's context to the simulator's truth."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import types
from dataclasses import dataclass, field

import numpy as np
import pytest
from sim_helpers import ROOT, make_backend

from adl_exec.geometry import Pose
from adl_exec.interfaces import Arm, Clock, ContactHit, ReflexSettings
from adl_exec.skill import SkillContext, Status
from skills.execution import Execute
from skills.motion.kinematics import PandaKinematics
from skills.motion.service import motion_service
from skills.motion.skills import IsMotionPossible
from skills.perception.handle import detect_handle

HOME = np.array([0.0, -1.0, 0.0, -2.7, 0.0, 1.75, 0.785])
AHEAD = np.array([0.0, -0.4, 0.0, -2.2, 0.0, 1.8, 0.785])

# ------------------------------------------------------------- (a) perception, no pybullet
SCRIPT = """
import json, sys
sys.modules["pybullet"] = None          # any import of pybullet now fails
sys.modules["pybullet_data"] = None
import numpy as np
from types import SimpleNamespace
from adl_exec.skill import SkillContext
from skills.perception.frame import RGBDFrame
from skills.perception.handle import DetectHandle

data = np.load(sys.argv[1])
frame = RGBDFrame(data["rgb"], data["depth"], data["K"], data["T_world_cam"], 2.5)


class FakeCamera:
    name = "recorded"

    def capture(self):
        return frame


model = SimpleNamespace(T_world_base=data["T_world_base"])
res = DetectHandle(SkillContext(camera=FakeCamera(), model=model)).start({})
print(json.dumps({"status": res.status.value, "reason": res.reason,
                  "pivot": None if not res.outputs else res.outputs["handle"].pivot.tolist(),
                  "sim_modules": sorted(m for m, mod in sys.modules.items() if mod is not None
                                        and m.startswith(("pybullet", "skills.sim."))
                                        and m != "skills.sim.quiet")}))
"""


def test_perception_runs_without_pybullet_on_frames_from_a_fake_camera(tmp_path):
    backend, ctx = make_backend(seed=2)
    try:
        assert ctx.camera is not None and ctx.model is not None
        frame = ctx.camera.capture()
        here = detect_handle(frame, ctx.model.T_world_base[:3, 3])
        assert not isinstance(here, str), here
        np.savez(tmp_path / "frame.npz", rgb=frame.rgb, depth=frame.depth, K=frame.K,
                 T_world_cam=frame.T_world_cam, T_world_base=ctx.model.T_world_base)
    finally:
        backend.close()
    (tmp_path / "run.py").write_text(textwrap.dedent(SCRIPT))
    out = subprocess.run([sys.executable, str(tmp_path / "run.py"), str(tmp_path / "frame.npz")],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["status"] == "success", got["reason"]
    assert got["sim_modules"] == [], got     # (skills.sim.quiet only silences C output)
    assert np.linalg.norm(np.array(got["pivot"]) - here[0].pivot) < 1e-6


# ----------------------------------------------------------------- (b) a fake arm
@dataclass
class FakeClock:
    time: float = 0.0
    dt: float = 1 / 240


@dataclass
class FakeTracking:
    done: bool = False
    hit: ContactHit | None = None
    retracted: bool = False
    touched: ContactHit | None = None


@dataclass
class FakeArm:
    """An arm that follows what it is told, with a lag (rad) and an optional hit, and counts
    brakes: enough to run the execute skill without any simulator."""

    clock: FakeClock
    model: PandaKinematics
    q: np.ndarray
    lag: float = 0.0
    hit_at: float | None = None
    brakes: int = 0
    allowed: frozenset[str] = frozenset()
    tracks: list = field(default_factory=list)

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        if self.tracks and self.brakes == 0:
            traj, t0, tracking = self.tracks[-1]
            q, qd = traj.sample(self.clock.time - t0)
            tracking.done = self.clock.time - t0 >= traj.duration
            if self.hit_at is not None and self.clock.time - t0 >= self.hit_at:
                tracking.hit = ContactHit(7, 12.0, 900.0, self.model.fk(q)[:3, 3],
                                          np.array([-1.0, 0, 0]), self.clock.time)
                tracking.retracted, self.q = True, q
                return self.q.copy(), np.zeros(7)
            self.q = q + self.lag
            return self.q.copy(), qd
        return self.q.copy(), np.zeros(7)

    def tcp_pose(self) -> np.ndarray:
        return self.model.fk(self.joint_state()[0])

    def track(self, traj, t0: float, reflex: ReflexSettings | None = None) -> FakeTracking:
        tracking = FakeTracking()
        self.tracks.append((traj, t0, tracking))
        self.allowed = frozenset(traj.allowed)
        return tracking

    def brake(self) -> None:
        self.brakes += 1

    def allow_contacts(self, names: frozenset[str]) -> None:
        self.allowed = frozenset(names)

    def end_motion(self) -> None:
        self.allowed = frozenset()

    def external_contacts(self, gripper_allowed: bool) -> list[tuple[int, float]]:
        return []


def fake_robot_context(**arm_options) -> tuple[SkillContext, FakeArm, FakeClock]:
    base = Pose(np.array([0.0, 0.0, 0.6]), np.array([0, 0, 0, 1.0]))
    model = PandaKinematics(base)
    clock = FakeClock()
    arm = FakeArm(clock, model, HOME.copy(), **arm_options)
    assert isinstance(arm, Arm) and isinstance(clock, Clock)
    return SkillContext(clock=clock, arm=arm, model=model, seed=5), arm, clock


def plan_and_execute(ctx: SkillContext, clock: FakeClock) -> tuple:
    plan = IsMotionPossible(ctx).start({"start": HOME, "goal": AHEAD})
    assert plan.status is Status.SUCCESS, plan.reason
    skill = Execute(ctx)
    res = skill.start({"traj": plan.outputs["traj"]})
    while res.status is Status.RUNNING and clock.time < 30.0:
        clock.time += 0.02
        res = skill.tick()
    return res, plan.outputs["traj"]


def test_a_motion_skill_drives_a_fake_arm_through_the_context():
    ctx, arm, clock = fake_robot_context()
    try:
        res, traj = plan_and_execute(ctx, clock)
        assert res.status is Status.SUCCESS, res.reason
        assert np.max(np.abs(arm.q - AHEAD)) < 1e-6 and arm.brakes == 0
        assert len(arm.tracks) == 1 and clock.time >= traj.duration
    finally:
        ctx.motion.close()


def test_the_fake_arm_lagging_behind_makes_execute_brake_with_the_reason():
    ctx, arm, clock = fake_robot_context(lag=0.15)
    try:
        res, _ = plan_and_execute(ctx, clock)
        assert res.status is Status.FAILURE and "tracking error 0.150 rad" in res.reason
        assert arm.brakes == 1
    finally:
        ctx.motion.close()


def test_a_reflex_hit_on_the_fake_arm_is_marked_in_the_planning_scene():
    ctx, arm, clock = fake_robot_context(hit_at=0.5)
    try:
        res, _ = plan_and_execute(ctx, clock)
        assert res.status is Status.FAILURE
        assert "unexpected contact on link 7 (12.0 N)" in res.reason
        assert res.info["contact"]["mark"] in motion_service(ctx).scene.obstacles
    finally:
        ctx.motion.close()


# ------------------------------------------------------------- (c) no path to the truth
FORBIDDEN_MODULES = ("skills.sim.backend", "skills.sim.kinds", "skills.sim.safety",
                     "skills.sim.faults", "skills.sim.door", "skills.sim.feeding",
                     "adl_exec.faults", "adl_exec.runner")
LEAVES = (int, float, complex, str, bytes, bool, type(None), np.ndarray, np.generic, range)


def reachable(root: object) -> list[object]:
    """Every object reachable from ``root`` by attributes, items, bound methods and closures."""
    seen: set[int] = set()
    out: list[object] = []
    stack = [root]
    while stack:
        obj = stack.pop()
        if id(obj) in seen or isinstance(obj, LEAVES) or isinstance(obj, (type, types.ModuleType)):
            continue
        seen.add(id(obj))
        out.append(obj)
        if isinstance(obj, dict):
            stack += list(obj.keys()) + list(obj.values())
        elif isinstance(obj, (list, tuple, set, frozenset)):
            stack += list(obj)
        if isinstance(obj, types.MethodType):
            stack.append(obj.__self__)
        if isinstance(obj, types.FunctionType):
            stack += [c.cell_contents for c in obj.__closure__ or ()]
            stack += list(obj.__defaults__ or ())
        stack += list(getattr(obj, "__dict__", {}).values())
        for slot in getattr(type(obj), "__slots__", ()):
            if isinstance(slot, str) and hasattr(obj, slot):
                stack.append(getattr(obj, slot))
    return out


def truth_in(objects: list[object], backend: object) -> list[str]:
    return [f"{type(o).__module__}.{type(o).__qualname__}" for o in objects
            if o is backend or type(o).__module__.startswith(FORBIDDEN_MODULES)]


@pytest.fixture(scope="module")
def door_run():
    """The door world as the runner builds it, after perception and a plan have run."""
    from skills.perception.handle import DetectHandle
    from skills.scene_update import UpdatePlanningScene

    backend, ctx = make_backend(seed=1)
    found = DetectHandle(ctx).start({})
    assert found.status is Status.SUCCESS, found.reason
    assert UpdatePlanningScene(ctx).start(found.outputs).status is Status.SUCCESS
    yield backend, ctx
    ctx.motion.close()
    backend.close()


def test_no_attribute_path_from_a_skill_context_reaches_the_simulators_truth(door_run):
    backend, ctx = door_run
    objects = reachable(ctx)
    assert ctx.motion in objects and ctx.world_model.get("perceived_door") in objects
    assert truth_in(objects, backend) == []


def test_the_walk_would_find_the_truth_if_it_were_there(door_run):
    backend, ctx = door_run
    leak = SkillContext(clock=ctx.clock, events=types.SimpleNamespace(clock=backend.time,
                                                                      owner=backend))
    assert "skills.sim.backend.PybulletBackend" in truth_in(reachable(leak), backend)
    door = types.SimpleNamespace(cb=lambda: backend.entities)   # through a closure, too
    assert truth_in(reachable(door), backend)


# ------------------------------------------------------- sensors used in verify are pure
def test_a_sensor_that_writes_the_world_model_is_refused_at_validation(tmp_path):
    from adl_exec.errors import SpecErrors
    from adl_exec.registry import SkillRegistry
    from adl_exec.schema import load_domain
    from adl_exec.skill import Param, Skill, SkillResult
    from adl_exec.worldmodel import Entry

    class Looks(Skill):
        name = "looksHeld"
        params = (Param("obj", "Symbol", "in"),)

        def start(self, inputs):
            return SkillResult.success()

    class LooksAndFixes(Looks):
        name = "looksAndFixesHeld"
        writes = (Entry("held", "Pose", "the held object's pose, corrected"),)

    registry = SkillRegistry([Looks, LooksAndFixes], discover=False)
    domain = tmp_path / "domain.yaml"
    domain.write_text("domain: d\npredicates:\n  In: {params: [obj], sensor: looksHeld}\n"
                      "actions: {}\n")
    assert load_domain(domain, registry).predicates["In"].sensor == "looksHeld"
    domain.write_text("domain: d\npredicates:\n  In: {params: [obj], sensor: looksAndFixesHeld}"
                      "\nactions: {}\n")
    with pytest.raises(SpecErrors) as err:
        load_domain(domain, registry)
    assert ":3:" in str(err.value) and "writes world-model entries held" in str(err.value)
