"""The bowl as the planner sees it: a prior on a cereal bowl's inside from its perceived rim
circle and the table it stands on, and how high the held spoon's handle must be to clear it.

The prior: a round-bottomed bowl whose flat floor (``bottom_m`` over the table) spans
``floor_fraction`` of the rim radius, its wall widening linearly toward the rim -- which lies
inside any convex (bulging) real wall.  In the planning scene the bowl is hollow, so the tray
may go inside while the neck and handle must clear the wall and rim.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from adl_exec.geometry import Pose
from skills.spoon_model import (
    HANDLE_RISE,
    NOMINAL_HANDLE_LENGTH,
    SCOOP_LEN,
    SCOOP_PLATE,
    SCOOP_WALL,
)


@dataclass(frozen=True)
class BowlPrior:
    """A cereal bowl's inside, not perceived: floor share of the rim radius, wall thickness
    (m) and the floor's height over the table (m)."""

    floor_fraction: float = 0.45
    wall_m: float = 0.006
    bottom_m: float = 0.006
    unseen_floor_depth_m: float = 0.05   # floor this far under the rim with no table seen


@dataclass(frozen=True)
class HandleClearance:
    """How the held spoon's neck and handle clear the bowl: the spoon may sit
    ``axial_uncertainty_m`` off along its axis in the hand (it slides while the fingers
    close); the handle's underside is ``half_thickness_m`` below its axis; neck and handle
    keep ``margin_m`` from the wall and rim."""

    axial_uncertainty_m: float = 0.012
    half_thickness_m: float = 0.004
    margin_m: float = 0.006
    tray_margin_m: float | None = None   # the tray's underside from the floor and wall
    #   (None: ``margin_m``); a scoop lowers it to slide the front edge under the food


def bowl_wall_radius(R: float, depth: float, height: float,
                     prior: BowlPrior = BowlPrior()) -> float:
    """The prior wall's radius (m) at ``height`` over the floor of a bowl of rim radius ``R``
    and inner ``depth`` (m)."""
    f = float(np.clip(height / max(depth, 1e-3), 0.0, 1.0))
    return R * (prior.floor_fraction + (1.0 - prior.floor_fraction) * f)


def bowl_floor(table_z: float | None, bowl: Any, prior: BowlPrior = BowlPrior()) -> float:
    """The bowl's inside floor height (m): ``bottom_m`` over the perceived table, else (no
    table seen) ``unseen_floor_depth_m`` under the rim."""
    if table_z is None:
        return float(bowl.centre[2]) - prior.unseen_floor_depth_m
    return float(table_z) + prior.bottom_m


TRAY_POINTS = 12     # the first rows of handle_points are on the tray


def handle_points(clearance: HandleClearance = HandleClearance(),
                  handle_length: float = NOMINAL_HANDLE_LENGTH) -> np.ndarray:
    """Spoon-frame points (N, 3, m) on the underside of the tray, neck and handle: what must
    stay above the bowl's floor, wall and rim while the tray is inside the bowl."""
    x0 = SCOOP_LEN / 2 + SCOOP_WALL
    xs = np.linspace(x0, x0 + handle_length, 24)
    handle = np.column_stack([xs, np.zeros_like(xs),
                              np.full_like(xs, HANDLE_RISE - clearance.half_thickness_m)])
    xt = np.linspace(-x0, x0, TRAY_POINTS)  # the tray's underside: it may not scrape the bowl
    tray = np.column_stack([xt, np.zeros_like(xt), np.full_like(xt, -SCOOP_PLATE)])
    return np.vstack([tray, handle])


def clear_handle(T: np.ndarray, centre: np.ndarray, R: float, floor: float,
                 prior: BowlPrior = BowlPrior(),
                 clearance: HandleClearance = HandleClearance()) -> np.ndarray:
    """Spoon frame ``T`` raised just enough that its neck and handle clear the bowl prior's
    wall and rim by ``clearance.margin_m``, for the spoon anywhere within the axial
    uncertainty along its axis in the hand."""
    depth = centre[2] - floor
    r0 = bowl_wall_radius(R, depth, 0.0, prior)
    need = 0.0
    pts0 = handle_points(clearance)
    margin = np.full(len(pts0), clearance.margin_m)
    if clearance.tray_margin_m is not None:
        margin[:TRAY_POINTS] = clearance.tray_margin_m
    u = clearance.axial_uncertainty_m
    for shift in (-u, 0.0, u):
        pts = (T[:3, :3] @ (pts0 + [shift, 0.0, 0.0]).T).T + T[:3, 3]
        rho = np.linalg.norm(pts[:, :2] - centre[:2], axis=1)
        wall = depth * np.clip((rho - r0) / (R - r0), 0.0, 1.0)
        near = rho < R + prior.wall_m + margin
        if near.any():
            need = max(need, float(np.max(floor + wall[near] + margin[near]
                                          - pts[near, 2])))
    out = T.copy()
    out[2, 3] += max(need, 0.0)
    return out


def add_bowl_prior(scene: Any, rim_centre: np.ndarray, R: float, table_z: float,
                   prior: BowlPrior = BowlPrior(), n_walls: int = 16) -> None:
    """The hollow planning bowl: a floor cylinder and ``n_walls`` tilted boxes inside the
    real (bulging) wall, following the prior."""
    floor = table_z + prior.bottom_m
    depth = rim_centre[2] - floor
    r0 = bowl_wall_radius(R, depth, 0.0, prior)
    scene.add_cylinder("bowl:floor", Pose(np.array([rim_centre[0], rim_centre[1],
                                                    (table_z + floor) / 2]),
                                          np.array([0, 0, 0, 1.0])), r0 + 0.004, prior.bottom_m)
    slope = np.arctan2(depth, R - r0)
    length = float(np.hypot(depth, R - r0))
    half = np.array([length / 2, np.pi * R / n_walls * 1.1, prior.wall_m / 2])
    for k in range(n_walls):
        a = 2 * np.pi * k / n_walls
        radial = np.array([np.cos(a), np.sin(a), 0.0])
        along = np.cos(slope) * radial + np.array([0.0, 0.0, np.sin(slope)])
        tangent = np.array([-np.sin(a), np.cos(a), 0.0])
        normal = np.cross(along, tangent)             # inward-up: the wall is outside it
        mid = rim_centre + radial * (r0 + R) / 2 + np.array([0, 0, (floor - rim_centre[2]) / 2])
        T = np.eye(4)
        T[:3, :3] = np.column_stack([along, tangent, normal])
        T[:3, 3] = mid - normal * prior.wall_m / 2
        scene.add_box(f"bowl:wall{k}", Pose.from_matrix(T), half)
