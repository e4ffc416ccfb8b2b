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

Handles are seen from the head camera of worlds/door.yaml, jittered by a few cm (a robot that
stopped about where it should); when the detector reports "not found" (it says "occluded" when
something in front hides the door), the benchmark takes a second view from a head pose shifted
sideways and up -- what a tree with ``retry`` + another view gets.  ``within_1cm_5deg_rate`` is
that rate; ``within_1cm_5deg_rate_single_view`` is the first view's alone, and the scenes whose
handle the robot's own arm hides (ground-truth ray visibility) are counted, not dropped.

Timing: one thread (cv2.setNumThreads(1), OMP_NUM_THREADS=1); wall-clock and process-CPU ms.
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
import pybullet as p  # noqa: E402
import pybullet_data  # noqa: E402
import yaml  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skills.perception.handle import detect_handle  # noqa: E402
from skills.perception.known_object import detect_objects  # noqa: E402
from skills.perception.object_model import build_model  # noqa: E402
from skills.perception.spoon import detect_spoon_in_bowl  # noqa: E402
from skills.sim import objects as ob  # noqa: E402
from skills.sim.camera import RGBDCamera, enable_egl  # noqa: E402
from skills.sim.door import Door, door_params, sample_door_spec  # noqa: E402
from skills.sim.quiet import quiet_c_output  # noqa: E402

cv2.setNumThreads(1)  # the detectors are timed on one core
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
# The head camera's placement: the world file's pose, perturbed as a pan-tilt head on a robot
# that stops roughly where it should (a few cm, a few degrees).  The second view is what a tree
# gets when the detector reports "not found" and it retries after moving the head: the head
# shifted sideways (and up) by a fixed amount, the side drawn per scene, plus the same jitter.
HEAD_POS_JITTER = np.array([0.03, 0.05, 0.03])
HEAD_LOOK_JITTER = np.array([0.05, 0.10, 0.06])
SECOND_VIEW_SHIFT = np.array([0.0, 0.15, 0.08])  # m; y sign drawn per scene
OCCLUDED_BELOW = 0.5  # visible fraction under which a scene's handle counts as occluded


def _entity(world: dict, name: str) -> dict:
    """The world file's entity section called ``name``."""
    return next(e for e in world["entities"] if e.get("name") == name)


def _head_pose(world: dict, rng: np.random.Generator, shift=(0.0, 0.0, 0.0)) -> dict:
    cfg = dict(_entity(world, "head"))
    cfg["position"] = (np.array(cfg["position"]) + np.asarray(shift)
                       + rng.uniform(-1, 1, 3) * HEAD_POS_JITTER).tolist()
    cfg["look_at"] = (np.array(cfg["look_at"]) + rng.uniform(-1, 1, 3)
                      * HEAD_LOOK_JITTER).tolist()
    return cfg


def handle_scene(seed: int, absent: bool = False) -> dict:
    """A door world scene: lever or knob, either hinge side, varied distance and door yaw, seen
    from the head camera (``frame``) and from a second head pose (``frame2``, for a retry)."""
    rng = np.random.default_rng(10_000 + seed)
    world = yaml.safe_load((ROOT / "worlds" / "door.yaml").read_text())
    kind = "knob" if seed % 2 else "lever"
    door_cfg = door_params(_entity(world, "door"))
    door_cfg["hinge_side"] = "right" if (seed // 2) % 2 else "left"
    door_cfg["distance"] = {"nominal": 0.78, "range": 0.14}
    door_cfg["yaw_deg"] = {"nominal": 0.0, "range": 20.0}
    if absent:
        door_cfg["with_handle"] = False
    arm = _entity(world, "arm")
    c = client()
    half = [v / 2 for v in arm["mount"]["pedestal"]["size"]]
    p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c),
                      p.createVisualShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c),
                      [0, 0, half[2]], physicsClientId=c)
    robot = p.loadURDF("franka_panda/panda.urdf", arm["base"]["position"],
                       useFixedBase=True, physicsClientId=c)
    for j, q in enumerate(arm["named_configs"]["home"]):
        p.resetJointState(robot, j, q, physicsClientId=c)
    spec = sample_door_spec(door_cfg, rng)
    truth: dict = {"kind": kind}
    parts: set = set()  # (body, link) pairs of the handle, for the visibility rays
    if absent:
        Door(c, spec)
        truth["kind"] = None
    elif kind == "lever":
        door = Door(c, spec)
        if rng.random() < 0.3:  # sometimes part-turned
            p.resetJointState(door.body, door.handle_joint, float(rng.uniform(0, 0.3)),
                              physicsClientId=c)
        truth.update(door.true_handle_pose())
        parts = {(door.body, door.handle_link)}
    else:
        knob = ob.add_knob_door(c, spec)
        truth.update(knob)
        bodies = knob["knob_bodies"]
        parts = {(b, -1) for b in (bodies if isinstance(bodies, list) else [bodies])}
    cfg1 = _head_pose(world, rng)
    side = 1.0 if rng.random() < 0.5 else -1.0
    cfg2 = _head_pose(world, rng, SECOND_VIEW_SHIFT * [1.0, side, 1.0])
    cam = RGBDCamera(c, cfg1, rng)
    frame = cam.capture()
    cam.set_pose(cfg2["position"], cfg2["look_at"])
    frame2 = cam.capture()
    if truth["kind"] is not None:
        truth["visible_fraction"] = _visible_fraction(c, cfg1["position"], truth, parts)
        truth["visible_fraction2"] = _visible_fraction(c, cfg2["position"], truth, parts)
    truth.pop("door", None)
    truth.pop("knob_bodies", None)
    close(c)
    return {"frame": frame, "frame2": frame2, "truth": truth}


def _visible_fraction(c: int, eye, truth: dict, parts: set) -> float:
    """Fraction of rays from the camera through points of the handle whose first hit is the
    handle itself (ground-truth visibility: the robot's own arm may hide the handle)."""
    eye = np.asarray(eye, float)
    if truth["kind"] == "lever":
        targets = [truth["pivot"] + s * truth["length"] * truth["bar_dir"]
                   for s in np.linspace(0.1, 0.95, 12)]
    else:  # a grid across the ball as seen from the camera
        c0 = np.asarray(truth["pivot"], float)
        view = (c0 - eye) / np.linalg.norm(c0 - eye)
        e1 = np.cross(view, [0.0, 0.0, 1.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(view, e1)
        r = 0.7 * truth["radius"]
        targets = [c0] + [c0 + r * (math.cos(t) * e1 + math.sin(t) * e2)
                          for t in np.linspace(0, 2 * math.pi, 12, endpoint=False)]
    ends = [(t + 0.03 * (t - eye) / np.linalg.norm(t - eye)).tolist() for t in targets]
    p.performCollisionDetection(physicsClientId=c)  # resetJointState leaves stale AABBs
    hits = p.rayTestBatch([eye.tolist()] * len(targets), ends, physicsClientId=c)
    return float(np.mean([(h[0], h[1]) in parts for h in hits]))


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
        "cpu_ms_per_frame_median": round(statistics.median(CPU_MS), 1),
        "cpu_ms_per_frame_p95": round(float(np.percentile(CPU_MS, 95)), 1),
        "timing": "wall-clock and process-CPU ms of the detector call alone (rendering "
                  "excluded), one thread (cv2.setNumThreads(1), OMP_NUM_THREADS=1)",
        "failures": [{"scene": i, **{k: (round(v, 2) if isinstance(v, float) else v)
                                     for k, v in r.items()}}
                     for i, r in enumerate(rows)
                     if not (r["detected"] and r["pos_mm"] < 10 and r["ori_deg"] < 5)][:20],
    }
    return out


def _ok_rate(rows: list[dict]) -> float:
    return round(sum(r["detected"] and r["pos_mm"] < 10 and r["ori_deg"] < 5 for r in rows)
                 / max(1, len(rows)), 4)


CPU_MS: list[float] = []  # process CPU time of each timed call (robust to a loaded machine)


def timed(fn, *args, **kw):
    """``fn(*args, **kw)`` and its wall ms; an exception is the scene's recorded failure (its
    reason as the detector's "not found" string), never the end of the run."""
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        out = fn(*args, **kw)
    except Exception as err:  # noqa: BLE001 - every scene is scored
        out = f"benchmark error: {getattr(fn, '__name__', fn)} raised {type(err).__name__}: {err}"
    CPU_MS.append(1000 * (time.process_time() - c0))
    return out, 1000 * (time.perf_counter() - t0)


def run(n: int, n_fp: int, which: list[str]) -> dict:
    results: dict = {}
    if "handle" in which:
        CPU_MS.clear()
        rows, rows1, ms, fps = [], [], [], []
        n_retry = 0
        for s in range(n):
            sc = handle_scene(s)
            out, t = timed(detect_handle, sc["frame"])
            ms.append(t)
            r1 = score_handle(out, sc["truth"])
            r = dict(r1)
            if isinstance(out, str):  # "not found": the tree retries from another head pose
                n_retry += 1
                out2, t2 = timed(detect_handle, sc["frame2"])
                ms.append(t2)
                r = score_handle(out2, sc["truth"])
                r["view"] = 2
                r["first_view_reason"] = out
            for row in (r1, r):
                row["kind"] = sc["truth"]["kind"]
                row["visible"] = round(sc["truth"]["visible_fraction"], 2)
                row["visible2"] = round(sc["truth"]["visible_fraction2"], 2)
            rows1.append(r1)
            rows.append(r)
        for s in range(n_fp):
            sc = handle_scene(100_000 + s, absent=True)
            out, t = timed(detect_handle, sc["frame"])
            if isinstance(out, str):  # the retry policy applies to empty doors as well
                out, t2 = timed(detect_handle, sc["frame2"])
                ms.append(t2)
            fps.append(not isinstance(out, str))
            ms.append(t)
        res = summarise(rows, fps, ms)
        res["within_1cm_5deg_rate_is"] = ("with a second view: when the first head view "
                                          "reports not found, a retry from a second head pose")
        res["within_1cm_5deg_rate_single_view"] = _ok_rate(rows1)
        res["detection_rate_single_view"] = round(
            sum(r["detected"] for r in rows1) / max(1, n), 4)
        res["second_views_taken"] = n_retry
        res["viewpoints"] = ("head camera of worlds/door.yaml, position +/- "
                             f"{HEAD_POS_JITTER.tolist()} m, look-at +/- "
                             f"{HEAD_LOOK_JITTER.tolist()} m; second view shifted "
                             f"{SECOND_VIEW_SHIFT.tolist()} m (y sign random)")
        occ1 = [r for r in rows1 if r["visible"] < OCCLUDED_BELOW]
        occ_both = [r for r in rows1 if max(r["visible"], r["visible2"]) < OCCLUDED_BELOW]
        res["occluded_scenes_first_view"] = len(occ1)
        res["occluded_scenes_both_views"] = len(occ_both)
        res["occluded_definition"] = (f"ground-truth visible fraction of the handle < "
                                      f"{OCCLUDED_BELOW} (rays from the camera to points on "
                                      "the handle that hit it first)")
        vis = [r for r in rows1 if r["visible"] >= OCCLUDED_BELOW]
        res["scenes_handle_visible"] = len(vis)
        res["within_1cm_5deg_rate_visible_single_view"] = _ok_rate(vis)
        for kind in ("lever", "knob"):
            res[f"{kind}_within_1cm_5deg_rate"] = _ok_rate([r for r in rows
                                                            if r["kind"] == kind])
        results["handle"] = res
    if "spoon" in which:
        CPU_MS.clear()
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
        CPU_MS.clear()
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
