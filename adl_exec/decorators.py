"""Decorators that py_trees lacks or that must use simulated time, and failure reasons.

py_trees' Timeout uses the wall clock; a simulated task must time out in sim seconds.  Retry
and Repeat are py_trees' own, only telling *why* the child failed in their message.
"""

from __future__ import annotations

from collections.abc import Callable

import py_trees
from py_trees.common import Status as PT

from adl_exec.grammar import Call
from adl_exec.state import WorldState


def failure_reason(node: py_trees.behaviour.Behaviour) -> str:
    """The most specific reason a failed (sub)tree gives: its own message or a failed child's
    -- for a fallback the last option's (it failed because its last option did)."""
    if node.feedback_message and node.status == PT.FAILURE:
        return node.feedback_message
    children = node.children
    if isinstance(node, py_trees.composites.Selector):
        children = list(reversed(children))
    for child in children:
        if child.status == PT.FAILURE:
            why = failure_reason(child)
            if why:
                return why
    return node.feedback_message


class Retry(py_trees.decorators.Retry):
    """Retry up to ``num_failures`` attempts; the final message carries the child's reason."""

    def update(self) -> PT:
        status = super().update()
        if self.decorated.status == PT.FAILURE:
            why = failure_reason(self.decorated)
            if status == PT.FAILURE:
                self.feedback_message = f"failed {self.failures} times; last: {why}"
            else:
                self.feedback_message = f"attempt {self.failures} failed: {why}"
        return status


class Repeat(py_trees.decorators.Repeat):
    """Repeat until ``num_success`` successes; a child failure keeps its reason."""

    def update(self) -> PT:
        status = super().update()
        if status == PT.FAILURE:
            self.feedback_message = (f"failed in round {self.success + 1}: "
                                     f"{failure_reason(self.decorated)}")
        return status


class SimTimeout(py_trees.decorators.Decorator):
    """Fail (halting the child) if the child still runs after ``seconds`` of ``clock`` time."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, seconds: float,
                 clock: Callable[[], float]) -> None:
        super().__init__(name=name, child=child)
        self.seconds = seconds
        self.clock = clock
        self.deadline = 0.0

    def initialise(self) -> None:
        self.deadline = self.clock() + self.seconds
        self.feedback_message = ""

    def update(self) -> PT:
        if self.decorated.status == PT.RUNNING and self.clock() >= self.deadline - 1e-9:
            self.decorated.stop(PT.INVALID)
            self.feedback_message = f"timed out after {self.seconds:g} s (sim time)"
            return PT.FAILURE
        self.feedback_message = ""
        return self.decorated.status


class Guard(py_trees.decorators.EternalGuard):
    """Tick the child only while ``call`` holds in the symbolic state, checked every tick;
    when it stops holding, the child is halted and the guard fails with the reason."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, call: Call,
                 state: WorldState) -> None:
        self.call = call
        self.state = state
        super().__init__(name=name, child=child, condition=self._check)

    def _check(self) -> bool:
        ok = self.state.holds(self.call)
        self.feedback_message = "" if ok else f"guard {self.call} no longer holds"
        return ok
