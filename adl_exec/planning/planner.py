"""Solve a planning task with a real planner through unified-planning, in-process.

The engine is pyperplan (GPL-3, through up-pyperplan) with breadth-first search, so a plan is
as short as any.  Before searching, a goal atom whose objects can never stand at its places
(a relaxed reachability over the predicates' argument places, see ``problem.param_domains``)
is refused at once: breadth-first search took 19-30 s to exhaust the door domain's states for
``Turned(door)``.  A* with h_max (``search="astar", heuristic="hmax"``) refuses every
relaxed-unreachable goal at its root, but took ~3.5 times longer on solvable door goals in a
campaign (benchmarks/results/planning*.json), so it is the option, not the default.
Pyperplan rejects negative preconditions, so they are compiled away first with
unified-planning's ``NEGATIVE_CONDITIONS_REMOVING`` compiler and the plan is mapped back.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from unified_planning.engines import CompilationKind, PlanGenerationResultStatus
from unified_planning.shortcuts import Compiler, OneshotPlanner

from adl_exec.grammar import Arg, Call
from adl_exec.planning.model import DomainModel
from adl_exec.planning.problem import PlanTask, build_problem

ENGINE = "pyperplan"
ENGINES = ("pyperplan", "fast-downward")   # fast-downward: `pip install up-fast-downward`
SEARCH = "bfs"          # optimal, like A*/h_max; pyperplan's default, wA*/h_add, is not
HEURISTIC: str | None = None


@dataclass
class PlannedStep:
    """One step of a plan: the domain action and its full argument tuple."""

    action: str
    args: tuple[Arg, ...]
    chosen: dict[str, str]

    @property
    def call(self) -> Call:
        return Call(self.action, self.args)

    def __str__(self) -> str:
        return str(self.call)


@dataclass
class PlanResult:
    """The planner's answer; ``steps`` is None when no plan exists."""

    steps: list[PlannedStep] | None
    status: str
    engine: str
    plan_s: float                      # wall seconds: build + compile + solve + map back
    solve_s: float                     # wall seconds in the engine alone
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def found(self) -> bool:
        return self.steps is not None


def solve(dm: DomainModel, task: PlanTask, search: str = SEARCH,
          heuristic: str | None = HEURISTIC, engine: str = ENGINE) -> PlanResult:
    """Plan ``task`` over the domain model with ``engine`` (one of ``ENGINES``; Fast Downward
    runs its bundled binary in a subprocess, ~0.2 s a call, for larger domains); never raises
    for an unsolvable goal."""
    t0 = time.perf_counter()
    built = build_problem(dm, task)
    if built.unreachable:
        return PlanResult(None, "unreachable: no action can make "
                          + ", ".join(built.unreachable) + " true", engine,
                          time.perf_counter() - t0, 0.0)
    problem = built.problem
    kind = CompilationKind.NEGATIVE_CONDITIONS_REMOVING
    compiled = None
    if problem.kind.has_negative_conditions():
        with Compiler(problem_kind=problem.kind, compilation_kind=kind) as compiler:
            compiled = compiler.compile(problem, kind)
        problem = compiled.problem
    t1 = time.perf_counter()
    params = {"search": search, **({"heuristic": heuristic} if heuristic else {})} \
        if engine == "pyperplan" else {}
    with OneshotPlanner(name=engine, params=params) as planner:
        result = planner.solve(problem)
    solve_s = time.perf_counter() - t1
    status = result.status
    if status not in (PlanGenerationResultStatus.SOLVED_SATISFICING,
                      PlanGenerationResultStatus.SOLVED_OPTIMALLY) or result.plan is None:
        return PlanResult(None, status.name.lower(), engine, time.perf_counter() - t0, solve_s)
    steps = []
    for ai in result.plan.actions:
        if compiled is not None:
            ai = compiled.map_back_action_instance(ai)
        am = built.models[ai.action.name]
        chosen = {p: str(v.object().name) for p, v in zip(am.choose, ai.actual_parameters,
                                                           strict=True)}
        steps.append(PlannedStep(am.name, am.call_args(chosen), chosen))
    return PlanResult(steps, status.name.lower(), engine, time.perf_counter() - t0, solve_s)
