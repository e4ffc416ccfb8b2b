"""execute(traj): track a time-stamped trajectory on the arm, watching for trouble.

The trajectory is tracked at the physics rate by the robot's controller.  Unexpected contacts
(any arm link touching anything; the gripper may touch things only when the trajectory allows
contacts) are watched by the controller's contact reflex at every physics step (``Arm.track``
with ``ReflexSettings``; in simulation skills/sim/robot.py ContactGuard): above
CONTACT_FORCE_LIMIT N, or rising fast, the arm stops
at once and backs off a few centimetres along the path it came; this skill then waits for the
arm to rest, marks the contact in the planning scene for a few seconds
(skills/motion/contact_marks.py, so the way out is planned around it) and fails with the
reason.  Each tick it also checks the tracking error.  On other trouble, or when halted, the
arm brakes (ruckig, jerk-limited) to a stop.  Paused, it brakes too; resumed, it re-times the
rest of the path from where the arm stopped, so a pause never shows up as a tracking error.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adl_exec.interfaces import ContactHit, ReflexSettings
from adl_exec.skill import Param, Skill, SkillResult
from skills.motion.contact_marks import mark_contact
from skills.motion.service import ACC_SCALE, CARTESIAN_SPEED, FREE_SPEED, motion_service
from skills.motion.timing import parameterise
from skills.motion.types import Trajectory

START_TOLERANCE = 0.05       # rad
TRACKING_LIMIT = 0.10        # rad: beyond this the arm is not where the plan says
CONTACT_FORCE_LIMIT = 5.0    # N: an unexpected contact above this stops the arm
SETTLE_SPEED = 0.02          # rad/s: at rest when every joint is slower than this
SETTLE_TIMEOUT = 2.0         # s of sim time after the trajectory's end to come to rest
RETRACT_TIMEOUT = 1.5        # s of sim time for the contact reflex's back-off to come to rest


class Execute(Skill):
    name = "execute"
    description = "Track a trajectory at the physics rate; brake on tracking error, contact, halt."
    params = (Param("traj", "Trajectory", "in", "the trajectory to execute"),)
    long_running = True
    resume_failure = ""   # why the motion could not go on after a pause
    reflex = ReflexSettings(limit_n=CONTACT_FORCE_LIMIT)

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        traj: Trajectory = inputs["traj"]
        q, _ = self.ctx.arm.joint_state()
        gap = float(np.max(np.abs(q - traj.q[0])))
        if gap > START_TOLERANCE:
            return SkillResult.failure(f"trajectory starts {gap:.3f} rad from the arm's state")
        self.traj, self.t0 = traj, self.ctx.time
        self.max_error = 0.0
        self.tracking = self.ctx.arm.track(traj, self.t0, self.reflex)
        return SkillResult.running(duration_s=round(traj.duration, 3))

    def pause(self) -> None:
        self.ctx.arm.brake()

    def resume(self) -> None:
        """Continue along the rest of the path from the nearest point, re-timed from rest
        (not after a contact: the reflex's back-off ends this motion)."""
        if self.tracking.hit is not None:
            return
        q, _ = self.ctx.arm.joint_state()
        done = min(max(self.ctx.time - self.t0, 0.0), self.traj.duration)
        i0 = int(np.searchsorted(self.traj.t, done))
        rest = self.traj.q[max(0, i0 - 120):]   # braking overshoots a little past the pause
        i = int(np.argmin(np.max(np.abs(rest - q), axis=1)))
        path = np.vstack([q, rest[i::6], rest[-1:]])
        model = self.ctx.model
        speed = FREE_SPEED if self.traj.kind == "free" else CARTESIAN_SPEED
        try:
            traj = parameterise(path, model.vel_limits * speed, model.acc_limits * ACC_SCALE,
                                dt=self.ctx.clock.dt, kind=self.traj.kind,
                                allowed=self.traj.allowed)
        except RuntimeError as exc:   # toppra: no timing of the rest from where it braked
            self.resume_failure = f"could not re-time the rest of the motion on resume: {exc}"
            return
        traj.end_pose = self.traj.end_pose
        self.traj, self.t0 = traj, self.ctx.time
        self.tracking = self.ctx.arm.track(traj, self.t0, self.reflex)

    def tick(self) -> SkillResult:
        arm = self.ctx.arm
        if self.resume_failure:
            return self._stop(self.resume_failure)
        if self.tracking.hit is not None:
            return self._after_reflex()
        if self.tracking.touched is not None:
            return self._after_touch(self.tracking.touched)
        q, qd = arm.joint_state()
        q_des, _ = self.traj.sample(self.ctx.time - self.t0)
        err = float(np.max(np.abs(q - q_des)))
        self.max_error = max(self.max_error, err)
        if err > TRACKING_LIMIT:
            return self._stop(f"tracking error {err:.3f} rad exceeds {TRACKING_LIMIT} rad")
        bad = [(link, f) for link, f in arm.external_contacts(bool(self.traj.allowed))
               if f > CONTACT_FORCE_LIMIT]
        if bad:
            link, force = max(bad, key=lambda lf: lf[1])
            return self._stop(f"unexpected contact on link {link} ({force:.1f} N)")
        elapsed = self.ctx.time - self.t0
        if self.tracking.done and float(np.max(np.abs(qd))) < SETTLE_SPEED:
            arm.end_motion()
            return SkillResult.success(f"done in {elapsed:.2f} s, max tracking error "
                                       f"{self.max_error:.4f} rad")
        if elapsed > self.traj.duration + SETTLE_TIMEOUT:
            return self._stop(f"arm did not settle {SETTLE_TIMEOUT} s after the trajectory")
        return SkillResult.running()

    def _after_touch(self, touch: ContactHit) -> SkillResult:
        """A guarded approach met what it was brought to (the lips): once the arm rests
        where it braked, the motion has arrived."""
        arm = self.ctx.arm
        if float(np.max(np.abs(arm.joint_state()[1]))) >= SETTLE_SPEED and \
                self.ctx.time - touch.t < RETRACT_TIMEOUT:
            return SkillResult.running()
        arm.end_motion()
        left = max(self.traj.duration - (touch.t - self.t0), 0.0)
        res = SkillResult.success(f"stopped at the first touch ({touch.force_n:.1f} N on the "
                                  f"held object), {left:.2f} s short of the planned end")
        res.info = {"touch": {"force_n": round(touch.force_n, 1), "t": round(touch.t, 4),
                              "short_s": round(left, 3)}}
        return res

    def _after_reflex(self) -> SkillResult:
        """The reflex stopped the arm on a contact: once it rests, remember the place in the
        planning scene and fail with what was felt."""
        arm, hit = self.ctx.arm, self.tracking.hit
        assert hit is not None
        speed = float(np.max(np.abs(arm.joint_state()[1])))
        resting = self.tracking.retracted and speed < SETTLE_SPEED
        if not resting and self.ctx.time - hit.t < RETRACT_TIMEOUT:
            return SkillResult.running()
        if not resting:
            arm.brake()
        arm.end_motion()
        mark = mark_contact(motion_service(self.ctx), hit.point, hit.normal, self.ctx.time,
                            arm.joint_state()[0])
        return SkillResult.failure(
            f"unexpected contact on link {hit.link} ({hit.force_n:.1f} N): stopped and backed "
            f"off along the path", max_tracking_error=round(self.max_error, 4),
            contact={"link": hit.link, "force_n": round(hit.force_n, 1),
                     "rate_n_s": round(hit.rate_n_s, 1), "t": round(hit.t, 4),
                     "point": [round(float(v), 4) for v in hit.point], "mark": mark})

    def _stop(self, reason: str) -> SkillResult:
        self.ctx.arm.brake()
        self.ctx.arm.end_motion()
        return SkillResult.failure(reason, max_tracking_error=round(self.max_error, 4))

    def halt(self) -> None:
        self.ctx.arm.brake()
        self.ctx.arm.end_motion()
