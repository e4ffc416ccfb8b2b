"""The soft-finger model of the finger pads' friction patch on a held object's flat handle
(the spoon's).  Simulator side only; skills never see it."""

from __future__ import annotations

from typing import Any

import pybullet as p

GRIP_MIN_FORCE = 2.0       # N on each pad to count as gripping
GRIP_MAX_FORCE = 300.0     # N (and N m) the patch constraint may apply: stiffer than the pads
GRIP_SETTLED = 5e-5        # m per two steps: the fingers have stopped closing
GRIP_OPENED = 0.0015       # m: the fingers opened this much past the handle -> released


class SoftGrip:
    """A soft-finger model of the pads' friction patch on the spoon's flat handle.

    pybullet resolves a finger pad on a 1 cm handle as one or two stiff point contacts, so a
    held spoon pivots about the closing axis and shuttles between the two position-controlled
    fingers (5-12 deg of wobble measured in transport) -- no rubber pad does that.  So, once
    both pads press on the handle (each >= GRIP_MIN_FORCE N), the patch takes over: the spoon
    is tied to the hand by a fixed constraint, the pad-handle point contacts are switched off,
    the pads stay where the handle stopped them, and the tactile sensors keep reporting the
    squeeze they measured.  The patch lets go the moment the fingers open past the handle (an
    open command, a slip fault); then the contacts are back.  Skills never see the model.
    """

    def __init__(self, client: int, robot: Any, spoon: int, handle_link: int) -> None:
        self.client, self.robot, self.spoon, self.handle_link = client, robot, spoon, handle_link
        self.cid: int | None = None
        self.width = 0.0
        self._last_width = 0.0
        self._k = 0

    def _pad_forces(self) -> list[float]:
        """Each finger's force on the handle (the robot description's finger links)."""
        out = []
        for finger in self.robot.idx.pad_links:
            total = 0.0
            for link in finger:
                cs = p.getContactPoints(self.robot.body, self.spoon, link, self.handle_link,
                                        physicsClientId=self.client)
                total += sum(c[9] for c in cs)
            out.append(float(total))
        return out

    def _contacts(self, on: bool) -> None:
        for finger in self.robot.idx.pad_links:
            for link in finger:
                p.setCollisionFilterPair(self.robot.body, self.spoon, link, self.handle_link,
                                         int(on), physicsClientId=self.client)

    def step(self) -> None:
        self._k += 1
        if self._k % 2:
            return
        if self.cid is None:
            width, self._last_width = self.robot.gripper_width(), self.width
            self.width = width
            forces = self._pad_forces()
            if min(forces) >= GRIP_MIN_FORCE and abs(width - self._last_width) < GRIP_SETTLED:
                self._engage(forces)      # both pads press and the fingers have stopped
        elif self.robot.gripper_width() > self.width + GRIP_OPENED:
            self.release()

    def _engage(self, forces: list[float]) -> None:
        body, hand_link = self.robot.body, self.robot.idx.hand_link
        hand = p.getLinkState(body, hand_link, physicsClientId=self.client)
        sp = p.getBasePositionAndOrientation(self.spoon, physicsClientId=self.client)
        inv_pos, inv_q = p.invertTransform(hand[0], hand[1])
        rel_pos, rel_q = p.multiplyTransforms(inv_pos, inv_q, sp[0], sp[1])
        self.cid = p.createConstraint(body, hand_link, self.spoon, -1, p.JOINT_FIXED,
                                      [0, 0, 0], rel_pos, [0, 0, 0], rel_q,
                                      physicsClientId=self.client)
        p.changeConstraint(self.cid, maxForce=GRIP_MAX_FORCE, physicsClientId=self.client)
        self.width = self.robot.gripper_width()
        self._contacts(False)
        self.robot.patch = (self.width, (forces[0], forces[1]))
        self.robot.held_bodies = frozenset({self.spoon})

    def release(self) -> None:
        if self.cid is not None:
            p.removeConstraint(self.cid, physicsClientId=self.client)
            self.cid = None
        self._contacts(True)
        self.robot.patch = None
        self.robot.held_bodies = frozenset()

    @property
    def holding(self) -> bool:
        return self.cid is not None
