"""Spoon-in-bowl detection in the feeding world, per seed, scored against the simulator's truth.

    .venv/bin/python benchmarks/feeding_perception.py                # seeds 0..29
    .venv/bin/python benchmarks/feeding_perception.py --seeds 0 1 2  # some seeds
    .venv/bin/python benchmarks/feeding_perception.py --cache /tmp/feeding_frames

Each seed builds worlds/feeding.yaml on the pybullet backend (the world settles as in the
tests), captures the camera's ``table`` view, and runs ``detect_spoon_in_bowl`` on that frame
alone.  Ground truth (``backend.feeding``) is read here only: the handle's free end on its axis
= spoon origin + x * end_offset(handle_length) + z * HANDLE_RISE; the axis = the spoon frame's
x; the bowl = its base centre / rim radius.  ``--cache DIR`` keeps each seed's frame and truth
(an .npz) and reuses it, so a detector change is re-scored without re-simulating (empty the
directory when the world itself changes: the cache does not notice).

Scoring: *ok* = the handle end within 10 mm and the axis within 5 deg.  When the estimate is
wrong, ``picked`` names the nearest scene object to the estimated rod's midpoint (spoon, pen,
marker or a food piece): a hint, not a proof.  ``cpu_ms`` is the detector's process-CPU time
on one thread.

Writes benchmarks/results/feeding_perception.json.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: before numpy/open3d load OpenMP

import cv2  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skills.perception.spoon import detect_spoon_in_bowl  # noqa: E402
from skills.sim.camera import Frame  # noqa: E402
from skills.sim.quiet import quiet_c_output  # noqa: E402
from skills.spoon_model import HANDLE_RISE, end_offset  # noqa: E402

cv2.setNumThreads(1)
END_TOL_MM, AXIS_TOL_DEG = 10.0, 5.0


def feeding_world() -> dict:
    return yaml.safe_load((ROOT / "worlds" / "feeding.yaml").read_text())


def _load_urdf_retrying(load, retried: list):
    """pybullet's loadURDF rejects some valid one-line URDFs (XML_ERROR_PARSING, line 1; it
    depends on the file's length -- seeds 9, 12 and 29 of the feeding world's bowl): on that
    error, the file is rewritten with a line break between elements (the same XML) and loaded
    again (noted in ``retried``).  Nothing of the world changes; without it those seeds do not
    build."""
    def wrapped(path, *args, **kw):
        try:
            with quiet_c_output():
                return load(path, *args, **kw)
        except Exception:
            f = Path(path)
            txt = f.read_text()
            if "\n<" in txt:
                raise
            g = f.with_name(f.stem + "_nl" + f.suffix)
            g.write_text(txt.replace("><", ">\n<"))
            retried.append(f.name)
            return load(str(g), *args, **kw)
    return wrapped


def capture(seed: int) -> dict:
    """Build the seed's world, capture the table view; the frame and the truth."""
    import skills.sim.feeding as feeding_sim  # the simulator only when not cached
    from skills.sim.backend import PybulletBackend

    world = feeding_world()
    real, retried = feeding_sim.p.loadURDF, []
    feeding_sim.p.loadURDF = _load_urdf_retrying(real, retried)
    try:
        backend = PybulletBackend(world, seed)
    finally:
        feeding_sim.p.loadURDF = real
    try:
        backend.camera.set_pose(**backend.camera_config["views"]["table"])
        fr = backend.camera.capture(backend.time)
        fd = backend.feeding
        T = fd.spoon_frame()
        x, z = T[:3, 0], T[:3, 2]
        end = T[:3, 3] + x * end_offset(fd.spec.spoon_handle_length) + z * HANDLE_RISE
        rods = {d["kind"]: (np.asarray(s["centre"], float), np.asarray(s["axis"], float))
                for s, d in zip(fd.distractors, fd.spec.distractors, strict=True)}
        truth = {"end": end, "axis": x, "spoon_origin": T[:3, 3],
                 "bowl_centre": np.asarray(fd.bowl["centre"], float),
                 "bowl_radius": float(fd.bowl["radius"]),
                 "bowl_height": float(fd.bowl["height"]),
                 "food": fd.food_positions(),
                 "pen": rods.get("pen", (np.full(3, np.nan),))[0],
                 "marker": rods.get("marker", (np.full(3, np.nan),))[0]}
        return {"rgb": fr.rgb, "depth": fr.depth, "K": fr.K, "T_world_cam": fr.T_world_cam,
                "urdf_retry": bool(retried), **truth}
    finally:
        backend.close()


def load(seed: int, cache: Path | None) -> dict:
    if cache is not None:
        f = cache / f"feeding_{seed:03d}.npz"
        if f.exists():
            with np.load(f) as z:
                return {k: z[k] for k in z.files}
    d = capture(seed)
    if cache is not None:
        cache.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(cache / f"feeding_{seed:03d}.npz", **d)
    return d


def _deg(a, b) -> float:
    return math.degrees(math.acos(float(np.clip(np.dot(a, b), -1.0, 1.0))))


def _picked(mid: np.ndarray, d: dict) -> str:
    """The scene object nearest the estimated rod's midpoint."""
    ax = d["axis"]
    o = d["spoon_origin"]
    s = np.clip((mid - o) @ ax, 0.0, float(np.linalg.norm(d["end"] - o)))
    cands = {"spoon": float(np.linalg.norm(mid - (o + s * ax)))}
    for k in ("pen", "marker"):
        if np.all(np.isfinite(d[k])):
            cands[k] = float(np.linalg.norm((mid - d[k])[:2]))
    cands["food"] = float(np.min(np.linalg.norm(d["food"] - mid, axis=1)))
    return min(cands, key=cands.get)


def score(seed: int, d: dict) -> dict:
    frame = Frame(rgb=d["rgb"], depth=d["depth"], K=d["K"], T_world_cam=d["T_world_cam"])
    t0, c0 = time.perf_counter(), time.process_time()
    out = detect_spoon_in_bowl(frame)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    row = {"seed": seed, "cpu_ms": round(cpu * 1000, 1), "wall_ms": round(wall * 1000, 1),
           "urdf_retry": bool(d.get("urdf_retry", False))}
    if isinstance(out, str):
        return {**row, "found": False, "ok": False, "reason": out}
    spoon, bowl = out
    end_mm = float(np.linalg.norm(spoon.end - d["end"])) * 1000
    axis_deg = _deg(spoon.axis, d["axis"])
    ok = end_mm < END_TOL_MM and axis_deg < AXIS_TOL_DEG
    mid = spoon.end - 0.5 * spoon.length * spoon.axis
    bc = d["bowl_centre"]
    row.update(found=True, ok=bool(ok), end_mm=round(end_mm, 1), axis_deg=round(axis_deg, 2),
               picked="spoon" if ok else _picked(mid, d),
               bowl_xy_mm=round(float(np.linalg.norm((bowl.centre - bc)[:2])) * 1000, 1),
               bowl_r_mm=round((bowl.radius - float(d["bowl_radius"])) * 1000, 1),
               bowl_z_mm=round((bowl.centre[2] - bc[2] - float(d["bowl_height"])) * 1000, 1),
               length_mm=round(spoon.length * 1000, 1), n_points=spoon.n_points,
               rejected=spoon.rejected, confidence=round(spoon.confidence, 3))
    return row


def summarise(rows: list[dict]) -> dict:
    ok = [r for r in rows if r["ok"]]
    found = [r for r in rows if r["found"]]
    built = [r for r in rows if not r.get("world_error")]

    def f(k, fn):
        return round(fn([r[k] for r in ok]), 2) if ok else None

    return {"n": len(rows), "built": len(built), "ok": len(ok), "found": len(found),
            "failed_seeds": [r["seed"] for r in built if not r["ok"]],
            "world_error_seeds": [r["seed"] for r in rows if r.get("world_error")],
            "urdf_retry_seeds": [r["seed"] for r in rows if r.get("urdf_retry")],
            "end_mm_median": f("end_mm", statistics.median), "end_mm_max": f("end_mm", max),
            "axis_deg_median": f("axis_deg", statistics.median),
            "axis_deg_max": f("axis_deg", max),
            "bowl_xy_mm_median": f("bowl_xy_mm", statistics.median),
            "bowl_xy_mm_max": f("bowl_xy_mm", max),
            "bowl_r_mm_range": [f("bowl_r_mm", min), f("bowl_r_mm", max)],
            "cpu_ms_median": round(statistics.median(r["cpu_ms"] for r in built), 1)
            if built else None,
            "cpu_ms_max": round(max(r["cpu_ms"] for r in built), 1) if built else None}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, nargs="*", default=list(range(30)))
    ap.add_argument("--cache", type=Path, default=None, help="reuse/keep frames here")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" /
                    "feeding_perception.json")
    a = ap.parse_args(argv)
    rows = []
    cols = ("seed", "ok", "picked", "end_mm", "axis_deg", "bowl_xy_mm", "bowl_r_mm", "bowl_z_mm",
            "cpu_ms")
    print(" ".join(f"{c:>10}" for c in cols))
    for seed in a.seeds:
        try:
            d = load(seed, a.cache)
        except Exception as e:  # the world itself did not build (a simulator error)
            r = {"seed": seed, "found": False, "ok": False, "world_error": True,
                 "reason": f"world did not build: {type(e).__name__}: {e}", "cpu_ms": 0.0}
        else:
            try:
                r = score(seed, d)
            except Exception as e:  # noqa: BLE001 - the detector raised: a scored failure
                r = {"seed": seed, "found": False, "ok": False, "cpu_ms": 0.0,
                     "reason": f"benchmark error: {type(e).__name__}: {e}"}
        rows.append(r)
        print(" ".join(f"{r.get(c, '-')!s:>10}" for c in cols),
              "" if r["found"] else r["reason"], flush=True)
    summ = summarise(rows)
    print(json.dumps(summ))
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"summary": summ, "rows": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
