"""Scoop strategies on a bowl of food, without the arm: the spoon is driven along the scoop's
spoon frames (``skills.feeding.scoop.scoop_spoon_frames``) by a stiff constraint, so hundreds
of scoops cost minutes, not hours.  Evaluator side: it counts pieces with the simulator's truth.

    .venv/bin/python benchmarks/scoop_bench.py --seeds 0-9 --scoops 6 \
        --variant base='{}' --variant deep='{"dip_edge_m": 0.002}'

Per seed: the world's table, bowl, spoon and food are built as ``adl-exec run`` builds them
(the other entities are left out), then ``--scoops`` scoops in a row, each from the spoon's
rest in the bowl, lifting above the rim, counting the pieces in the scoop (the bite scorer's
``on_spoon``), taking them away (eaten), and lowering the spoon to where the task's spoon
waits between bites (``descent_goal``: level, at the rim, over the rest), where the next scoop
starts.  The scoop
directions follow ``scoop_order`` on the true food positions (the skill reads them from the
camera's depth points; here the truth stands in, so the bench measures the scoop's mechanics,
not the perception).  The spoon moves at ``--speed`` m/s and ``--turn`` deg/s (the arm's scoop,
at 10% of the joint limits, takes ~7-9 s; here about as long).

Prints per variant and scoop number: pieces in the scoop (min / median / mean), the share of
scoops with >= 3 pieces, pieces spilled out of the bowl; writes ``--out`` (JSON).  A scoop
that cannot be built (an exception in the frames) is a recorded failure, not a crash.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
from seed_run import parse_seeds

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

KEEP = ("table", "bowl", "spoon", "food")



def build(world_path: Path, seed: int) -> SimpleNamespace:
    """The world's table, bowl, spoon and food in a fresh DIRECT client."""
    import pybullet as p
    import pybullet_data
    import yaml

    from adl_exec.worlds.kinds import world_kind
    from skills.sim.kinds.base import BuildContext
    from skills.sim.objects import AssetDir

    world = yaml.safe_load(world_path.read_text())
    physics = world.get("physics", {}) or {}
    dt = 1.0 / float(physics.get("rate_hz", 240))
    client = p.connect(p.DIRECT)
    p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
    p.setGravity(0, 0, float(physics.get("gravity", -9.81)), physicsClientId=client)
    p.setTimeStep(dt, physicsClientId=client)
    if "solver_iterations" in physics:
        p.setPhysicsEngineParameter(numSolverIterations=int(physics["solver_iterations"]),
                                    physicsClientId=client)
    p.loadURDF("plane.urdf", physicsClientId=client)
    ctx = BuildContext(client, np.random.default_rng(seed), dt, {}, AssetDir(), world_path.parent)
    for raw in world["entities"]:
        if raw["kind"] not in KEEP:
            continue
        kind = world_kind(raw["kind"])
        entity = kind.builder()(kind.schema.model_validate(raw), ctx)
        ctx.entities[entity.name] = entity
        for _ in range(int(float(raw.get("settle_s", 0.0)) / dt)):
            p.stepSimulation(physicsClientId=client)
    of = {e.kind: e for e in ctx.entities.values()}
    return SimpleNamespace(client=client, dt=dt, bowl=of["bowl"], spoon=of["spoon"],
                           food=of["food"], table=of["table"])


class Driver:
    """Moves the spoon along spoon frames with a fixed constraint (max force like the grip's)."""

    def __init__(self, w: SimpleNamespace, speed: float, turn_deg: float) -> None:
        import pybullet as p

        self.p, self.w, self.speed, self.turn = p, w, speed, np.radians(turn_deg)
        pos, q = p.getBasePositionAndOrientation(w.spoon.body, physicsClientId=w.client)
        self.cid = p.createConstraint(w.spoon.body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0],
                                      [0, 0, 0], pos, childFrameOrientation=q,
                                      physicsClientId=w.client)
        p.changeConstraint(self.cid, maxForce=300.0, physicsClientId=w.client)

    def _set(self, T: np.ndarray) -> None:
        from scipy.spatial.transform import Rotation

        q = Rotation.from_matrix(T[:3, :3]).as_quat()
        self.p.changeConstraint(self.cid, T[:3, 3].tolist(), q.tolist(), maxForce=300.0,
                                physicsClientId=self.w.client)

    def follow(self, frames: list[np.ndarray], hold_s: float = 0.3) -> None:
        """Along ``frames`` (straight lines, slerped turns) at the driver's speeds, then hold."""
        from scipy.spatial.transform import Rotation, Slerp

        from adl_exec.geometry import angle_between_rotations

        for A, B in zip(frames[:-1], frames[1:], strict=True):
            d = float(np.linalg.norm(B[:3, 3] - A[:3, 3]))
            a = float(angle_between_rotations(A[:3, :3], B[:3, :3]))
            n = max(1, int(round(max(d / self.speed, a / self.turn) / self.w.dt)))
            slerp = Slerp([0.0, 1.0], Rotation.from_matrix([A[:3, :3], B[:3, :3]]))
            for k in range(1, n + 1):
                s = k / n
                T = np.eye(4)
                T[:3, :3] = slerp(s).as_matrix()
                T[:3, 3] = A[:3, 3] + s * (B[:3, 3] - A[:3, 3])
                self._set(T)
                self.p.stepSimulation(physicsClientId=self.w.client)
        for _ in range(int(hold_s / self.w.dt)):
            self.p.stepSimulation(physicsClientId=self.w.client)


def _interp(A: np.ndarray, B: np.ndarray, n: int) -> list[np.ndarray]:
    from skills.feeding.frames import spoon_poses

    return spoon_poses(A, B, step=max(float(np.linalg.norm(B[:3, 3] - A[:3, 3])) / n, 1e-6))


def run_seed(world: Path, seed: int, scoops: int, variants: dict[str, dict[str, Any]],
             speed: float, turn: float) -> dict[str, Any]:
    """Every variant on its own fresh build of the seed's bowl (same draws)."""
    from skills.feeding.scoop import (
        ScoopParams,
        for_located,
        for_scoop,
        scoop_order,
        scoop_spoon_frames,
    )
    from skills.feeding.traceback import descent_goal
    from skills.sim.feeding import on_spoon

    out: dict[str, Any] = {"seed": seed}
    for name, overrides in variants.items():
        import pybullet as p

        kw = dict(overrides)
        if "yaws_deg" in kw:
            kw["yaws_deg"] = tuple(kw["yaws_deg"])
        for nested in ("clearance", "bowl"):       # {"clearance": {"margin_m": 0.002}}
            if isinstance(kw.get(nested), dict):
                kw[nested] = dataclasses.replace(getattr(ScoopParams(), nested), **kw[nested])
        P = dataclasses.replace(ScoopParams(), **kw)
        w = build(world, seed)
        try:
            bowl = SimpleNamespace(centre=w.bowl.centre + [0, 0, w.bowl.height],
                                   radius=w.bowl.radius)
            floor = float(w.table.top_z) + P.bowl.bottom_m
            margin, P = for_located(P, True)      # as once the camera located the spoon
            drive = Driver(w, speed, turn)
            S_rest = w.spoon.frame()
            history: list[float] = []
            rows = []
            for k in range(scoops):
                pts = w.food.positions()
                inb = w.bowl.contains(pts) & w.food.not_eaten()
                before = int(inb.sum())
                x = S_rest[:3, 0]
                u_rest = np.array([x[0], x[1], 0.0]) / np.linalg.norm(x[:2])
                Pk = for_scoop(P, k)
                order, _ = scoop_order(pts[inb], bowl, u_rest, len(history), history[-2:], Pk)
                yaw = order[0]
                (unstick, scoop), lifted = scoop_spoon_frames(S_rest, bowl, floor,
                                                              np.radians(yaw), margin, Pk)
                drive.follow(unstick + scoop, hold_s=0.5)
                got = on_spoon(w.spoon, w.food)
                n_got = int(got.sum())
                pts = w.food.positions()
                left = int((w.bowl.contains(pts) & w.food.not_eaten() & ~got).sum())
                spilled = before - n_got - left
                w.food.eat([b for b, m in zip(w.food.bodies, got, strict=True) if m])
                history.append(yaw)
                wait = descent_goal(S_rest, bowl, floor)   # where the task's spoon waits
                above = wait.copy()
                above[2, 3] = lifted[2, 3]
                drive.follow(_interp(lifted, above, 10) + _interp(above, wait, 20), 0.5)
                S_rest = wait
                rows.append({"scoop": k + 1, "in_bowl": before, "got": n_got,
                             "spilled": max(spilled, 0), "yaw": yaw})
            out[name] = rows
        except Exception as exc:      # a failed measurement is a recorded failure
            out[name] = {"error": f"{type(exc).__name__}: {exc}"}
        finally:
            p.disconnect(w.client)
    return out


def summarise(results: list[dict[str, Any]], variants: list[str], scoops: int) -> str:
    lines = ["| variant | scoop | n | pieces min/median/mean | >=3 | spilled |",
             "|---|---:|---:|---|---:|---:|"]
    for v in variants:
        for k in range(scoops):
            got = [r[v][k]["got"] for r in results if isinstance(r.get(v), list)
                   and len(r[v]) > k]
            sp = [r[v][k]["spilled"] for r in results if isinstance(r.get(v), list)
                  and len(r[v]) > k]
            if not got:
                continue
            lines.append(f"| {v} | {k + 1} | {len(got)} | {min(got)} / "
                         f"{statistics.median(got):g} / {statistics.mean(got):.1f} | "
                         f"{sum(g >= 3 for g in got)}/{len(got)} | {sum(sp)} |")
        errs = [r["seed"] for r in results if isinstance(r.get(v), dict)]
        if errs:
            lines.append(f"| {v} | failed seeds: {errs} | | | | |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--world", type=Path, default=ROOT / "worlds" / "feeding.yaml")
    ap.add_argument("--seeds", default="0-9")
    ap.add_argument("--scoops", type=int, default=6)
    ap.add_argument("--variant", action="append", default=[],
                    help="NAME=JSON of ScoopParams overrides (repeatable); default base={}")
    ap.add_argument("--speed", type=float, default=0.03, help="m/s of the scoop centre")
    ap.add_argument("--turn", type=float, default=20.0, help="deg/s of the spoon's turn")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" /
                    "scoop_bench.json")
    a = ap.parse_args(argv)
    variants = {}
    for v in a.variant or ["base={}"]:
        name, _, js = v.partition("=")
        variants[name] = json.loads(js or "{}")
    results = []
    t0 = time.perf_counter()
    seeds = parse_seeds(a.seeds)
    for i, s in enumerate(seeds):
        r = run_seed(a.world, s, a.scoops, variants, a.speed, a.turn)
        results.append(r)
        got = {v: [x["got"] for x in r[v]] if isinstance(r[v], list) else r[v] for v in variants}
        print(f"[{i + 1}/{len(seeds)}] seed {s}: {got}  ({time.perf_counter() - t0:.0f} s)",
              flush=True)
        a.out.parent.mkdir(parents=True, exist_ok=True)
        a.out.write_text(json.dumps({"world": str(a.world), "seeds": seeds, "variants": variants,
                                     "complete": i + 1 == len(seeds), "results": results},
                                    indent=1))
    print(summarise(results, list(variants), a.scoops))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
