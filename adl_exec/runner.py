"""Run one task: load and validate, build backend + tree, tick until done, write the summary.

The loop ticks the tree, then advances the simulation by one tick period, so skills see sim
time move only between ticks.  Whatever happens (failure, limit, Ctrl-C, a bug), the backend
is closed and ``summary.json`` is written.
"""

from __future__ import annotations

import json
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
from adl_exec.decorators import failure_reason
from adl_exec.events import EventLog
from adl_exec.registry import SkillRegistry, load_backend_factory
from adl_exec.schema import load_task
from adl_exec.skill import SkillContext
from adl_exec.skillcall import Runtime
from adl_exec.state import WorldState, describe, ground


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


def _walk(node: py_trees.behaviour.Behaviour, depth: int = 0):
    yield node, depth
    for c in node.children:
        yield from _walk(c, depth + 1)


class StatusWatcher(py_trees.visitors.VisitorBase):
    """Reports every node status change (not every tick) to the log and the console.

    As a tree visitor it sees nodes in tick order, so lines come out chronologically; a node
    that starts RUNNING is printed just before its first child's line.
    """

    def __init__(self, root: py_trees.behaviour.Behaviour, events: Any, console: ConsoleReporter,
                 clock: Callable[[], tuple[float, float]]) -> None:
        super().__init__(full=True)
        self.root = root
        self.events = events
        self.console = console
        self.clock = clock
        self.last: dict[int, PT] = {}
        self.depth = {id(n): d for n, d in _walk(root)}
        self.parent = {id(c): n for n, _ in _walk(root) for c in n.children}
        self.order: list[py_trees.behaviour.Behaviour] = []

    def initialise(self) -> None:
        self.order = []

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        self.order.append(behaviour)

    def _ancestors(self, node: py_trees.behaviour.Behaviour) -> set[int]:
        out, p = set(), self.parent.get(id(node))
        while p is not None:
            out.add(id(p))
            p = self.parent.get(id(p))
        return out

    def after_tick(self) -> None:
        t_sim, t_wall = self.clock()
        seen: set[int] = set()
        candidates = []
        for node in [*self.order, *(n for n, _ in _walk(self.root))]:
            if id(node) not in seen:
                seen.add(id(node))
                candidates.append(node)
        self.order = []
        out: list[py_trees.behaviour.Behaviour] = []
        for node in candidates:
            old = self.last.get(id(node), PT.INVALID)
            if node.status == old:
                continue
            self.last[id(node)] = node.status
            if node.status == PT.INVALID and old != PT.RUNNING:
                continue
            pos = len(out)
            if node.status == PT.RUNNING:  # before the first line of a descendant
                pos = next((i for i, o in enumerate(out) if id(node) in self._ancestors(o)), pos)
            out.insert(pos, node)
        for node in out:
            label = "HALTED" if node.status == PT.INVALID else node.status.name
            reason = ""
            if node.status == PT.FAILURE:
                reason = failure_reason(node) if node is self.root else node.feedback_message
            depth = self.depth.get(id(node), 0)
            self.events.event("tick_status", node=node.name, status=label, message=reason,
                              depth=depth)
            self.console.status(t_sim, t_wall, depth, node.name, label, reason)


def _safe(fn: Callable[[], Any], events: EventLog, where: str, default: Any = None) -> Any:
    try:
        return fn()
    except Exception as exc:
        events.event("error", where=where, error=repr(exc), traceback=traceback.format_exc())
        return default


def run_task(tree_path: str | Path, world_path: str | Path | None = None, seed: int = 0,
             out_dir: str | Path | None = None, gui: bool = False,
             console: ConsoleReporter | None = None, registry: SkillRegistry | None = None,
             backend_factory: Callable[..., Any] | None = None, tick_period: float = 0.02,
             sim_limit: float = 300.0, wall_limit: float = 600.0,
             runs_root: str | Path = "runs") -> dict[str, Any]:
    """Run the task in ``tree_path``; returns the summary (also written to summary.json).

    Raises SpecErrors when the files do not validate, LookupError for an unknown backend.
    """
    console = console or ConsoleReporter()
    registry = registry or SkillRegistry()
    spec = load_task(tree_path, registry, world_path)
    assert spec.world is not None and spec.world_path is not None
    factory = backend_factory or load_backend_factory(spec.world.backend)
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    stem = f"{spec.task}-{stamp}-seed{seed}"
    out = Path(out_dir) if out_dir else unique_dir(Path(runs_root), stem)
    out.mkdir(parents=True, exist_ok=True)
    events = EventLog(out / "events.jsonl")
    summary: dict[str, Any] = {"task": spec.task, "seed": seed, "success": False,
                               "outcome": "failure", "reason": "", "actions": [], "measures": {},
                               "sim_s": 0.0, "wall_s": 0.0, "world": str(spec.world_path),
                               "tree": str(tree_path), "out_dir": str(out), "interrupted": False}
    wall0 = time.perf_counter()
    backend = None
    try:
        events.event("run_start", task=spec.task, seed=seed, tree=str(tree_path),
                     world=str(spec.world_path), gui=gui)
        try:
            backend = factory(spec.world.data, spec.world_path, seed, gui)
        except Exception as exc:
            summary["reason"] = f"backend failed to start: {type(exc).__name__}: {exc}"
            events.event("error", where="build_backend", error=repr(exc),
                         traceback=traceback.format_exc())
            return summary
        events.sim_clock = lambda: backend.time
        ctx = SkillContext(backend, config=spec.world.data, rng=np.random.default_rng(seed),
                           events=events)
        rt = Runtime(registry, ctx, spec.domain, WorldState(ground(c) for c in spec.init))
        for name, q in spec.world.named_configs.items():
            rt.bindings.bind(name, np.asarray(q, dtype=float), "JointConfig")
        root = build(spec.root, rt)
        tree = py_trees.trees.BehaviourTree(root)
        sim0 = rt.sim_time()
        if hasattr(backend, "snapshot"):
            _safe(lambda: backend.snapshot(out / "snapshot_start.png"), events, "snapshot")

        def clock() -> tuple[float, float]:
            return rt.sim_time() - sim0, time.perf_counter() - wall0

        watcher = StatusWatcher(root, events, console, clock)
        tree.visitors.append(watcher)
        reason = ""
        try:
            while True:
                tree.tick()
                watcher.after_tick()
                if root.status in (PT.SUCCESS, PT.FAILURE):
                    reason = "" if root.status == PT.SUCCESS else failure_reason(root)
                    break
                t_sim, t_wall = clock()
                if t_sim >= sim_limit or t_wall >= wall_limit:
                    reason = (f"task exceeded its sim-time limit of {sim_limit:g} s"
                              if t_sim >= sim_limit
                              else f"task exceeded its wall-time limit of {wall_limit:g} s")
                    root.stop(PT.INVALID)
                    watcher.after_tick()
                    break
                backend.advance(tick_period)
        except KeyboardInterrupt:
            reason = "interrupted by the user (Ctrl-C)"
            summary["interrupted"] = True
            root.stop(PT.INVALID)
            rt.brake()
            watcher.after_tick()
        except Exception as exc:  # a bug in the executive: fail safe, keep the traceback
            reason = f"internal error: {type(exc).__name__}: {exc}"
            events.event("error", where="tick loop", error=repr(exc),
                         traceback=traceback.format_exc())
            _safe(lambda: root.stop(PT.INVALID), events, "halt")
            rt.brake()
        success = root.status == PT.SUCCESS and not reason
        summary.update(success=success, outcome="success" if success else "failure",
                       reason="" if success else (reason or "the tree failed"),
                       actions=list(rt.actions), sim_s=round(clock()[0], 4),
                       state=rt.state.describe())
        if hasattr(backend, "measures"):
            summary["measures"] = describe(_safe(backend.measures, events, "measures", {}) or {})
        if hasattr(backend, "snapshot"):
            _safe(lambda: backend.snapshot(out / "snapshot_end.png"), events, "snapshot")
        events.event("verdict", outcome=summary["outcome"], reason=summary["reason"],
                     measures=summary["measures"])
        return summary
    finally:
        summary["wall_s"] = round(time.perf_counter() - wall0, 4)
        if backend is not None and hasattr(backend, "close"):
            _safe(backend.close, events, "backend.close")
        (out / "summary.json").write_text(json.dumps(summary, indent=2, default=describe) + "\n")
        events.event("run_end", outcome=summary["outcome"], wall_s=summary["wall_s"])
        events.close()
        console.verdict(summary)
