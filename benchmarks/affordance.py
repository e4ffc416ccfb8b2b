"""The affordance memory against the hand-written generic skills (issue 17).

For each task (open drawer, close drawer, open cabinet, open microwave) and each seed (a new
object instance: the seed draws sizes, handle types, hinge sides, friction and poses; the
shipped memory was recorded from seeds 1000+), four methods, each a fresh ``adl-exec run``:

* ``pipeline``      -- trees/affordance/*: retrieval (language, image, IMD), transfer, lifting;
* ``generic``       -- trees/*: the generic detector and its joint rule of thumb (issue 16);
* ``random``        -- the pipeline with a random demonstration of the task
                       (``--tune retrieveAffordance.mode=random``);
* ``no_geometric``  -- the pipeline without the IMD stage (``mode=semantic``).

A trial succeeds when the run does and its measures say the task's part was opened (>= 75 %
of a drawer's travel, >= 60 deg of a door) or closed, and it is the part the task names.
Transfer error against the evaluator's truth (``measures.handles_start``: the handle's grip
centre and the direction it leaves in when its part opens): the contact in mm, the lifted
direction in deg.  A pick (pick_mug, pick_bottle: trees/pick_<obj>.yaml against
trees/affordance/pick_<obj>.yaml) succeeds when the run does and the object was lifted >= 5 cm
while held (``<obj>_max_lift_m``) and stands upright back within 3 cm of where it started
(``<obj>_start_m``), released, nothing knocked over; its truth is the object's axis at the
grasped share of its true height (``<obj>_start_m``, ``<obj>_size_m``): the contact
affordanceGrasp transferred (which decides the grasp) in mm, and the image-transferred contact
of retrieveAffordance (``image_contact_mm``, logged only), the lift's direction against
straight up.  A bowl (pick_bowl: trees/pick_bowl.yaml against trees/affordance/pick_bowl.yaml)
is pinched by its rim: affordanceRimGrasp's pinch point against the true rim at the pinch's
azimuth and depth.

    python benchmarks/affordance.py --seeds 0-19 --workers 2 [--tasks open_drawer,...]
        [--methods pipeline,generic] [--memory DIR] [--results FILE]

A run that crashes is a recorded failure; results are written after every trial.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
from seed_run import ROOT, parse_seeds, run_seed
from tasks import commit, judge

from adl_exec.geometry import angle_deg

TASKS = {
    "open_drawer": {"world": "worlds/drawer.yaml", "part": "top_drawer", "handle": "top_pull",
                    "generic": "trees/open_drawer.yaml",
                    "memory": "trees/affordance/open_drawer.yaml", "close": False},
    "close_drawer": {"world": "worlds/drawer_open.yaml", "part": "top_drawer",
                     "handle": "top_pull", "generic": "trees/close_drawer.yaml",
                     "memory": "trees/affordance/close_drawer.yaml", "close": True},
    "open_cabinet": {"world": "worlds/cabinet.yaml", "part": "door", "handle": "pull",
                     "generic": "trees/open_cabinet.yaml",
                     "memory": "trees/affordance/open_cabinet.yaml", "close": False},
    "open_microwave": {"world": "worlds/microwave.yaml", "part": "door", "handle": "pull",
                       "generic": "trees/open_microwave.yaml",
                       "memory": "trees/affordance/open_microwave.yaml", "close": False},
    "pick_mug": {"world": "worlds/shelf.yaml", "pick": "mug", "generic": "trees/pick_mug.yaml",
                 "memory": "trees/affordance/pick_mug.yaml", "close": False},
    "pick_bottle": {"world": "worlds/shelf.yaml", "pick": "bottle",
                    "generic": "trees/pick_bottle.yaml",
                    "memory": "trees/affordance/pick_bottle.yaml", "close": False},
    "pick_bowl": {"world": "worlds/shelf_bowl.yaml", "pick": "bowl",
                  "generic": "trees/pick_bowl.yaml",
                  "memory": "trees/affordance/pick_bowl.yaml", "close": False},
}
NOT_RUN: dict[str, str] = {}       # tasks listed but not run, with why
LIFTED_M, BACK_M, UPRIGHT_DEG = 0.05, 0.03, 10.0   # a pick: lifted, put back, upright
METHODS = {"pipeline": ("memory", ()), "generic": ("generic", ()),
           "random": ("memory", ("--tune", "retrieveAffordance.mode=random")),
           "no_geometric": ("memory", ("--tune", "retrieveAffordance.mode=semantic"))}


def _first_successes(events: Path) -> dict[str, dict]:
    """The info of each skill's first successful call in a run's log (one read)."""
    out: dict[str, dict] = {}
    try:
        for line in events.read_text().splitlines():
            e = json.loads(line)
            if e.get("kind") == "skill_call" and e.get("status") == "success":
                out.setdefault(str(e.get("skill")), e.get("info") or {})
    except (OSError, ValueError):
        pass
    return out


def _retrieval(infos: dict[str, dict]) -> dict | None:
    """The first successful retrieval's affordance and timings (for a part:
    retrieveAffordance; for a free object: retrieveObjectAffordance)."""
    info = infos.get("retrieveAffordance") or infos.get("retrieveObjectAffordance")
    return None if info is None else info.get("affordance")


def picked_failure(summary: dict, name: str) -> str:
    """'' when a pick trial's measures say the object was lifted while held and put back
    upright where it stood, released, nothing knocked over; else why not.  ``name``: the
    picked object's (its ``<name>_position_m`` measure)."""
    if not summary.get("success"):
        return summary.get("reason") or summary.get("outcome", "failed")
    if summary.get("outcome") == "unsafe":
        hits = (summary.get("safety") or {}).get("violations") or []
        return "unsafe: " + (hits[0] if hits else "a safety violation")
    m = summary.get("measures") or {}
    keys = [f"{name}_{k}" for k in ("max_lift_m", "start_m", "position_m", "tilt_deg",
                                    "released")]
    if any(k not in m for k in keys):
        return f"no pick measures ({', '.join(k for k in keys if k not in m)}) in the summary"
    bad = []
    lift = float(m[f"{name}_max_lift_m"])
    if lift < LIFTED_M:
        bad.append(f"lifted {lift * 100:.1f} cm while held (< {LIFTED_M * 100:.0f})")
    off = float(np.linalg.norm(np.subtract(m[f"{name}_position_m"], m[f"{name}_start_m"])[:2]))
    if off > BACK_M:
        bad.append(f"put down {off * 100:.1f} cm from where it stood (> {BACK_M * 100:.0f})")
    tilt = float(m[f"{name}_tilt_deg"])
    if tilt > UPRIGHT_DEG:
        bad.append(f"tilted {tilt:.1f} deg (> {UPRIGHT_DEG:.0f})")
    if not m[f"{name}_released"]:
        bad.append("not released")
    knocked = [n for n in m.get("knocked_over") or [] if n != name]
    tilted = [k[:-len("_tilt_deg")] for k, v in m.items() if k.endswith("_tilt_deg")
              and k != f"{name}_tilt_deg" and float(v) > 30.0]
    if knocked or tilted:
        bad.append(f"knocked over: {', '.join(sorted(set(knocked + tilted)))}")
    return "; ".join(bad)


def pick_errors(m: dict, name: str, aff: dict | None, grasp: dict | None) -> dict:
    """A pick's transfer errors against the truth: the object's axis (``<name>_start_m``) at
    the grasped share of its true height (``<name>_size_m``)."""
    start, size = m.get(f"{name}_start_m"), m.get(f"{name}_size_m")
    if grasp is None or start is None or size is None:
        return {}
    truth = np.asarray(start, float) + np.array([0.0, 0.0, float(grasp["share"]) * size[1]])
    if "azimuth_world_deg" in grasp:         # a rim pinch: on the true rim at its azimuth
        az = np.radians(float(grasp["azimuth_world_deg"]))
        truth = truth + float(size[0]) * np.array([np.cos(az), np.sin(az), 0.0])
    out = {"contact_mm": round(1e3 * float(np.linalg.norm(
        np.asarray(grasp["contact_world"], float) - truth)), 1),
        "share": grasp["share"]}
    if aff is not None:
        out["image_contact_mm"] = round(1e3 * float(np.linalg.norm(
            np.asarray(aff["contact_world"], float) - truth)), 1)
        out["direction_deg"] = round(angle_deg(np.asarray(aff["direction_world"], float),
                                                np.array([0.0, 0.0, 1.0])), 1)
    return out


def score(task: str, summary: dict, events: Path) -> dict:
    """One trial: success, why not, and the transfer's errors against the evaluator's truth."""
    spec = TASKS[task]
    m = summary.get("measures") or {}
    if "task" not in summary:
        why = summary.get("reason", "crash")
    elif spec.get("pick"):
        why = picked_failure(summary, spec["pick"])
    else:
        why = judge(summary)
        fractions = m.get("travel_fraction") or {}
        if not why and not spec["close"] and fractions and \
                max(fractions, key=lambda n: fractions[n]) != spec["part"]:
            why = f"opened {max(fractions, key=lambda n: fractions[n])}, not {spec['part']}"
    out: dict = {"seed": summary.get("seed"), "success": not why, "why": why[:160],
                 "sim_s": summary.get("sim_s"), "wall_s": summary.get("wall_s")}
    infos = _first_successes(events)
    aff = _retrieval(infos)
    if aff is not None:
        out["demo"] = aff.get("demo_id")
        scores = aff.get("scores") or {}
        out["retrieval_ms"] = sum(float(scores.get(k, 0.0)) for k in
                                  ("segment_ms", "retrieve_ms", "transfer_ms"))
    if spec.get("pick"):
        return {**out, **pick_errors(m, spec["pick"], aff, infos.get("affordanceGrasp")
                                          or infos.get("affordanceRimGrasp"))}
    truth = (m.get("handles_start") or {}).get(spec["handle"])
    if aff is not None and truth is not None:
        c = np.asarray(aff["contact_world"], float)
        d = np.asarray(aff["direction_world"], float)
        sense = -1.0 if spec["close"] else 1.0
        out["contact_mm"] = round(1e3 * float(np.linalg.norm(c - truth["centre"])), 1)
        out["direction_deg"] = round(angle_deg(d, sense * np.asarray(truth["open_dir"])), 1)
    return out


def _stats(values: list[float]) -> dict:
    if not values:
        return {}
    v = sorted(values)
    return {"median": round(statistics.median(v), 1),
            "p90": round(v[min(len(v) - 1, int(0.9 * len(v)))], 1), "max": round(v[-1], 1)}


def table(trials: list[dict]) -> dict:
    """Per task and method: success rate, transfer errors, retrieval time, failure reasons."""
    out: dict = {}
    for t in trials:
        out.setdefault(t["task"], {}).setdefault(t["method"], []).append(t)
    res: dict = {}
    for task, by in out.items():
        res[task] = {}
        for method, ts in by.items():
            ok = sum(t["success"] for t in ts)
            whys: dict[str, int] = {}
            for t in ts:
                if not t["success"]:
                    key = t["why"][:90]
                    whys[key] = whys.get(key, 0) + 1
            res[task][method] = {
                "trials": len(ts), "successes": ok, "success_rate": round(ok / len(ts), 3),
                "contact_mm": _stats([t["contact_mm"] for t in ts if "contact_mm" in t]),
                "direction_deg": _stats([t["direction_deg"] for t in ts
                                         if "direction_deg" in t]),
                **({"image_contact_mm": _stats([t["image_contact_mm"] for t in ts
                                               if "image_contact_mm" in t])}
                   if any("image_contact_mm" in t for t in ts) else {}),
                "retrieval_ms": _stats([t["retrieval_ms"] for t in ts if "retrieval_ms" in t]),
                "failures": dict(sorted(whys.items(), key=lambda kv: -kv[1]))}
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="0-49")
    ap.add_argument("--tasks", default=",".join(TASKS))
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--memory", help="the memory folder (default: the shipped memory/)")
    ap.add_argument("--out", default="runs/bench_affordance")
    ap.add_argument("--results", default=str(ROOT / "benchmarks/results/affordance.json"))
    args = ap.parse_args()
    tasks = [t for t in args.tasks.split(",") if t]
    methods = [m for m in args.methods.split(",") if m]
    bad = [t for t in tasks if t not in TASKS] + [m for m in methods if m not in METHODS]
    if bad:
        ap.error(f"unknown task or method {bad}: tasks {list(TASKS)}, methods {list(METHODS)}")
    seeds = parse_seeds(args.seeds)
    jobs = [(t, m, s) for t in tasks for m in methods for s in seeds]
    trials: list[dict] = []
    lock = threading.Lock()
    t0 = time.time()
    results = Path(args.results)
    results.parent.mkdir(parents=True, exist_ok=True)

    def write() -> None:
        data = {"commit": commit(), "seeds": args.seeds, "memory": args.memory or "memory/",
                "tasks": table(trials), "not_run": NOT_RUN, "trials": trials}
        results.write_text(json.dumps(data, indent=1) + "\n")

    def one(job: tuple[str, str, int]) -> None:
        task, method, seed = job
        which, extra = METHODS[method]
        out = Path(args.out) / task / method / f"seed{seed}"
        shutil.rmtree(out, ignore_errors=True)     # a run's log appends: start it empty
        opts = (*extra, *(("--memory", args.memory) if args.memory else ()), "--quiet")
        try:
            summary = run_seed(TASKS[task][which], seed, out, TASKS[task]["world"],
                               extra=opts)
            trial = score(task, summary, out / "events.jsonl")
        except Exception as exc:     # a failed measurement is a recorded failure
            trial = {"seed": seed, "success": False, "why": f"benchmark error: {exc!r}"[:160]}
        trial.update(task=task, method=method)
        with lock:
            trials.append(trial)
            write()
            done = len(trials)
            print(f"[{done}/{len(jobs)} {time.time() - t0:.0f}s] {task} {method} seed {seed}: "
                  f"{'ok' if trial['success'] else trial['why'][:70]}"
                  + (f"  contact {trial['contact_mm']} mm, dir "
                     f"{trial.get('direction_deg', '-')} deg" if "contact_mm" in trial else ""),
                  flush=True)

    with ThreadPoolExecutor(max(1, args.workers)) as pool:
        list(pool.map(one, jobs))
    write()
    res = table(trials)
    print(f"\n{'task':16} {'method':13} {'success':>9} {'contact mm':>11} {'dir deg':>8} "
          f"{'ms':>6}")
    for task in tasks:
        for method in methods:
            r = res.get(task, {}).get(method)
            if r:
                print(f"{task:16} {method:13} {r['successes']:>4}/{r['trials']:<4} "
                      f"{r['contact_mm'].get('median', '-')!s:>11} "
                      f"{r['direction_deg'].get('median', '-')!s:>8} "
                      f"{r['retrieval_ms'].get('median', '-')!s:>6}")
    for task, why in NOT_RUN.items():
        print(f"{task:16} {why}")
    print(f"results: {results}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
