"""Where the pushing hand goes on a hinged part's leaf and how it moves with it: the leaf's
frame at an opening, its free edge (estimated, seen, confirmed in the depth image), contact
poses of the closed fingertips on one of its faces, and the hand kept a gap from the leaf
about the hinge.  ``side`` +1 is the leaf's inner face (pushed further open), -1 its outer
face, the one with the handle (pushed closed).  World frame, metres and radians."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from adl_exec.geometry import rotation_about, unit
from skills.manipulation.scene import CLEARANCE, FACE_THICKNESS
from skills.perception.articulated_types import PartEstimate
from skills.perception.cloud import pixel_points, strided_pixels
from skills.perception.frame import Frame


@dataclass(frozen=True)
class PushParams:
    """The push's tuning (``skill_params: {isPushPossible: {...}}``); lengths in m."""

    insets_m: tuple[float, ...] = (0.05, 0.09)      # contact from the free edge, along the leaf
    heights: tuple[float, ...] = (0.9, 0.75, 0.5)   # contact height: share of the leaf's height
    tilts_deg: tuple[float, ...] = (45.0, 65.0)     # the fingers' angle from the leaf's normal
    leans_deg: tuple[float, ...] = (0.0, 45.0, 90.0)   # ... leaning down (0) to the hinge (90)
    tip_m: float = 0.01               # the closed fingertips beyond the tool frame
    gap_m: float = 0.03               # the fingertips start this far behind the leaf
    edge_margin_m: float = 0.04       # the planning scene's leaf reaches this far beyond the
    #                                   farther of the seen and the estimated free edge
    pre_m: float = 0.08               # the approach, back along the fingers
    beyond_deg: float = 3.0           # the hand ends this far past the goal (the leaf lags)
    min_open_deg: float = 15.0        # a leaf opened less leaves no room behind it
    close_beyond_deg: float = 1.5     # pushed closed: the hand ends this far past closed (the
    #                                   estimate's closed face may be a few deg off); at the
    #                                   stop the part resists and the reflex ends the push
    rolls_deg: tuple[float, ...] = (0.0, 180.0)     # the closed hand turned about its fingers
    close_tilts_deg: tuple[float, ...] = (30.0, 50.0, 70.0)   # closing: the fingers lean
    close_leans_deg: tuple[float, ...] = (90.0, 60.0)         # toward the hinge, as the hand
    #                                   turns less than the leaf they turn toward its free edge
    close_turn_shares: tuple[float, ...] = (0.3, 0.0)   # closing, the hand turns this share
    #                                   of the arc (fingertips push; the wrist has no room to
    #                                   turn ~80 deg with the leaf), the first that plans
    max_close_postures: int = 8       # closing: this many postures, each with both shares
    min_stroke_deg: float = 20.0      # no whole arc: a stroke at least this long, then again
    stroke_back_poses: int = 6        # a stroke ends this many arc poses short of the stop
    min_close_deg: float = 3.0        # a leaf open less than this is closed already
    stop_window_deg: float = 6.0      # contact this near the closed stop: the part is there
    withdraw_m: float = 0.06          # backing off the leaf afterwards
    min_withdraw_m: float = 0.03      # ... at least (trees/subtrees/push_open.yaml tries both)
    max_postures: int = 12            # the cheapest this many are tried with the whole arc
    reflex_n: float = 15.0            # N: the contact reflex while pushing
    force_error_rad: float = 0.05     # rad of tracking error: the part resists
    settle_s: float = 1.0             # s after the arc for the leaf to come to rest


def leaf_frame(part: PartEstimate) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The closed leaf's (n, e, v): its normal toward the robot, the direction in it from the
    hinge toward its free edge, and up."""
    n = unit(np.asarray(part.normal, float))
    u = unit(np.asarray(part.u, float))
    e = u if u @ (np.asarray(part.point, float) - part.joint_point) > 0 else -u
    v = unit(np.cross(n, u))
    return n, e, (v if v[2] >= 0 else -v)


def leaf_now(part: PartEstimate) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The leaf where it stands at its opening now: (centre, n, e, v) of ``leaf_frame``."""
    c, n, _ = part.face_now()
    R_q, _ = part.transform(part.q)
    _, e0, v0 = leaf_frame(part)
    return c, n, R_q @ e0, R_q @ v0


def estimated_edge(part: PartEstimate) -> float:
    """The free edge's distance (m) from the hinge line, by the estimate's face."""
    _, e, _ = leaf_frame(part)
    return float(e @ (np.asarray(part.point, float) - part.joint_point)) + 0.5 * part.width


def seen_edge(frame: Frame, part: PartEstimate, min_points: int = 80) -> float | None:
    """The free edge's distance (m) from the hinge line as the depth image shows the leaf now:
    the far end of the points on its plane.  A face the detector saw closed may have merged
    with the object's front beside it (a microwave's door and its panel: 9 cm too wide), and
    the push must go in behind the leaf, not beside it.  None when too little of it is seen."""
    c, n, e, v = leaf_now(part)
    P = pixel_points(frame, strided_pixels(frame, 2))
    along = (P - np.asarray(part.joint_point, float)) @ e
    on = ((np.abs((P - c) @ n) < 0.01) & (np.abs((P - c) @ v) < 0.5 * part.height - 0.02)
          & (along > 0.0) & (along < 1.3 * estimated_edge(part)))
    if np.count_nonzero(on) < min_points:
        return None
    return float(np.percentile(along[on], 99.0))


def with_edge(part: PartEstimate, edge_m: float) -> PartEstimate:
    """The estimate with its face's free edge ``edge_m`` from the hinge line (the hinge side
    kept): wider or narrower, its centre moved along the face by half the change."""
    _, e, _ = leaf_frame(part)
    grow = float(edge_m) - estimated_edge(part)
    return replace(part, width=max(part.width + grow, 0.05),
                   point=np.asarray(part.point, float) + e * 0.5 * grow)


def edge_confirmed(frame: Frame, part: PartEstimate, edge_m: float, beyond_m: float = 0.05,
                   shares: tuple[float, ...] = (0.25, 0.4, 0.55, 0.7)) -> bool:
    """Does the depth image show the leaf ending at ``edge_m`` from the hinge?  Just beyond it,
    on the leaf's plane at several heights, the camera must see something farther away (what
    stands behind the leaf), not nearer (an arm hiding the rest of the leaf) nor the leaf
    itself; at least half the heights must say so."""
    c, n, e, v = leaf_now(part)
    foot = np.asarray(part.joint_point, float)
    foot = foot + v * (v @ (c - foot)) + n * (n @ (c - foot))   # the hinge line at the centre
    T_cam_world = np.linalg.inv(frame.T_world_cam)
    H, W = frame.depth.shape
    behind = 0
    for share in shares:
        x = foot + e * (edge_m + beyond_m) + v * (share - 0.5) * part.height
        xc = T_cam_world[:3, :3] @ x + T_cam_world[:3, 3]
        if xc[2] <= 0.05:
            continue
        col = int(round(frame.K[0, 0] * xc[0] / xc[2] + frame.K[0, 2]))
        row = int(round(frame.K[1, 1] * xc[1] / xc[2] + frame.K[1, 2]))
        if 0 <= row < H and 0 <= col < W and np.isfinite(frame.depth[row, col]):
            behind += int(float(frame.depth[row, col]) > xc[2] + 0.02)
    return behind * 2 >= len(shares)


def contact_poses(part: PartEstimate, p: PushParams, q: float, edge_m: float | None = None,
                  side: int = 1) -> list[tuple[np.ndarray, np.ndarray]]:
    """(TCP pose 4x4, approach) candidates with the fingertips on the leaf at opening ``q``
    (rad), world frame: on its inner face (``side`` +1) or its outer face (-1), the free edge
    ``edge_m`` from the hinge line (default: the estimate's).  The fingers point into the
    leaf, the way the push moves it."""
    n, e, v = leaf_frame(part)
    R_q, t_q = part.transform(q)
    centre = np.asarray(part.point, float)
    from_hinge = float(e @ (centre - part.joint_point))
    edge = estimated_edge(part) if edge_m is None else float(edge_m)
    skin = FACE_THICKNESS + CLEARANCE if side > 0 else -CLEARANCE   # the face, as modelled
    out = []
    for inset in p.insets_m:
        for share in p.heights:
            point = (centre + e * (edge - inset - from_hinge)
                     + v * (share - 0.5) * part.height - n * skin)
            tilts, leans = ((p.tilts_deg, p.leans_deg) if side > 0
                            else (p.close_tilts_deg, p.close_leans_deg))
            for tilt in np.radians(tilts):
                for lean in np.radians(leans):
                    w = np.cos(lean) * -v + np.sin(lean) * -e
                    z = unit(np.cos(tilt) * side * n + np.sin(tilt) * w)
                    y0 = unit(np.cross(z, n))
                    for roll in np.radians(p.rolls_deg):
                        y = rotation_about(z, roll) @ y0
                        T = np.eye(4)
                        T[:3, :3] = R_q @ np.column_stack([np.cross(y, z), y, z])
                        T[:3, 3] = R_q @ (point - z * p.tip_m) + t_q
                        out.append((T, T[:3, 2].copy()))
    return out


def hinge_radius(part: PartEstimate, x: np.ndarray) -> float:
    """How far (m) the point ``x`` is from the part's hinge line."""
    return float(np.linalg.norm(np.cross(unit(np.asarray(part.joint_axis, float)),
                                         np.asarray(x, float) - part.joint_point)))


def lag_angle(part: PartEstimate, T: np.ndarray, gap_m: float, side: int = 1) -> float:
    """The angle (rad) about the hinge that puts the hand at ``T`` ``gap_m`` off the leaf, on
    its ``side`` (+1 behind it, toward smaller openings; -1 in front of it); signed so that
    the hand's opening is the leaf's minus it."""
    return side * gap_m / max(hinge_radius(part, T[:3, 3]), 0.05)


def lag_pose(part: PartEstimate, T: np.ndarray, angle: float) -> np.ndarray:
    """``T`` turned about the part's hinge by ``angle`` (rad; negative: behind the leaf)."""
    R = rotation_about(unit(np.asarray(part.joint_axis, float)), angle)
    c = np.asarray(part.joint_point, float)
    out = T.copy()
    out[:3, :3] = R @ T[:3, :3]
    out[:3, 3] = R @ (T[:3, 3] - c) + c
    return out
