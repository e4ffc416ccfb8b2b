"""Collision-checker benchmark: the pybullet planning scene vs the coal scene, per check.

    python benchmarks/collision.py [--configs 1000] [--problems DIR]

On the first problem of each MotionBenchMaker scenario (benchmarks/mbm_problems.py), the Panda
at seeded random configurations within its joint limits is checked by
``PlanningScene.is_free`` (pybullet: contact pass + getContactPoints, a distance query for the
exact margin) and ``CoalScene.is_free`` (coal through pinocchio, skills/motion/coal_scene.py),
with no margin (what plain OMPL plans with) and with the free-motion margin of 1 cm
(``exact_margin``, what our planner seeds with).  Prints and writes to
benchmarks/results/collision.json the microseconds per check (median over the scenarios),
the share of configurations in collision and how often the two agree.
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

from benchmarks.mbm_planners import ORIGIN, fill_scene  # noqa: E402
from benchmarks.mbm_problems import load_problems  # noqa: E402
from skills.motion.coal_scene import CoalScene  # noqa: E402
from skills.motion.scene import PlanningScene  # noqa: E402
from skills.motion.service import FREE_MARGIN  # noqa: E402
from skills.robots import load  # noqa: E402

DEFAULT_PROBLEMS = ROOT.parent / "shared" / "benchmarks" / "mbm_panda"
SETTINGS = {"no_margin": (0.0, False), "margin_1cm_exact": (FREE_MARGIN, True)}


def time_checks(scene: PlanningScene | CoalScene, qs: np.ndarray, margin: float,
                exact: bool) -> tuple[np.ndarray, float]:
    """Verdicts (free) and microseconds per ``is_free`` call."""
    scene.is_free(qs[0], frozenset(), margin, exact)         # builds what a first call builds
    t0 = time.perf_counter()
    free = np.array([scene.is_free(q, frozenset(), margin, exact) for q in qs])
    return free, (time.perf_counter() - t0) / len(qs) * 1e6


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--configs", type=int, default=1000)
    ap.add_argument("--problems", default=str(DEFAULT_PROBLEMS))
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "collision.json"))
    args = ap.parse_args(argv)
    problems = load_problems(Path(args.problems), 1)
    pb, cs = PlanningScene(ORIGIN), CoalScene(ORIGIN)
    rng, panda = np.random.default_rng(0), load("franka_panda")
    rows = []
    for pr in problems:
        fill_scene(pb, pr.primitives)
        fill_scene(cs, pr.primitives)
        qs = rng.uniform(panda.lower, panda.upper, (args.configs, panda.dof))
        row: dict = {"scenario": pr.scenario, "obstacles": len(pr.primitives)}
        for key, (margin, exact) in SETTINGS.items():
            a, us_pb = time_checks(pb, qs, margin, exact)
            b, us_coal = time_checks(cs, qs, margin, exact)
            row[key] = {"pybullet_us": round(us_pb, 1), "coal_us": round(us_coal, 1),
                        "in_collision": round(float(1 - a.mean()), 3),
                        "agreement": round(float((a == b).mean()), 4)}
        rows.append(row)
        print(json.dumps(row))
    pb.close()
    summary = {key: {stat: round(float(np.median([r[key][stat] for r in rows])), 4 if
                                 stat == "agreement" else 1)
                     for stat in ("pybullet_us", "coal_us", "agreement")}
               for key in SETTINGS}
    report = {"configs_per_scenario": args.configs, "median_over_scenarios": summary,
              "scenarios": rows, "load_average_1_5_15": [round(x, 2) for x in os.getloadavg()],
              "command": "python benchmarks/collision.py " + " ".join(
                  sys.argv[1:] if argv is None else argv)}
    for key, s in summary.items():
        print(f"{key:18s} pybullet {s['pybullet_us']:7.1f} us  coal {s['coal_us']:7.1f} us  "
              f"agreement {s['agreement']:.4f}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
