"""The run's status watcher: every node status change (not every tick) to the log and console."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import py_trees
from py_trees.common import Status as PT

from adl_exec.console import ConsoleReporter
from adl_exec.decorators import failure_reason
from adl_exec.treegraph import node_id


def _walk(node: py_trees.behaviour.Behaviour, depth: int = 0
          ) -> Iterator[tuple[py_trees.behaviour.Behaviour, int]]:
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
                              depth=depth, id=node_id(node))
            self.console.status(t_sim, t_wall, depth, node.name, label, reason)
