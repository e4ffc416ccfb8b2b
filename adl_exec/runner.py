"""Run one task: load and validate, build backend + tree, tick until done, write the summary.

The loop ticks the tree, then advances the simulation by one tick period, so skills see sim
time move only between ticks.  Between ticks it takes commands (stop, pause, resume, and user
events such as done: from ``Controls``, ``user.*`` faults or a user the backend simulates) and
fires time-triggered faults.  A stop -- from the user, the skill watchdog, Ctrl-C -- halts the
tree, brakes, steps the sim until the arm is at a standstill (the stop latency, in sim time),
then finishes any pending cleanup scope.  Whatever happens, the backend is closed and
``summary.json`` is written with the run's outcome class.
"""

from __future__ import annotations

import json
import os
import time
import traceback
from collections.abc import Callable
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Status as PT

from adl_exec.builder import build
from adl_exec.console import ConsoleReporter
from adl_exec.controls import CONTROL_COMMANDS, Controls
from adl_exec.decorators import failure_reason
from adl_exec.errors import SpecError, SpecErrors
from adl_exec.events import EventLog
from adl_exec.faults import FaultInjector
from adl_exec.faultspec import Fault
from adl_exec.outcome import classify
from adl_exec.reach import infeasible_from_here, infeasible_reason
from adl_exec.registry import SkillRegistry, load_backend_factory
from adl_exec.rundevices import (
    come_to_rest,
    evaluator_of,
    settle,
    skill_clock_reader,
    skill_context,
)
from adl_exec.runwatch import StatusWatcher
from adl_exec.schema import load_task
from adl_exec.skill import SkillContext
from adl_exec.skillcall import Runtime
from adl_exec.state import WorldState, describe, ground, jsonable
from adl_exec.treegraph import tree_nodes
from adl_exec.watchdog import DeadlineRunner, SkillHung, StallMonitor, StopRequested

CLEANUP_LIMIT_S = 10.0     # s of sim time for a pending cleanup after a halt
SIMULATED_USER = "the user (simulated)"


def unique_dir(base: Path, stem: str) -> Path:
    """A new directory ``base/stem`` (or ``stem-2``, ``stem-3``...), never an existing one."""
    base.mkdir(parents=True, exist_ok=True)
    for i in range(1, 10000):
        p = base / (stem if i == 1 else f"{stem}-{i}")
        try:
            p.mkdir()
            return p
        except FileExistsError:
            continue
    raise RuntimeError(f"cannot create a fresh run directory under {base}")


def _safe(fn: Callable[[], Any], events: EventLog, where: str, default: Any = None) -> Any:
    try:
        return fn()
    except Exception as exc:
        events.event("error", where=where, error=repr(exc), traceback=traceback.format_exc())
        return default


def simulated_user_commands(backend: Any, events: EventLog) -> list[str]:
    """What a simulated person said since the last tick (``backend.user_commands()``, when the
    backend models one); a broken hook is logged and heard as silence."""
    said = getattr(backend, "user_commands", None)
    if not callable(said):
        return []
    return [str(c) for c in _safe(said, events, "user_commands", []) or []]


def _tip(root: py_trees.behaviour.Behaviour) -> str:
    tip = root.tip()
    return tip.name if tip is not None else ""


class _Run:
    """The mutable state of one run's loop (kept together so the steps stay small)."""

    def __init__(self, root: py_trees.behaviour.Behaviour, tree: py_trees.trees.BehaviourTree,
                 rt: Runtime, backend: Any, events: EventLog, watcher: StatusWatcher,
                 controls: Controls, injector: FaultInjector, tick_period: float) -> None:
        self.root, self.tree, self.rt, self.backend = root, tree, rt, backend
        self.events, self.watcher, self.controls = events, watcher, controls
        self.injector, self.tick_period = injector, tick_period
        self.paused = False
        self.stop: dict[str, Any] | None = None

    def publish(self) -> None:
        self.controls.publish(running=True, node=_tip(self.root), paused=self.paused,
                              sim_time=round(self.rt.sim_time(), 3),
                              state=self.rt.state.describe())

    def command(self, cmd: str, source: str) -> str:
        """Apply pause/resume now; returns a stop reason for ``stop``, else "".

        Anything else (``done``...) is a user event, not a control: it goes to the skills'
        inbox and never stops the task.
        """
        self.events.event("command", command=cmd, source=source)
        if cmd not in CONTROL_COMMANDS:
            self.rt.ctx.user_events.append({"event": cmd, "t": round(self.rt.sim_time(), 4),
                                            "source": source})
            return ""
        if cmd == "stop":
            return f"stopped by {source}"
        if cmd == "pause" and not self.paused:
            self.paused = True
            for call in list(self.rt.active):
                call.pause()
            self.rt.brake()
        elif cmd == "resume" and self.paused:
            self.paused = False
            for call in list(self.rt.active):
                call.resume()
        return ""

    def safe_stop(self, reason: str, source: str) -> None:
        """Halt everything, brake, wait for a standstill, record the latency, clean up."""
        t_cmd = self.rt.sim_time()
        self.controls.acknowledge_stop()
        note = getattr(self.backend, "note_stop", None)
        if callable(note):
            note(t_cmd)
        self.events.event("stop", source=source, reason=reason)
        self.rt.brake()                  # first the arm, at once: the tree can wait
        latency = settle(self.backend)
        self.stop = {"source": source, "reason": reason, "requested_at_s": round(t_cmd, 4),
                     "latency_s": latency}
        self.events.event("standstill", **self.stop)
        self.controls.report_stopped(self.stop)
        try:
            self.root.stop(PT.INVALID)   # halts wait for a skill the stop interrupted
        except (SkillHung, StopRequested) as hung:
            self.events.event("watchdog", reason=str(hung) or "halt interrupted")
        self.rt.brake()
        self.watcher.after_tick()

    def finish_cleanups(self) -> None:
        """Run the cleanup of every scope a halt interrupted (bounded in sim time)."""
        for scope in list(self.rt.pending_cleanups):
            self.events.event("cleanup", scope=scope.name)
            t0 = self.rt.sim_time()
            try:
                for status in scope.run_pending():
                    self.watcher.after_tick()
                    if status != PT.RUNNING:
                        break
                    if self.rt.sim_time() - t0 > CLEANUP_LIMIT_S:
                        scope.final.stop(PT.INVALID)
                        self.events.event("error", where="cleanup", error="cleanup timed out")
                        break
                    self.backend.advance(self.tick_period)
            except (SkillHung, StopRequested) as hung:
                self.events.event("watchdog", reason=f"in cleanup: {hung}")
                self.rt.brake()
            if scope in self.rt.pending_cleanups:
                self.rt.pending_cleanups.remove(scope)


def _with_last_failed_action(reason: str, actions: list[dict[str, Any]]) -> str:
    """An abort's reason also names the last action that failed and why (the abort says
    which phase gave up, the action what went wrong)."""
    if "aborted:" not in reason:
        return reason
    failed = [a for a in actions if a.get("status") == "failure" and a.get("reason")]
    if not failed:
        return reason
    return f"{reason}; last failed action: {failed[-1]['name']}: {failed[-1]['reason']}"


def apply_tune(world: dict[str, Any], tune: dict[str, dict[str, Any]],
               registry: SkillRegistry) -> None:
    """Merge ``tune`` over ``world['skill_params']``; SpecErrors (source ``--tune``) when an
    entry names no skill's tuning or does not fit it."""
    from adl_exec.schema.tuning import tuning_classes
    from adl_exec.skillparams import SkillParamError, check_params_table
    table = {str(k): dict(v) for k, v in (world.get("skill_params") or {}).items()}
    for skill, fields in tune.items():
        table[skill] = {**table.get(skill, {}), **fields}
        try:
            check_params_table({skill: table[skill]}, tuning_classes(registry))
        except SkillParamError as exc:
            raise SpecErrors([SpecError("--tune", 0, 0, str(exc),
                                        "SKILL.FIELD=VALUE for a skill's tuning parameter")]
                             ) from None
    world["skill_params"] = table


def world_limits(world: dict[str, Any], sim_limit: float | None,
                 wall_limit: float | None) -> tuple[float, float]:
    """The run's sim- and wall-time limits (s): the caller's, else the world's ``limits:``."""
    from adl_exec.worlds.sections import Limits
    limits = Limits.model_validate(world.get("limits") or {})
    return (limits.sim_s if sim_limit is None else sim_limit,
            limits.wall_s if wall_limit is None else wall_limit)


def run_task(tree_path: str | Path, world_path: str | Path | None = None, seed: int = 0,
             out_dir: str | Path | None = None, gui: bool = False,
             console: ConsoleReporter | None = None, registry: SkillRegistry | None = None,
             backend_factory: Callable[..., Any] | None = None, tick_period: float = 0.02,
             sim_limit: float | None = None, wall_limit: float | None = None,
             runs_root: str | Path = "runs", faults: list[Fault] | None = None,
             controls: Controls | None = None, skill_deadline_s: float = 60.0,
             tick_deadline_s: float = 10.0, stall_s: float = 120.0,
             hard_exit_on_stall: bool = False,
             params: dict[str, str] | None = None, monitor: Any = None,
             tune: dict[str, dict[str, Any]] | None = None) -> dict[str, Any]:
    """Run the task in ``tree_path``; returns the summary (also written to summary.json).

    ``faults`` are injected at their points; ``controls`` carries stop/pause/resume commands
    from another thread.  Skill calls answer within ``skill_deadline_s`` (start) and
    ``tick_deadline_s`` (tick) wall seconds or the run safe-stops; a loop silent for
    ``stall_s`` wall seconds is a hang (with ``hard_exit_on_stall`` the process then exits
    after writing the summary, as a command-line run must not hang forever).

    ``sim_limit`` / ``wall_limit`` (s) default to the world's ``limits:`` section.  ``tune``
    (skill -> field -> value, the command line's ``--tune``) goes over the world's
    ``skill_params`` for this run, checked like them.

    Raises SpecErrors when the files do not validate, LookupError for an unknown backend.
    """
    console = console or ConsoleReporter()
    registry = registry or SkillRegistry()
    controls = controls or Controls()
    spec = load_task(tree_path, registry, world_path, overrides=params)
    assert spec.world is not None and spec.world_path is not None
    if tune:
        apply_tune(spec.world.data, tune, registry)
    factory = backend_factory or load_backend_factory(spec.world.backend)
    sim_limit, wall_limit = world_limits(spec.world.data, sim_limit, wall_limit)
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    stem = f"{spec.task}-{stamp}-seed{seed}"
    out = Path(out_dir) if out_dir else unique_dir(Path(runs_root), stem)
    out.mkdir(parents=True, exist_ok=True)
    events = EventLog(out / "events.jsonl")
    if monitor is not None:      # adl_exec/monitor: follows events.jsonl, samples measures
        monitor.attach(out, events)
    summary: dict[str, Any] = {"task": spec.task, "seed": seed, "success": False,
                               "outcome": "failure", "reason": "", "actions": [], "measures": {},
                               "sim_s": 0.0, "wall_s": 0.0, "world": str(spec.world_path),
                               "tree": str(tree_path), "out_dir": str(out), "interrupted": False,
                               "faults": {"configured": [f.to_log() for f in faults or []],
                                          "fired": [], "counts": {}},
                               "stop": None, "safety": None}
    wall0 = time.perf_counter()
    backend = None
    ctx: SkillContext | None = None
    injector = FaultInjector(list(faults or []), seed, events)
    deadlines = DeadlineRunner(skill_deadline_s, tick_deadline_s, controls.stop_requested)
    crashed = hung = False

    def write_summary() -> None:
        summary["wall_s"] = round(time.perf_counter() - wall0, 4)
        (out / "summary.json").write_text(json.dumps(summary, indent=2, default=describe) + "\n")

    def on_stall(idle: float) -> None:
        nonlocal hung
        hung = True
        why = f"watchdog: the tick loop stalled for {idle:.0f} s (wall)"
        events.event("watchdog", reason=why)
        if hard_exit_on_stall:       # nobody else can end this run: do it from here
            summary.update(outcome="hang", reason=why, success=False)
            write_summary()
            events.event("run_end", outcome="hang", wall_s=summary["wall_s"])
            events.close()
            os._exit(4)

    stall = StallMonitor(stall_s, on_stall)
    try:
        events.event("run_start", task=spec.task, seed=seed, tree=str(tree_path),
                     world=str(spec.world_path), gui=gui, faults=summary["faults"]["configured"])
        try:
            backend = deadlines.call(lambda: factory(spec.world.data, spec.world_path, seed, gui),
                                     "backend", "build", deadline=max(120.0, skill_deadline_s))
        except (Exception, SkillHung) as exc:
            crashed = True
            summary["reason"] = f"backend failed to start: {type(exc).__name__}: {exc}"
            events.event("error", where="build_backend", error=repr(exc),
                         traceback=traceback.format_exc())
            summary["outcome"] = "crash"
            return summary
        injector.backend = backend
        ctx = skill_context(backend, spec.world.data, seed, events)
        # the log reads the skills' clock: the event sink handed to skills holds no backend
        events.sim_clock = skill_clock_reader(ctx.clock if ctx.clock is not None else backend)
        rt = Runtime(registry, ctx, spec.domain, WorldState(ground(c) for c in spec.init),
                     deadlines=deadlines, backend=backend, evaluator=evaluator_of(backend),
                     faults=injector)
        for name, q in spec.world.named_configs.items():
            rt.bindings.bind(name, np.asarray(q, dtype=float), "JointConfig")
        root = build(spec.root, rt)
        events.event("tree", nodes=tree_nodes(root))
        tree = py_trees.trees.BehaviourTree(root)
        sim0 = rt.sim_time()
        if hasattr(backend, "snapshot"):
            _safe(lambda: deadlines.call(lambda: backend.snapshot(out / "snapshot_start.png"),
                                         "snapshot", "start"), events, "snapshot")

        def clock() -> tuple[float, float]:
            return rt.sim_time() - sim0, time.perf_counter() - wall0

        watcher = StatusWatcher(root, events, console, clock)
        tree.visitors.append(watcher)
        run = _Run(root, tree, rt, backend, events, watcher, controls, injector, tick_period)
        reason = ""
        stall.start()
        try:
            while True:
                stall.beat()
                now = rt.sim_time()
                stop_why, source = "", ""
                cmds = [(c, "a user.stop fault" if c == "stop" else "a fault")
                        for c in injector.on_tick(now)]
                cmds += [(c, src) for c, src, _ in controls.poll()]
                cmds += [(c, SIMULATED_USER) for c in simulated_user_commands(backend, events)]
                for cmd, src in cmds:
                    stop_why = run.command(cmd, src) or stop_why
                    source = src if stop_why and not source else source
                if stop_why:
                    reason = stop_why
                    run.safe_stop(reason, source)
                    break
                if not run.paused:
                    tree.tick()
                    watcher.after_tick()
                    if root.status in (PT.SUCCESS, PT.FAILURE):
                        reason = "" if root.status == PT.SUCCESS else failure_reason(root)
                        break
                run.publish()
                if monitor is not None:
                    monitor.on_tick(backend, deadlines)
                t_sim, t_wall = clock()
                if t_sim >= sim_limit or t_wall >= wall_limit:
                    reason = (f"task exceeded its sim-time limit of {sim_limit:g} s"
                              if t_sim >= sim_limit
                              else f"task exceeded its wall-time limit of {wall_limit:g} s")
                    hung = t_sim < sim_limit
                    run.safe_stop(reason, "the time limit")
                    break
                backend.advance(tick_period)
        except StopRequested:        # a stop while a skill was thinking: stop now, from here
            cmds = [c for c in controls.poll() if c[0] == "stop"]
            source = cmds[0][1] if cmds else "the user"
            reason = f"stopped by {source}"
            events.event("command", command="stop", source=source, while_skill_ran=True)
            run.safe_stop(reason, source)
        except SkillHung as exc:
            reason = str(exc)
            summary["watchdog"] = reason
            events.event("watchdog", reason=reason, skill=exc.skill, phase=exc.phase)
            run.safe_stop(reason, "the watchdog")
        except KeyboardInterrupt:
            reason = "interrupted by the user (Ctrl-C)"
            summary["interrupted"] = True
            run.safe_stop(reason, "Ctrl-C")
        except Exception as exc:  # a bug in the executive: fail safe, keep the traceback
            crashed = True
            reason = f"internal error: {type(exc).__name__}: {exc}"
            events.event("error", where="tick loop", error=repr(exc),
                         traceback=traceback.format_exc())
            _safe(lambda: root.stop(PT.INVALID), events, "halt")
            rt.brake()
            _safe(lambda: settle(backend), events, "settle")
        deadlines.drain(skill_deadline_s)
        if not crashed:
            _safe(run.finish_cleanups, events, "cleanup")
            _safe(lambda: come_to_rest(backend, rt), events, "settle")
        stall.stop()
        success = root.status == PT.SUCCESS and not reason
        reason = _with_last_failed_action(reason, rt.actions)
        infeasible = infeasible_from_here(success, rt.actions, rt.out_of_reach)
        if infeasible is not None:
            summary["infeasible_from_here"] = infeasible
            reason = infeasible_reason(infeasible, reason or "the tree failed")
        summary.update(success=success, reason="" if success else (reason or "the tree failed"),
                       actions=list(rt.actions), sim_s=round(clock()[0], 4),
                       state=rt.state.describe(), stop=run.stop)
        if hasattr(backend, "measures"):
            summary["measures"] = jsonable(_safe(backend.measures, events, "measures", {}) or {})
        if hasattr(backend, "safety"):
            summary["safety"] = jsonable(_safe(backend.safety, events, "safety", None))
        summary["faults"].update(fired=list(injector.fired), counts=injector.counts())
        outcome, why = classify(success=success, crashed=crashed, hung=hung or stall.fired,
                                faults_fired=len(injector.fired), safety=summary["safety"],
                                reason=summary["reason"])
        summary["outcome"] = outcome
        if outcome == "unsafe":
            summary["unsafe_reason"] = why
        if hasattr(backend, "snapshot") and not deadlines.replaced:   # renders need the sim thread
            _safe(lambda: deadlines.call(lambda: backend.snapshot(out / "snapshot_end.png"),
                                         "snapshot", "start"), events, "snapshot")
        events.event("verdict", outcome=summary["outcome"], reason=summary["reason"],
                     measures=summary["measures"], safety=summary["safety"])
        return summary
    finally:
        stall.stop()
        write_summary()      # first: closing a backend whose sim thread hung may not return
        if backend is not None and hasattr(backend, "close"):
            if deadlines.replaced:   # its EGL context lives on the abandoned thread: leave it
                events.event("note", message="backend left open: its sim thread is stuck")
            else:
                _safe(lambda: deadlines.call(backend.close, "backend", "close", deadline=60.0),
                      events, "backend.close")
        motion = getattr(ctx, "motion", None)     # the planning scene's own physics client
        if motion is not None and hasattr(motion, "close") and not deadlines.replaced:
            _safe(motion.close, events, "motion.close")
        injector.release()
        deadlines.close()
        controls.publish(running=False, last_outcome=summary["outcome"],
                         last_reason=summary["reason"])
        write_summary()
        events.event("run_end", outcome=summary["outcome"], wall_s=summary["wall_s"])
        events.close()
        console.verdict(summary)
