"""Perception benchmark: seeded rendered scenes per detector, scored against ground truth.

    .venv/bin/python benchmarks/perception.py            # 100 scenes per detector
    .venv/bin/python benchmarks/perception.py --quick    # 20 scenes per detector

Writes benchmarks/results/perception.json (one object per detector).  Ground truth comes from
the scene builders (skills.sim.objects / skills.sim.door) and is read here only; detectors see
the Frame.  ``ms_per_frame_median`` is the detector's time alone (rendering excluded).

Scoring: a scene counts as *within 1 cm & 5 deg* when the detector reported a pose whose
position error < 10 mm and orientation error < 5 deg.  ``false_positive_rate`` is over extra
scenes with the target absent (door without handle, bowl without spoon, no known object): the
fraction in which the detector still reported something.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pybullet as p
import pybullet_data
import yaml
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skills.perception.handle import detect_handle  # noqa: E402
from skills.perception.known_object import build_model, detect_objects  # noqa: E402
from skills.perception.spoon import detect_spoon_in_bowl  # noqa: E402
from skills.sim import objects as ob  # noqa: E402
from skills.sim.camera import RGBDCamera, enable_egl  # noqa: E402
from skills.sim.door import Door, sample_door_spec  # noqa: E402
from skills.sim.quiet import quiet_c_output  # noqa: E402

THESIS = {"handle": "90% (9/10)", "spoon": "70% (7/10)", "known_object": "96% (72/75) soap"}
TARGET = {"handle": 0.99, "spoon": 0.97, "known_object": 0.97}


def angle_deg(a, b) -> float:
    c = np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b)
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def client(egl: bool = True) -> int:
    c = p.connect(p.DIRECT)
    if egl:
        with quiet_c_output():
            enable_egl(c)
    p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=c)
    p.loadURDF("plane.urdf", physicsClientId=c)
    return c


def close(c: int) -> None:
    with quiet_c_output():
        p.disconnect(c)


# ------------------------------------------------------------------------------ handle scenes
def handle_scene(seed: int, absent: bool = False) -> dict:
    """A door world scene: lever or knob, either hinge side, varied distance and viewpoint."""
    rng = np.random.default_rng(10_000 + seed)
    world = yaml.safe_load((ROOT / "worlds" / "door.yaml").read_text())
    kind = "knob" if seed % 2 else "lever"
    world["door"]["hinge_side"] = "right" if (seed // 2) % 2 else "left"
    world["door"]["distance"] = {"nominal": 0.78, "range": 0.14}
    world["door"]["yaw_deg"] = {"nominal": 0.0, "range": 20.0}
    if absent:
        world["door"]["with_handle"] = False
    c = client()
    half = [v / 2 for v in world["robot"]["pedestal"]["size"]]
    p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c),
                      p.createVisualShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c),
                      [0, 0, half[2]], physicsClientId=c)
    robot = p.loadURDF("franka_panda/panda.urdf", world["robot"]["base"]["position"],
                       useFixedBase=True, physicsClientId=c)
    for j, q in enumerate(world["robot"]["named_configs"]["home"]):
        p.resetJointState(robot, j, q, physicsClientId=c)
    spec = sample_door_spec(world["door"], rng)
    truth: dict = {"kind": kind}
    if absent:
        Door(c, spec)
        truth["kind"] = None
    elif kind == "lever":
        door = Door(c, spec)
        if rng.random() < 0.3:  # sometimes part-turned
            p.resetJointState(door.body, door.handle_joint, float(rng.uniform(0, 0.3)),
                              physicsClientId=c)
        truth.update(door.true_handle_pose())
    else:
        truth.update(ob.add_knob_door(c, spec))
    cam_cfg = dict(world["camera"])
    cam_cfg["position"] = (np.array(cam_cfg["position"]) + rng.uniform(-1, 1, 3)
                           * [0.08, 0.15, 0.10]).tolist()
    cam_cfg["look_at"] = (np.array(cam_cfg["look_at"]) + rng.uniform(-1, 1, 3)
                          * [0.05, 0.12, 0.08]).tolist()
    frame = RGBDCamera(c, cam_cfg, rng).capture()
    if truth["kind"] is not None:
        truth["visible_fraction"] = _visible_fraction(c, cam_cfg["position"], truth)
    close(c)
    return {"frame": frame, "truth": truth}


def _visible_fraction(c: int, eye, truth: dict) -> float:
    """Fraction of rays from the camera to points on the handle that reach it (ground truth
    visibility: the robot's own arm may hide the handle from some viewpoints)."""
    if truth["kind"] == "lever":
        targets = [truth["pivot"] + s * truth["length"] * truth["bar_dir"]
                   for s in np.linspace(0.1, 0.95, 10)]
    else:
        targets = [truth["pivot"] + 0.02 * truth["axis"]]
    eye = np.asarray(eye, float)
    hits = p.rayTestBatch([eye.tolist()] * len(targets),
                          [(t + 0.03 * (t - eye) / np.linalg.norm(t - eye)).tolist()
                           for t in targets], physicsClientId=c)
    # visible: nothing hit more than 4 cm in front of the target point (the handle itself)
    ok = [h[0] < 0 or np.linalg.norm(np.asarray(h[3]) - eye) > np.linalg.norm(t - eye) - 0.04
          for h, t in zip(hits, targets, strict=True)]
    return float(np.mean(ok))


def score_handle(out, truth) -> dict:
    if isinstance(out, str):
        return {"detected": False, "reason": out}
    handle, _ = out
    pos = 1000 * float(np.linalg.norm(handle.pivot - truth["pivot"]))
    ori = angle_deg(handle.axis, truth["axis"])
    if truth["kind"] == "lever":
        ori = max(ori, angle_deg(handle.bar_dir, truth["bar_dir"]))
    return {"detected": True, "pos_mm": pos, "ori_deg": ori,
            "kind_ok": handle.kind == truth["kind"]}


# ------------------------------------------------------------------------------- spoon scenes
def spoon_scene(seed: int, absent: bool = False) -> dict:
    rng = np.random.default_rng(20_000 + seed)
    c = client()
    truth = ob.tabletop_scene(c, rng, ob.AssetDir(), n_distractors=2 + seed % 2,
                              with_spoon=not absent)
    frame = RGBDCamera(c, truth["camera"], rng).capture()
    close(c)
    return {"frame": frame, "truth": truth}


def score_spoon(out, truth) -> dict:
    if isinstance(out, str):
        return {"detected": False, "reason": out}
    spoon, _ = out
    gt = truth["spoon"]
    return {"detected": True, "pos_mm": 1000 * float(np.linalg.norm(spoon.point - gt["point"])),
            "ori_deg": angle_deg(spoon.axis, gt["axis"]),
            "approach_horizontal_deg": abs(90 - angle_deg(spoon.approach, [0, 0, 1]))}


# ------------------------------------------------------------------------------ known objects
KNOWN_SIZE = (0.12, 0.07, 0.18)


def known_scene(seed: int, assets: ob.AssetDir, absent: bool = False) -> dict:
    """One or two instances of the textured box on a table, a plain box partly in front."""
    rng = np.random.default_rng(30_000 + seed)
    c = client(egl=False)  # textures need the TinyRenderer here
    table = ob.add_table(c, [0.75, 0.0])
    z = table["top_z"]
    n_inst = 0 if absent else (2 if seed % 3 == 0 else 1)
    inst = []
    ys = [-0.12, 0.14] if n_inst == 2 else [float(rng.uniform(-0.08, 0.08))]
    for k in range(n_inst):
        yaw = float(rng.uniform(-0.7, 0.7)) + math.pi * int(rng.integers(0, 2))
        lying = rng.random() < 0.3
        size = np.array(KNOWN_SIZE)
        R = Rotation.from_euler("z", yaw).as_matrix()
        if lying:  # on its broad side
            R = R @ Rotation.from_euler("x", math.pi / 2).as_matrix()
        hz = float(np.abs(R[2]) @ (size / 2))
        pos = [float(rng.uniform(0.68, 0.82)), ys[k] + float(rng.uniform(-0.03, 0.03)), z + hz]
        inst.append(ob.add_textured_box(c, assets, KNOWN_SIZE, pos, R))
    # occluders: a plain box and a can partly in front of the objects
    occ_y = (inst[0]["T_world_obj"][1, 3] if inst else 0.0) + float(rng.uniform(-0.09, 0.09))
    occ_h = float(rng.uniform(0.05, 0.11))
    ob._multi(c, [{"shapeType": p.GEOM_BOX, "halfExtents": [0.03, 0.04, occ_h / 2],
                   "rgba": [0.3, 0.5, 0.6, 1]}], [0.58, occ_y, z + occ_h / 2])
    ob.add_rod(c, [0.6, -occ_y * 0.5 + 0.2, z + 0.06], [0, 0, 1], 0.12, 0.033,
               [0.7, 0.7, 0.2, 1])
    az = float(rng.uniform(-0.45, 0.45))
    dist = float(rng.uniform(0.40, 0.65))
    eye = np.array([0.75, 0, z]) + [-dist * math.cos(az), -dist * math.sin(az),
                                     float(rng.uniform(0.25, 0.50))]
    cfg = {"width": 640, "height": 480, "vertical_fov_deg": 45.0, "position": eye.tolist(),
           "look_at": [0.75, 0.0, z + 0.08], "near": 0.3, "far": 4.0,
           "noise": {"depth_sigma_at_1m": 0.0015, "depth_quantum_at_1m": 0.001,
                     "dropout_edge_px": 1}}
    frame = RGBDCamera(c, cfg, rng).capture()
    close(c)
    return {"frame": frame, "truth": {"instances": [i["T_world_obj"] for i in inst]}}


def score_known(out, truth) -> dict:
    gts = truth["instances"]
    if isinstance(out, str) or not out:
        return {"detected": False, "reason": out if isinstance(out, str) else "none"}
    pos, ori, used = [], [], set()
    for T in gts:  # each true instance: the nearest detection
        best = min(out, key=lambda d: np.linalg.norm(d.position - T[:3, 3]))
        used.add(id(best))
        pos.append(1000 * float(np.linalg.norm(best.position - T[:3, 3])))
        dR = best.T_world_obj[:3, :3].T @ T[:3, :3]
        ori.append(float(np.degrees(Rotation.from_matrix(dR).magnitude())))
    extra = len(out) - len(gts)
    return {"detected": True, "pos_mm": max(pos), "ori_deg": max(ori), "extra": extra}


def known_model(assets: ob.AssetDir):
    """Model the box MOPED-style from renders of it alone (the offline modelling stage)."""
    c = client(egl=False)
    body = ob.add_textured_box(c, assets, KNOWN_SIZE, [0.0, 0.0, 0.5], np.eye(3))
    frames = []
    for k in range(12):
        az = 2 * math.pi * k / 12
        el = 0.5 if k % 2 else -0.1
        eye = [0.5 * math.cos(az) * math.cos(el), 0.5 * math.sin(az) * math.cos(el),
               0.5 + 0.5 * math.sin(el)]
        cfg = {"width": 640, "height": 480, "vertical_fov_deg": 45.0, "position": eye,
               "look_at": [0.0, 0.0, 0.5], "near": 0.1, "far": 2.0, "noise": {}}
        cam = RGBDCamera(c, cfg, np.random.default_rng(k))
        frames.append(cam.capture())
    for up in (1, -1):  # top and bottom
        cfg = {"width": 640, "height": 480, "vertical_fov_deg": 45.0,
               "position": [0.01, 0.0, 0.5 + up * 0.5], "look_at": [0.0, 0.0, 0.5],
               "near": 0.1, "far": 2.0, "noise": {}}
        frames.append(RGBDCamera(c, cfg, np.random.default_rng(0)).capture())
    T = body["T_world_obj"]
    close(c)
    return build_model("textured_box", frames, T, np.array(KNOWN_SIZE))


# ------------------------------------------------------------------------------------ runner
def summarise(rows: list[dict], fp_rows: list[bool], ms: list[float]) -> dict:
    n = len(rows)
    det = [r for r in rows if r["detected"]]
    ok = [r for r in det if r["pos_mm"] < 10.0 and r["ori_deg"] < 5.0]
    out = {
        "scenes": n,
        "detection_rate": round(len(det) / n, 4),
        "within_1cm_5deg_rate": round(len(ok) / n, 4),
        "position_error_mm_median": round(statistics.median([r["pos_mm"] for r in det]), 2)
        if det else None,
        "orientation_error_deg_median": round(statistics.median([r["ori_deg"] for r in det]), 2)
        if det else None,
        "position_error_mm_p95": round(float(np.percentile([r["pos_mm"] for r in det], 95)), 2)
        if det else None,
        "false_positive_scenes": len(fp_rows),
        "false_positive_rate": round(sum(fp_rows) / len(fp_rows), 4) if fp_rows else None,
        "ms_per_frame_median": round(statistics.median(ms), 1),
        "ms_per_frame_p95": round(float(np.percentile(ms, 95)), 1),
        "failures": [{"scene": i, **{k: (round(v, 2) if isinstance(v, float) else v)
                                     for k, v in r.items()}}
                     for i, r in enumerate(rows)
                     if not (r["detected"] and r["pos_mm"] < 10 and r["ori_deg"] < 5)][:20],
    }
    return out


def timed(fn, *args, **kw):
    t0 = time.perf_counter()
    out = fn(*args, **kw)
    return out, 1000 * (time.perf_counter() - t0)


def run(n: int, n_fp: int, which: list[str]) -> dict:
    results: dict = {}
    if "handle" in which:
        rows, ms, fps = [], [], []
        for s in range(n):
            sc = handle_scene(s)
            out, t = timed(detect_handle, sc["frame"])
            r = score_handle(out, sc["truth"])
            r["kind"] = sc["truth"]["kind"]
            r["visible"] = round(sc["truth"]["visible_fraction"], 2)
            rows.append(r)
            ms.append(t)
        for s in range(n_fp):
            sc = handle_scene(100_000 + s, absent=True)
            out, t = timed(detect_handle, sc["frame"])
            fps.append(not isinstance(out, str))
            ms.append(t)
        res = summarise(rows, fps, ms)
        vis = [r for r in rows if r["visible"] >= 0.5]
        res["scenes_handle_visible"] = len(vis)
        res["within_1cm_5deg_rate_visible"] = round(
            sum(r["detected"] and r["pos_mm"] < 10 and r["ori_deg"] < 5 for r in vis)
            / max(1, len(vis)), 4)
        for kind in ("lever", "knob"):
            sub = [r for r in rows if r["kind"] == kind]
            res[f"{kind}_within_1cm_5deg_rate"] = round(
                sum(r["detected"] and r["pos_mm"] < 10 and r["ori_deg"] < 5 for r in sub)
                / max(1, len(sub)), 4)
        results["handle"] = res
    if "spoon" in which:
        rows, ms, fps = [], [], []
        for s in range(n):
            sc = spoon_scene(s)
            out, t = timed(detect_spoon_in_bowl, sc["frame"])
            rows.append(score_spoon(out, sc["truth"]))
            ms.append(t)
        for s in range(n_fp):
            sc = spoon_scene(100_000 + s, absent=True)
            out, t = timed(detect_spoon_in_bowl, sc["frame"])
            fps.append(not isinstance(out, str))
            ms.append(t)
        res = summarise(rows, fps, ms)
        res["distractors_per_scene_min"] = 2
        results["spoon"] = res
    if "known_object" in which:
        assets = ob.AssetDir()
        model = known_model(assets)
        rows, ms, fps = [], [], []
        for s in range(n):
            sc = known_scene(s, assets)
            out, t = timed(detect_objects, sc["frame"], model)
            rows.append(score_known(out, sc["truth"]))
            ms.append(t)
        for s in range(n_fp):
            sc = known_scene(100_000 + s, assets, absent=True)
            out, t = timed(detect_objects, sc["frame"], model)
            fps.append(not isinstance(out, str) and len(out) > 0)
            ms.append(t)
        res = summarise(rows, fps, ms)
        res["model_points"] = int(len(model.points))
        results["known_object"] = res
    return results


def table(results: dict) -> str:
    head = (f"{'detector':<13}{'scenes':>7}{'detect':>8}{'1cm&5deg':>10}{'target':>8}"
            f"{'pos mm':>8}{'ori deg':>8}{'FP':>6}{'ms':>7}   thesis")
    lines = [head, "-" * len(head)]
    for k, r in results.items():
        lines.append(f"{k:<13}{r['scenes']:>7}{r['detection_rate']:>8.0%}"
                     f"{r['within_1cm_5deg_rate']:>10.1%}{TARGET[k]:>8.0%}"
                     f"{r['position_error_mm_median'] or float('nan'):>8.1f}"
                     f"{r['orientation_error_deg_median'] or float('nan'):>8.2f}"
                     f"{(r['false_positive_rate'] or 0):>6.0%}{r['ms_per_frame_median']:>7.1f}"
                     f"   {THESIS[k]}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="about 20 scenes per detector")
    ap.add_argument("--scenes", type=int, default=None)
    ap.add_argument("--only", nargs="*", default=["handle", "spoon", "known_object"])
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results"
                    / "perception.json")
    args = ap.parse_args(argv)
    n = args.scenes or (20 if args.quick else 100)
    n_fp = max(5, n // 5)
    t0 = time.time()
    results = run(n, n_fp, args.only)
    results_meta = {"command": "benchmarks/perception.py" + (" --quick" if args.quick else ""),
                    "wall_s": round(time.time() - t0, 1)}
    print(table(results))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    old = json.loads(args.out.read_text()) if args.out.exists() else {}
    old.update(results)
    old["meta"] = results_meta
    args.out.write_text(json.dumps(old, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
