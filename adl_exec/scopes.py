"""Scoped behaviours: guaranteed cleanup, and resetting the symbolic state after a recovery.

``cleanup: {child: BODY, finally: FINAL}`` runs BODY; whatever it ends with -- success,
failure, or a halt from above (a stop, the watchdog, Ctrl-C) -- FINAL runs to completion
afterwards, and the node answers with BODY's result.  A halt cannot tick anything, so a halted
scope registers itself in ``pending`` and the run loop finishes FINAL before the run ends.

``reset_state: [atoms]`` replaces the symbolic state: after a recovery branch has physically
put the robot into a known state (gripper open, arm home), the beliefs are reset to match.
"""

from __future__ import annotations

from collections.abc import Iterator

import py_trees
from py_trees.common import Status as PT

from adl_exec.decorators import failure_reason
from adl_exec.grammar import Call
from adl_exec.skillcall import Runtime
from adl_exec.state import ground


class Cleanup(py_trees.composites.Composite):
    """Body, then always the cleanup; see the module docstring."""

    def __init__(self, name: str, body: py_trees.behaviour.Behaviour,
                 final: py_trees.behaviour.Behaviour, pending: list) -> None:
        super().__init__(name, children=[body, final])
        self.body, self.final = body, final
        self.pending = pending
        self.phase = "body"
        self.body_status = PT.INVALID
        self.body_reason = ""

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        if self.status != PT.RUNNING:
            for child in self.children:
                if child.status != PT.INVALID:
                    child.stop(PT.INVALID)
            self.phase, self.body_status, self.body_reason = "body", PT.INVALID, ""
            if self not in self.pending:
                self.pending.append(self)
            self.initialise()
        self.current_child = self.body if self.phase == "body" else self.final  # for tip()
        if self.phase == "body":
            for node in self.body.tick():
                yield node
            if self.body.status == PT.RUNNING:
                self.status = PT.RUNNING
                yield self
                return
            self.body_status = self.body.status
            self.body_reason = failure_reason(self.body) if self.body.status == PT.FAILURE else ""
            self.phase = "final"
            self.current_child = self.final
        for node in self.final.tick():
            yield node
        if self.final.status == PT.RUNNING:
            self.status = PT.RUNNING
            yield self
            return
        if self in self.pending:
            self.pending.remove(self)
        if self.final.status != PT.SUCCESS:
            self.feedback_message = (f"cleanup failed: {failure_reason(self.final)}"
                                     + (f"; {self.body_reason}" if self.body_reason else ""))
            status = PT.FAILURE
        else:
            self.feedback_message = self.body_reason
            status = self.body_status
        self.stop(status)
        yield self

    def stop(self, new_status: PT = PT.INVALID) -> None:
        # Composite.stop halts running children; keep ``pending`` so the run loop can finish
        # the cleanup after a halt.
        super().stop(new_status)

    def run_pending(self) -> Iterator[PT]:
        """After a halt: tick the cleanup alone (the caller advances the sim between ticks)."""
        if self.final.status != PT.INVALID:
            self.final.stop(PT.INVALID)
        while True:
            self.final.tick_once()
            if self.final.status != PT.RUNNING:
                if self in self.pending:
                    self.pending.remove(self)
                yield self.final.status
                return
            yield PT.RUNNING


class ResetState(py_trees.behaviour.Behaviour):
    """Replace the symbolic state with ``atoms`` and clear the world model (what is held, the
    motions last planned): always succeeds, and logs what it forgot."""

    def __init__(self, name: str, rt: Runtime, atoms: list[Call]) -> None:
        super().__init__(name=name)
        self.rt = rt
        self.atoms = atoms

    def update(self) -> PT:
        before = self.rt.state.describe()
        self.rt.state.atoms = {ground(a) for a in self.atoms}
        forgot = self.rt.ctx.world_model.names()
        self.rt.ctx.world_model.clear()
        self.rt.ctx.events.event("state_reset", before=before, after=self.rt.state.describe(),
                                 world_model_cleared=forgot)
        return PT.SUCCESS
