"""updateFeedingScene: the perceived table, the bowl (a hollow prior) and the user (a
clearance zone: the head and a torso prior) in the planning scene.

It writes what the scene was built from to the world model -- ``bowl``, ``mouth`` and
``table_z`` -- for the skills that plan against it without a port for them (the spoon grasp's
look-ahead; the bowl floor of the scoop and the descent).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from adl_exec.geometry import Pose, unit
from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from adl_exec.worldmodel import Entry
from skills.feeding.bowl import BowlPrior, add_bowl_prior
from skills.feeding.common import motion
from skills.feeding.frames import level_frame
from skills.perception.cloud import pixel_points, ransac_planes, strided_pixels
from skills.perception.food import capture
from skills.perception.frame import Frame


@dataclass(frozen=True)
class SceneParams:
    """The table plane (RANSAC on the depth frame) and the user's clearance zone."""

    table_stride_px: int = 4            # every 4th pixel each way
    table_inlier_m: float = 0.008       # RANSAC inlier distance
    table_min_inliers: int = 300
    table_max_tilt: float = 0.99        # |n_z| at least this: horizontal
    table_half_m: tuple[float, ...] = (0.28, 0.45, 0.02)   # the planning table's half box
    table_offset_x_m: float = 0.10      # its centre this far beyond the bowl
    torso_half_m: tuple[float, ...] = (0.13, 0.22)  # front-back and across: a seated adult
    torso_back_m: float = 0.04          # the torso's centre behind the head's
    torso_drop_m: float = 0.08          # the torso's top below the head's bottom (the neck)
    user_clearance_m: float = 0.05      # nothing but the spoon's tip comes closer to the user
    bowl: BowlPrior = field(default_factory=BowlPrior)


def table_height(frame: Frame, bowl_centre: np.ndarray, params: SceneParams = SceneParams(),
                 seed: int = 0) -> float | None:
    """Height (m) of the highest horizontal plane under the bowl's rim in a depth frame."""
    pts = pixel_points(frame, strided_pixels(frame, params.table_stride_px))
    best = None
    for c, n, _k in ransac_planes(pts, 0.0, params.table_inlier_m, n_planes=3,
                                  min_inliers=params.table_min_inliers, seed=seed):
        if abs(n[2]) < params.table_max_tilt or c[2] > bowl_centre[2]:
            continue
        if best is None or c[2] > best:
            best = float(c[2])
    return best


def torso_zone(mouth: Any, params: SceneParams = SceneParams(),
               shoulder: tuple[np.ndarray, float] | None = None) -> tuple[Pose, np.ndarray]:
    """The user's body below the head as a clearance box (pose, half extents in m): a prior on
    a seated adult's torso behind the head's centre, its top below the chin, grown by the
    user clearance, yawed with the face.  ``shoulder`` (the arm base's position and the radius
    its shoulder turns in, m): the user is not where the arm is mounted, so a box that reaches
    into that column (an arm on the user's own wheelchair, beside the torso) is cut back to it."""
    head = np.asarray(mouth.head_centre, float)
    f = unit(np.array([mouth.face_dir[0], mouth.face_dir[1], 0.0]))
    top = head[2] - float(mouth.head_radius) - params.torso_drop_m
    clear = params.user_clearance_m
    half = np.array([params.torso_half_m[0], params.torso_half_m[1], top / 2]) + clear
    half[2] = top / 2 + clear / 2
    centre = head - f * params.torso_back_m
    centre[2] = half[2]
    T = level_frame(centre, f)
    if shoulder is not None:
        T, half = clear_of_column(T, half, *shoulder)
    return Pose.from_matrix(T), half


def clear_of_column(T_world_box: np.ndarray, half: np.ndarray, base: np.ndarray,
                    radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The level box (pose, half extents) cut across (its y) so it stays out of the vertical
    column of ``radius`` (m) about ``base``; unchanged when it does not reach the column (or
    the column covers it all across)."""
    b = np.linalg.inv(T_world_box) @ np.append(np.asarray(base, float), 1.0)
    if abs(b[0]) - radius >= half[0] or abs(b[1]) - radius >= half[1]:
        return T_world_box, half
    side = 1.0 if b[1] >= 0.0 else -1.0
    near, far = side * (abs(b[1]) - radius), -side * half[1]
    if side * (near - far) <= 0.0:      # the column covers the whole box across
        return T_world_box, half
    half = half.copy()
    half[1] = abs(near - far) / 2
    T = T_world_box.copy()
    T[:3, 3] = T_world_box[:3, :3] @ np.array([0.0, (near + far) / 2, 0.0]) + T_world_box[:3, 3]
    return T, half


class UpdateFeedingScene(Skill):
    name = "updateFeedingScene"
    tuning: ClassVar[type] = SceneParams
    description = "Put the perceived table, bowl and user (with a clearance zone) in the scene."
    params = (Param("bowl", "BowlEstimate", "in", "the perceived bowl"),
              Param("mouth", "MouthEstimate", "in", "the perceived mouth and head"))
    writes: ClassVar[tuple[Entry, ...]] = (
        Entry("bowl", "BowlEstimate", "the bowl the planning scene's hollow bowl was built from"),
        Entry("mouth", "MouthEstimate", "the user whose clearance zone is in the planning scene"),
        Entry("table_z", "float", "the perceived table's height under the bowl, m"),
    )

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        P = params_for(SceneParams, self.ctx, self.name)
        scene = motion(self.ctx).scene
        bowl, mouth = inputs["bowl"], inputs["mouth"]
        c = np.asarray(bowl.centre, float)
        table_z = table_height(capture(self.ctx), c, P, int(self.ctx.seed))
        if table_z is None:
            return SkillResult.failure("no table plane under the bowl in the camera's view")
        top = np.array([c[0] + P.table_offset_x_m, c[1], table_z - P.table_half_m[2]])
        scene.add_box("table", Pose(top, np.array([0, 0, 0, 1.0])),
                      np.array(P.table_half_m, float))
        add_bowl_prior(scene, c, float(bowl.radius), table_z, P.bowl)
        r = float(mouth.head_radius)
        scene.add_sphere("user_zone", np.asarray(mouth.head_centre, float),
                         r + P.user_clearance_m)
        if self.ctx.arm is None:
            return SkillResult.failure("the skill context has no arm to place the user beside")
        q_now = self.ctx.arm.joint_state()[0]
        shoulder = (scene.base.position, scene.shoulder_radius(q_now))
        body, half = torso_zone(mouth, P, shoulder)
        cut = 2 * float(torso_zone(mouth, P)[1][1] - half[1])
        scene.add_box("user_zone:body", body, half)
        self.world.set("bowl", bowl)
        self.world.set("mouth", mouth)
        self.world.set("table_z", table_z)
        beside = f"; torso zone cut {cut * 100:.1f} cm short of the arm's shoulder" if cut else ""
        return SkillResult.success(f"table at z={table_z:.3f}, bowl r={bowl.radius:.3f}, user "
                                   f"zone r={r + P.user_clearance_m:.2f} m" + beside)
