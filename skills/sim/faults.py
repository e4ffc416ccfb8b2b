"""Sim-level faults: what ``backend.inject`` does to the simulated world, step by step.

Each fault is a small object the backend steps at the physics rate (``step`` before the
physics step, returning False once it is over).  They act on the world or on the robot's
actuators and sensors -- a joint drifting or stalling, an obstacle in the arm's path, a push,
fingers that let go or do not close, a camera that goes dark -- never on a skill's code or
inputs, so the skills must notice the trouble with their own sensors.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pybullet as p

from skills.sim.robot import TrackController

GRAVITY = 9.81


class SimFault:
    """Base: active from ``t0 + after`` for ``duration`` seconds (or until it ends itself)."""

    def __init__(self, backend: Any, params: dict[str, Any]) -> None:
        self.backend = backend
        self.params = params
        self.t_on = backend.time + float(params.get("after", 0.0))
        self.duration = float(params.get("duration", 0.0))
        self.started = False
        self.note = ""

    def step(self, t: float) -> bool:
        if t < self.t_on:
            return True
        if not self.started:
            self.started = True
            self.begin(t)
            self.backend.log_fault_event(type(self).__name__, self.note)
        if self.active(t):
            self.during(t)
            return True
        self.end(t)
        return False

    def active(self, t: float) -> bool:
        return t < self.t_on + self.duration

    def begin(self, t: float) -> None: ...

    def during(self, t: float) -> None: ...

    def end(self, t: float) -> None: ...


class _OnTrajectory(SimFault):
    """A fault that strikes the trajectory being tracked and ends when it is no longer
    tracked (the arm braked), so nothing it did outlives the motion it disturbed."""

    def begin(self, t: float) -> None:
        ctrl = self.backend.robot.controller
        self.ctrl = ctrl if isinstance(ctrl, TrackController) else None
        if self.ctrl is None:
            self.note = "no trajectory running: nothing to disturb"

    def active(self, t: float) -> bool:
        return (self.ctrl is not None and self.backend.robot.controller is self.ctrl
                and super().active(t))


class TrackingError(_OnTrajectory):
    """A joint drifts off its command (a controller or payload fault), ramping in over 0.2 s."""

    def begin(self, t: float) -> None:
        super().begin(t)
        self.joint = int(self.params.get("joint", 1))
        self.offset = float(self.params.get("offset", 0.2))
        if self.ctrl is not None:
            self.note = f"joint {self.joint} drifts {self.offset:+.2f} rad off its command"

    def during(self, t: float) -> None:
        ramp = min(1.0, (t - self.t_on) / 0.2)
        self.backend.robot.q_offset[self.joint] = self.offset * ramp

    def end(self, t: float) -> None:
        self.backend.robot.q_offset[:] = 0.0   # the brake started from the measured state


class Stall(_OnTrajectory):
    """A joint stops following its command and holds where it is."""

    def begin(self, t: float) -> None:
        super().begin(t)
        self.joint = int(self.params.get("joint", 3))
        if self.ctrl is not None:
            q, _ = self.backend.robot.joint_state()
            self.backend.robot.stalled[self.joint] = float(q[self.joint])
            self.note = f"joint {self.joint} stalls at {q[self.joint]:.3f} rad"

    def end(self, t: float) -> None:
        self.backend.robot.stalled.pop(self.joint, None)


class Collision(_OnTrajectory):
    """Something gets in the way: a floating box appears where the wrist will be ``ahead``
    seconds later (mode obstacle), or a force pushes the elbow (mode push)."""

    def begin(self, t: float) -> None:
        super().begin(t)
        self.body = -1
        if self.ctrl is None:
            return
        client = self.backend.client
        self.mode = str(self.params.get("mode", "obstacle"))
        if self.mode == "push":
            self.force = float(self.params.get("force", 80.0))
            self.note = f"the elbow is pushed with {self.force:.0f} N"
            return
        placed = self._place_ahead(t, float(self.params.get("ahead", 0.35)),
                                   float(self.params.get("size", 0.06)) / 2)
        if placed is None:
            self.ctrl = None
            self.note = "no free place ahead on the arm's path: no obstacle"
            return
        where, half = placed
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[half] * 3, physicsClientId=client)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=[half] * 3,
                                     rgbaColor=[0.9, 0.2, 0.2, 1], physicsClientId=client)
        self.mass = 15.0     # heavy enough that the arm is stopped, not brushing it aside
        self.body = p.createMultiBody(self.mass, shape, visual, where.tolist(),
                                      physicsClientId=client)
        p.changeDynamics(self.body, -1, linearDamping=0.9, angularDamping=0.9,
                         physicsClientId=client)
        self.backend.obstacles.add(self.body)
        self.note = f"an obstacle appears at {np.round(where, 3).tolist()} in the arm's path"

    def _place_ahead(self, t: float, ahead: float, half: float
                     ) -> tuple[np.ndarray, float] | None:
        """Where the wrist will be ``ahead`` s later -- or later still, if a box there would
        overlap the arm as it is now (a hand held in the way, never one inside the arm): the
        first free place with 1 cm clearance, else with 2 mm, else a box of 60 % the size;
        failing all, the same on the forearm's path (link 5) and the hand's.
        Returns (centre, half size)."""
        robot, client, traj = self.backend.robot, self.backend.client, self.ctrl.traj
        rel = t - self.ctrl.t0
        extras = np.arange(0.0, max(traj.duration - rel - ahead, 0.0) + 1e-9, 0.05)
        tries = [(frame, scale, clearance) for frame in robot.description.probe_frames
                 for scale, clearance in ((1.0, 0.01), (1.0, 0.002), (0.6, 0.002))]
        for frame, scale, clearance in tries:
            probe = p.createCollisionShape(p.GEOM_BOX, halfExtents=[half * scale] * 3,
                                           physicsClientId=client)
            body = p.createMultiBody(0, probe, -1, [0, 0, -5], physicsClientId=client)
            try:
                for extra in extras:
                    q_ahead, _ = traj.sample(rel + ahead + extra)
                    where = robot.kin.fk(q_ahead, frame=frame)[:3, 3]
                    p.resetBasePositionAndOrientation(body, where.tolist(), [0, 0, 0, 1],
                                                      physicsClientId=client)
                    if not p.getClosestPoints(body, robot.body, clearance,
                                              physicsClientId=client):
                        return where, half * scale
            finally:
                p.removeBody(body, physicsClientId=client)
        return None

    def active(self, t: float) -> bool:
        # the obstacle stays its full duration even after the arm stopped
        return self.ctrl is not None and SimFault.active(self, t)

    def during(self, t: float) -> None:
        client = self.backend.client
        if self.mode == "push":
            if t < self.t_on + 0.3:
                p.applyExternalForce(self.backend.robot.body, 3, [0.0, self.force, 0.0],
                                     [0.0, 0.0, 0.0], p.LINK_FRAME, physicsClientId=client)
            return
        # floating: cancel gravity (a hand held in the way, not a falling brick) -- upward in
        # the world at the centre of mass, whichever way a knock has turned the box
        pos, _ = p.getBasePositionAndOrientation(self.body, physicsClientId=client)
        p.applyExternalForce(self.body, -1, [0.0, 0.0, self.mass * GRAVITY], list(pos),
                             p.WORLD_FRAME, physicsClientId=client)

    def end(self, t: float) -> None:
        if self.body >= 0:
            self.backend.obstacles.discard(self.body)
            p.removeBody(self.body, physicsClientId=self.backend.client)
            self.body = -1


class Slip(_OnTrajectory):
    """The grasped object slips out: the fingers give way from ``after`` s into the motion until
    it ends (so the object is really gone), then close again -- on nothing."""

    def begin(self, t: float) -> None:
        super().begin(t)
        if self.ctrl is not None:
            self.backend.robot.gripper_open_override = True
            self.note = "the grasped object slips out of the fingers"

    def active(self, t: float) -> bool:
        return (self.ctrl is not None and self.backend.robot.controller is self.ctrl
                and not self.ctrl.done)

    def end(self, t: float) -> None:
        self.backend.robot.gripper_open_override = False


class GripperNoClose(SimFault):
    """The next close command is ignored: the fingers stay where they are."""

    def begin(self, t: float) -> None:
        self.backend.robot.ignore_next_close = True
        self.note = "the gripper will not close"

    def active(self, t: float) -> bool:
        return False


class CameraDropout(SimFault):
    """The next ``frames`` captures lose ``fraction`` of their depth pixels: the camera's
    ``capture`` is wrapped on the camera object itself, so whoever holds it (the backend, the
    skills' camera adapter) sees the dropout."""

    def begin(self, t: float) -> None:
        camera = self.backend.camera
        frames = int(self.params.get("frames", 1))
        fraction = float(self.params.get("fraction", 1.0))
        rng = self.backend.rng
        real = camera.capture
        left = [frames]

        def capture(*args: Any, **kwargs: Any) -> Any:
            frame = real(*args, **kwargs)
            if left[0] > 0:
                left[0] -= 1
                lost = rng.random(frame.depth.shape) < fraction
                frame.depth[lost] = np.nan
                if left[0] == 0:
                    del camera.capture          # back to the class's own method
            return frame

        camera.capture = capture
        self.note = f"the depth camera drops {fraction:.0%} of its pixels for {frames} frame(s)"

    def active(self, t: float) -> bool:
        return False


SIM_FAULTS: dict[str, type[SimFault]] = {
    "tracking_error": TrackingError, "stall": Stall, "collision": Collision, "slip": Slip,
    "gripper_no_close": GripperNoClose, "camera_dropout": CameraDropout,
}


def make_sim_fault(effect: str, backend: Any, params: dict[str, Any]) -> SimFault:
    cls = SIM_FAULTS.get(effect)
    if cls is None:
        raise KeyError(f"no sim fault {effect!r} (known: {', '.join(SIM_FAULTS)})")
    return cls(backend, params)
