"""Collision-checker benchmark: the three ways to check the Panda against the planning scene.

    python benchmarks/collision.py [--configs 2000]

(a) pybullet performCollisionDetection + getContactPoints (what the planner uses),
(b) pybullet getClosestPoints against each obstacle body,
(c) coal through pinocchio (computeCollisions on the same URDF's collision meshes).
Prints microseconds per check and how often each agrees with (a) on the same random
configurations, and writes benchmarks/results/collision.json.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import coal  # noqa: E402
import pinocchio as pin  # noqa: E402

from adl_exec.geometry import Pose  # noqa: E402
from skills.motion.kinematics import ARM_JOINTS, PANDA_URDF  # noqa: E402
from skills.motion.scene import PlanningScene  # noqa: E402

BASE = Pose(np.array([0.0, 0.0, 0.6]), np.array([0.0, 0.0, 0.0, 1.0]))
BOXES = {"door": ([0.6, 0.0, 1.05], [0.02, 0.4, 1.05]),
         "table": ([0.5, 0.3, 0.35], [0.2, 0.2, 0.35])}


def coal_checker():
    """pinocchio model + collision geometry of the arm, obstacles added as coal boxes."""
    full = pin.buildModelFromUrdf(PANDA_URDF)
    geom = pin.buildGeomFromUrdf(full, PANDA_URDF, pin.COLLISION,
                                 package_dirs=[os.path.dirname(PANDA_URDF)])
    lock = [full.getJointId(n) for n in full.names if n not in ARM_JOINTS and n != "universe"]
    model, geom = pin.buildReducedModel(full, geom, lock, pin.neutral(full))
    robot_geoms = list(range(len(geom.geometryObjects)))
    for name, (centre, half) in BOXES.items():
        placement = pin.SE3(np.eye(3), np.array(centre) - BASE.position)   # base frame
        obj = pin.GeometryObject(name, 0, 0, placement, coal.Box(*(2 * np.array(half))))
        gid = geom.addGeometryObject(obj)
        for r in robot_geoms:
            geom.addCollisionPair(pin.CollisionPair(r, gid))
    return model, model.createData(), geom, pin.GeometryData(geom)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", type=int, default=2000)
    args = ap.parse_args()
    scene = PlanningScene(BASE)
    for name, (centre, half) in BOXES.items():
        scene.add_box(name, Pose(np.array(centre), np.array([0, 0, 0, 1.0])), np.array(half))
    rng = np.random.default_rng(0)
    lo, hi = scene_limits()
    qs = rng.uniform(lo, hi, (args.configs, 7))

    def env_only(q: np.ndarray) -> bool:
        return any(c.other != "robot" for c in scene.collisions(q))

    t = time.perf_counter()
    a = [env_only(q) for q in qs]
    us_a = (time.perf_counter() - t) / len(qs) * 1e6
    t = time.perf_counter()
    b = [any(sd < 0 for _, sd, _, _ in scene.closest(q, frozenset(), 0.0)) for q in qs]
    us_b = (time.perf_counter() - t) / len(qs) * 1e6
    model, data, geom, gdata = coal_checker()
    t = time.perf_counter()
    c = [pin.computeCollisions(model, data, geom, gdata, q, True) for q in qs]
    us_c = (time.perf_counter() - t) / len(qs) * 1e6
    a, b, c = np.array(a), np.array(b), np.array(c)
    report = {
        "configs": len(qs), "in_collision_rate": round(float(a.mean()), 3),
        "pybullet_contacts_us": round(us_a, 1), "pybullet_closest_us": round(us_b, 1),
        "coal_pinocchio_us": round(us_c, 1),
        "closest_agrees_with_contacts": round(float((a == b).mean()), 4),
        "coal_agrees_with_contacts": round(float((a == c).mean()), 4),
    }
    for k, v in report.items():
        print(f"{k:32s} {v}")
    out = ROOT / "benchmarks" / "results" / "collision.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=1))
    return 0


def scene_limits() -> tuple[np.ndarray, np.ndarray]:
    full = pin.buildModelFromUrdf(PANDA_URDF)
    ids = [full.getJointId(n) for n in ARM_JOINTS]
    lo = np.array([full.lowerPositionLimit[full.joints[i].idx_q] for i in ids])
    hi = np.array([full.upperPositionLimit[full.joints[i].idx_q] for i in ids])
    return lo, hi


if __name__ == "__main__":
    raise SystemExit(main())
