"""``adl-exec robots``: the built-in robot descriptions with their DoF, reach and gripper."""

from __future__ import annotations

import json

from skills.robots import builtin_names, load
from skills.robots.measure import reach


def rows() -> list[dict[str, object]]:
    """One summary per built-in description (reach measured on its model, m)."""
    out = []
    for name in builtin_names():
        d = load(name)
        out.append(d.summary(reach(d.urdf, d.arm_joints, d.tool_frame, d.lower, d.upper)))
    return out


def cmd_robots(as_json: bool = False) -> int:
    """Print the descriptions; a world names one in its robot entity (or a .urdf path)."""
    table = rows()
    if as_json:
        for row in table:
            print(json.dumps(row))
        return 0
    print(f"{'name':14s} {'DoF':>3s} {'reach':>7s}  gripper")
    for r in table:
        print(f"{r['name']!s:14s} {r['dof']!s:>3s} {r['reach_m']!s:>5s} m  {r['gripper']}")
    print("\nor a .urdf path (relative to the world's folder) as the robot entity's description")
    return 0
