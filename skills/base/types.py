"""The value types of the mobile-base skills (entry-point group ``adl_exec.value_types``)."""

from __future__ import annotations

VALUE_TYPES: dict[str, str] = {
    "BasePose": "where a mobile base stands: x, y (world, m) and yaw (rad) "
                "(adl_exec.interfaces.PlanarPose)",
}
