"""What free-object perception reports: a horizontal support surface and an upright cylinder
or box standing on one, world frame, metres.  Registered as the value types
``SurfaceEstimate``, ``CylinderEstimate`` and ``BoxEstimate`` (entry-point group
``adl_exec.value_types``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

VALUE_TYPES: dict[str, str] = {
    "SurfaceEstimate": "a perceived horizontal surface: its top's rectangle and height "
                       "(skills.perception.free_object_types.SurfaceEstimate)",
    "CylinderEstimate": "a perceived upright cylinder (or open container) on a surface: base "
                        "centre, radius, height "
                        "(skills.perception.free_object_types.CylinderEstimate)",
    "BoxEstimate": "a perceived upright box on a surface: base centre, footprint rectangle, "
                   "height (skills.perception.free_object_types.BoxEstimate)",
}


def _r(v: np.ndarray, nd: int = 4) -> list[float]:
    return [round(float(x), nd) for x in np.asarray(v, float).ravel()]


@dataclass(frozen=True)
class SurfaceEstimate:
    """A horizontal surface seen from above: ``centre`` of its top rectangle (world, m; z =
    the top's height), ``u`` the rectangle's first side (horizontal unit), ``half`` its half
    sizes along ``u`` and along z x ``u`` (m), ``n_points`` plane points seen."""

    centre: np.ndarray
    u: np.ndarray
    half: tuple[float, float]
    n_points: int = 0

    @property
    def z(self) -> float:
        return float(self.centre[2])

    def contains(self, xy: np.ndarray, inset: float = 0.0) -> np.ndarray:
        """Which of the (N, 2) points lie over the rectangle shrunk by ``inset`` m."""
        d = np.asarray(xy, float).reshape(-1, 2) - self.centre[:2]
        u = self.u[:2] / np.linalg.norm(self.u[:2])
        v = np.array([-u[1], u[0]])
        return (np.abs(d @ u) <= self.half[0] - inset) & (np.abs(d @ v) <= self.half[1] - inset)

    def to_log(self) -> dict:
        return {"centre": _r(self.centre), "u": _r(self.u, 3),
                "half": [round(h, 4) for h in self.half], "n_points": self.n_points}


@dataclass(frozen=True)
class CylinderEstimate:
    """An upright cylinder: ``base`` the centre of its bottom on ``support`` (world, m),
    ``radius`` and ``height`` (m), the fit's RMS residual ``rms_m`` and the points used.
    ``open_top``: an open container (a bowl) -- the cylinder bounds it, ``radius`` is its
    rim's, and the camera sees into it below the rim."""

    base: np.ndarray
    radius: float
    height: float
    support: SurfaceEstimate
    rms_m: float = 0.0
    n_points: int = 0
    open_top: bool = False

    @property
    def centre(self) -> np.ndarray:
        """The middle of the cylinder's axis, world m."""
        return np.asarray(self.base, float) + np.array([0.0, 0.0, self.height / 2])

    def to_log(self) -> dict:
        return {"base": _r(self.base), "radius": round(self.radius, 4),
                "height": round(self.height, 4), "rms_mm": round(self.rms_m * 1000, 2),
                "n_points": self.n_points, "open_top": self.open_top,
                "support": self.support.to_log()}


@dataclass(frozen=True)
class BoxEstimate:
    """An upright box: ``base`` the centre of its bottom on ``support`` (world, m), ``u`` its
    footprint's first side (horizontal unit), ``half`` its half sizes along ``u`` and along
    z x ``u`` (m), ``height`` (m), the fit's RMS residual ``rms_m`` (its side points from the
    rectangle's edges) and the points used."""

    base: np.ndarray
    u: np.ndarray
    half: tuple[float, float]
    height: float
    support: SurfaceEstimate
    rms_m: float = 0.0
    n_points: int = 0
    open_top: bool = False        # a box is closed (the pick's rim grasp is for bowls)

    @property
    def radius(self) -> float:
        """The footprint's circumscribed radius, m (what keeps clear of it all round)."""
        return float(np.hypot(*self.half))

    @property
    def centre(self) -> np.ndarray:
        """The box's middle, world m."""
        return np.asarray(self.base, float) + np.array([0.0, 0.0, self.height / 2])

    @property
    def R_world_box(self) -> np.ndarray:
        """The box frame's axes in the world: x along ``u``, z up."""
        u = np.array([self.u[0], self.u[1], 0.0]) / np.linalg.norm(self.u[:2])
        return np.column_stack([u, np.cross([0.0, 0.0, 1.0], u), [0.0, 0.0, 1.0]])

    def to_log(self) -> dict:
        return {"base": _r(self.base), "u": _r(self.u, 3),
                "half": [round(h, 4) for h in self.half], "height": round(self.height, 4),
                "rms_mm": round(self.rms_m * 1000, 2), "n_points": self.n_points,
                "support": self.support.to_log()}
