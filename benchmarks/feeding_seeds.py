"""Run the self-feeding task over many seeds (each in its own process) and score its sub-tasks.

    .venv/bin/python benchmarks/feeding_seeds.py --seeds 200-249 --workers 2
    .venv/bin/python benchmarks/feeding_seeds.py --seeds 200-249 --rescore   # no simulation

Each seed is ``python -m adl_exec.cli run "feed me" --seed S --out runs/feeding_seeds/seedS
--json`` in a fresh process (OMPL's random generator is process-wide: a fresh process replays
the command line exactly).  After the run, the seed's world is built once more, in another
short process, to read the spoon's true pose at the start of the run (``truth.json`` in the
run folder; the perception runs at sim time 0, before anything touches the spoon).  Progress
is printed as each seed ends; at the end a Markdown table in the form of the thesis' Table 6.2
(per sub-task: attempts, successes, rate; and the overall task), per-bite statistics and the
failure reasons per seed.  Results go to benchmarks/results/feeding_seeds.json (rewritten
after every seed, ``"complete": false`` until the last).  ``--rescore`` re-scores the run
folders already on disk (e.g. after a change of these definitions); it reuses each folder's
``truth.json``, written right after its run (a truth computed later would come from the world
code of that later time).

Sub-tasks (from the run's ``events.jsonl`` and ``summary.json``; "truth" = evaluator side):

* **estimate spoon pose** -- attempted when ``detect_spoon_in_bowl`` was called; succeeds when
  its last call succeeded (the ``estimate spoon pose`` retry's result, which the tree uses)
  AND that estimate is within 1 cm (handle's free end, on its axis) and 5 deg (axis, signed:
  scoop -> end) of the truth.
* **grasp spoon** -- attempted when the ``grasp`` action started; succeeds when it ended
  ``success``, i.e. its verify ``In(spoon, gripper)`` sensed the spoon (``graspHeld``: finger
  opening and pad forces).
* **grab food** -- one attempt per bite (a bite opens at its first ``grabFood``, up to 5 scoops
  in it); succeeds when a ``grabFood`` of the bite ended ``success`` (its verify
  ``FoodOnSpoon`` saw food on the spoon with the camera) AND the scorer counted >= 1 piece on
  the spoon at the end of that scoop (``food_on_spoon``).
* **feed user** -- one attempt per bite whose ``feedUser`` started; succeeds when it ended
  ``success`` AND the bite delivered >= 1 piece into the mouth region (``delivered``) AND the
  spoon tilted <= 10 deg while carrying food during the transport (``max_tilt_deg``) AND nothing
  but the spoon's tip came within 5 cm of the user (``min_head_clearance_m`` >= 0.05).

**Task success**: the run's outcome is ``success``, it fed all its bites (the tree's ``bites``
parameter, 3 by default; ``--bites N`` runs ``--set bites=N``), every bite meets the feed-user
acceptance above, no food is on the user (``food_on_user`` == 0), and the spoon never tilted
more than 10 deg while it carried food in ``feedUser`` or outside the bowl's rim circle
(``carry_max_tilt_deg``).  Sub-task
rates are per attempt (a sub-task after a failed one is not attempted); the overall rate is
per seed.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from seed_run import parse_seeds

ROOT = Path(__file__).resolve().parents[1]
TREE = ROOT / "trees" / "self_feeding.yaml"
WORLD = ROOT / "worlds" / "feeding.yaml"
RESULTS = ROOT / "benchmarks" / "results" / "feeding_seeds.json"




def tree_bites(tree: Path = TREE) -> int:
    """The tree's default number of bites (its task parameter ``bites``)."""
    import yaml
    return int((yaml.safe_load(tree.read_text()).get("params") or {}).get("bites", 3))


BITES = tree_bites()        # the default; --bites N runs `--set bites=N`
END_TOL_M = 0.01            # estimate spoon pose: handle end within 1 cm of the truth
AXIS_TOL_DEG = 5.0          # ... and its axis within 5 deg
EMPTIED_FRAC = 0.10         # a meal empties the bowl: at most this share of its food left
ENOUGH_FOOD = 10            # pieces: a bite begun with this many in the bowl should get >= 3
TILT_MAX_DEG = 10.0         # feed user: the spoon tilts at most this much carrying food
CLEARANCE_MIN_M = 0.05      # ... and nothing but its tip comes closer to the user
SUBTASKS = ("estimate spoon pose", "grasp spoon", "grab food", "feed user")
DEFINITIONS = {
    "estimate spoon pose": "detect_spoon_in_bowl called (attempt); its last call succeeded AND "
                           f"the estimate's handle end within {END_TOL_M * 100:g} cm and axis "
                           f"within {AXIS_TOL_DEG:g} deg of the truth at the start of the run",
    "grasp spoon": "the grasp action started (attempt); it ended success, its verify "
                   "In(spoon, gripper) sensed by graspHeld (finger opening, pad forces)",
    "grab food": "per bite (attempt: a bite opened by its first grabFood, up to 5 scoops); a "
                 "grabFood of the bite ended success (the camera's FoodOnSpoon verify) AND the "
                 "scorer counted >= 1 piece on the spoon after that scoop",
    "feed user": "per bite whose feedUser started (attempt); feedUser ended success AND the bite "
                 f"delivered >= 1 piece AND max_tilt_deg <= {TILT_MAX_DEG:g} AND "
                 f"min_head_clearance_m >= {CLEARANCE_MIN_M:g}",
    "task": "outcome success AND all the run's bites (the tree's `bites` parameter) fed, each "
            "meeting the feed-user acceptance, AND food_on_user == 0, AND the spoon tilted <= "
            f"{TILT_MAX_DEG:g} deg whenever it carried food in feedUser or outside the bowl's rim "
            "circle over the whole run (carry_max_tilt_deg)",
    "rates": "sub-task rate = successes / attempts; overall rate = successful seeds / seeds",
}


# ----------------------------------------------------------------------- the truth (evaluator)
def spoon_truth(seed: int, world_path: Path) -> dict[str, Any]:
    """The spoon's true handle end (on its axis) and axis, as the run's backend builds the seed's
    world (the same constructor, so the same draw and the same settled pose at sim time 0)."""
    import yaml

    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    from skills.sim.backend import PybulletBackend
    from skills.spoon_model import HANDLE_RISE, end_offset

    world = yaml.safe_load(Path(world_path).read_text())
    backend = PybulletBackend(world, seed)
    try:
        fd = backend.feeding
        T = fd.spoon_frame()
        x, z = T[:3, 0], T[:3, 2]
        end = T[:3, 3] + x * end_offset(fd.spec.spoon_handle_length) + z * HANDLE_RISE
        rods = {d["kind"]: [round(float(v), 5) for v in s["centre"]]
                for s, d in zip(fd.distractors, fd.spec.distractors, strict=True)}
        return {"seed": seed, "end": [round(float(v), 5) for v in end],
                "axis": [round(float(v), 5) for v in x],
                "origin": [round(float(v), 5) for v in T[:3, 3]],
                "handle_length": round(float(fd.spec.spoon_handle_length), 5),
                "distractors": rods}
    finally:
        backend.close()


def truth_in_subprocess(seed: int, world: Path, out: Path) -> dict[str, Any] | None:
    """``spoon_truth`` in a fresh process (a pybullet world per process), cached in out/."""
    path = out / "truth.json"
    if path.exists():
        return json.loads(path.read_text())
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--truth-of",
                           str(seed), "--world", str(world)],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return None
    truth = json.loads(lines[-1])
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(truth, indent=1) + "\n")
    return truth


# ----------------------------------------------------------------------------------- running
def run_one(seed: int, out_root: Path, world: Path, timeout: float,
            bites: int | None = None) -> dict[str, Any]:
    """One seed on the command line; its summary, events and truth (or the reason it has none)."""
    out = out_root / f"seed{seed}"
    cmd = [sys.executable, "-m", "adl_exec.cli", "run", "feed me", "--seed", str(seed),
           "--out", str(out), "--quiet", "--json"]
    if world.resolve() != WORLD.resolve():
        cmd += ["--world", str(world)]
    if bites is not None:
        cmd += ["--set", f"bites={bites}"]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=timeout)
        err, code = proc.stderr, proc.returncode
    except subprocess.TimeoutExpired as exc:
        err, code = f"timed out after {timeout:g} s (wall): {exc}", None
    if not (out / "summary.json").exists():
        return {"seed": seed, "summary": None, "events": [], "truth": None, "exit": code,
                "error": (err or "no summary.json")[-400:],
                "wall_s": round(time.perf_counter() - t0, 1)}
    return load_run(seed, out, world, exit_code=code)


def load_run(seed: int, out: Path, world: Path, exit_code: int | None = None) -> dict[str, Any]:
    summary = json.loads((out / "summary.json").read_text())
    events = []
    if (out / "events.jsonl").exists():
        for line in (out / "events.jsonl").read_text().splitlines():
            try:
                events.append(json.loads(line))
            except json.JSONDecodeError:        # a run killed mid-line
                continue
    try:
        truth = truth_in_subprocess(seed, world, out)
    except (subprocess.SubprocessError, OSError):
        truth = None
    return {"seed": seed, "summary": summary, "events": events, "truth": truth,
            "exit": exit_code, "error": ""}


# ----------------------------------------------------------------------------------- scoring
def _angle_deg(a: list[float], b: list[float]) -> float:
    na = math.sqrt(sum(v * v for v in a))
    nb = math.sqrt(sum(v * v for v in b))
    c = sum(x * y for x, y in zip(a, b, strict=True)) / max(na * nb, 1e-12)
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def _dist(a: list[float], b: list[float]) -> float:
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b, strict=True)))


def _action_kind(name: str) -> str:
    return name.split("(")[0].strip()


def segment_bites(actions: list[dict]) -> list[list[dict]]:
    """The run's actions grouped into bites as the scorer does (skills/sim/feeding.py:
    BiteScorer): a bite opens at the first grabFood after the previous bite's feedUser."""
    bites: list[list[dict]] = []
    fed = True
    for a in actions:
        kind = _action_kind(a["name"])
        if kind == "grabFood" and fed:
            bites.append([])
            fed = False
        if bites and kind in ("grabFood", "feedUser", "traceBack"):
            bites[-1].append(a)
            if kind == "feedUser":
                fed = True
    return bites


def score_estimate(events: list[dict], truth: dict | None) -> dict[str, Any]:
    calls = [e for e in events if e.get("kind") == "skill_call"
             and e.get("skill") == "detect_spoon_in_bowl" and e.get("status") != "running"]
    res: dict[str, Any] = {"attempted": bool(calls), "success": False, "calls": len(calls)}
    if not calls:
        return res
    last = calls[-1]
    res["detected"] = last["status"] == "success"
    if not res["detected"]:
        res["why"] = f"detect_spoon_in_bowl: {last.get('reason', '')}"
        return res
    spoon = (last.get("outputs") or {}).get("spoon") or {}
    if truth is None or "end" not in spoon or "axis" not in spoon:
        res["why"] = "no ground truth for the spoon's pose" if truth is None else \
            "the estimate has no end/axis"
        return res
    end_err = _dist(spoon["end"], truth["end"])
    axis_err = _angle_deg(spoon["axis"], truth["axis"])
    res.update(end_error_mm=round(1000 * end_err, 1), axis_error_deg=round(axis_err, 2))
    res["success"] = end_err <= END_TOL_M and axis_err <= AXIS_TOL_DEG
    if not res["success"]:
        mid = [e - 0.5 * float(spoon.get("length", 0.0)) * a
               for e, a in zip(spoon["end"], spoon["axis"], strict=True)]
        near = {"spoon": _dist(mid[:2], [(o + e) / 2 for o, e in
                                         zip(truth["origin"][:2], truth["end"][:2],
                                             strict=True)])}
        near.update({k: _dist(mid[:2], c[:2]) for k, c in truth.get("distractors", {}).items()})
        res["nearest_object"] = min(near, key=near.get)
        res["why"] = (f"spoon estimate off: end {res['end_error_mm']} mm, axis "
                      f"{res['axis_error_deg']} deg (nearest object: {res['nearest_object']})")
    return res


def score_grasp(actions: list[dict], events: list[dict]) -> dict[str, Any]:
    grasps = [a for a in actions if _action_kind(a["name"]) == "grasp"]
    res: dict[str, Any] = {"attempted": bool(grasps), "success": False}
    if not grasps:
        return res
    g = grasps[-1]
    res["success"] = g["status"] == "success"
    held = [e for e in events if e.get("kind") == "skill_call" and e.get("skill") == "graspHeld"
            and e.get("status") != "running"]
    if held:
        res["grasp_held"] = held[0].get("reason", "")
    if not res["success"]:
        res["why"] = f"grasp {g['status']}: {g.get('reason', '')}"
    return res


def score_bite(i: int, acts: list[dict], bite: dict | None) -> dict[str, Any]:
    """One bite: grab food and feed user (``bite`` = the scorer's record, if any)."""
    bite = bite or {}
    grabs = [a for a in acts if _action_kind(a["name"]) == "grabFood"]
    feeds = [a for a in acts if _action_kind(a["name"]) == "feedUser"]
    on = int(bite.get("food_on_spoon", 0) or 0)
    grab_ok = any(a["status"] == "success" for a in grabs) and on >= 1
    out: dict[str, Any] = {
        "bite": i + 1, "scoops": len(grabs), "food_on_spoon": on, "in_bowl": bite.get("in_bowl"),
        "delivered": int(bite.get("delivered", 0) or 0), "spilled": int(bite.get("spilled", 0)
                                                                        or 0),
        "max_tilt_deg": bite.get("max_tilt_deg"),
        "min_head_clearance_m": bite.get("min_head_clearance_m"),
        "scoop_log": list(bite.get("scoop_log") or []),
        "grab": {"attempted": bool(grabs), "success": grab_ok},
        "feed": {"attempted": bool(feeds), "success": False}}
    if grabs and not grab_ok:
        last = grabs[-1]
        out["grab"]["why"] = (f"bite {i + 1}: the scorer counted 0 pieces on the spoon after "
                              "a scoop the camera accepted"
                              if last["status"] == "success"
                              else f"bite {i + 1}: grabFood {last['status']}: "
                                   f"{last.get('reason', '')}")
    if feeds:
        f = feeds[-1]
        why = []
        if f["status"] != "success":
            why.append(f"feedUser {f['status']}: {f.get('reason', '')}".rstrip(": "))
        if out["delivered"] < 1:
            why.append("delivered 0 pieces")
        tilt = out["max_tilt_deg"]
        if tilt is None or tilt > TILT_MAX_DEG:
            why.append(f"max tilt {tilt} deg > {TILT_MAX_DEG:g}")
        clr = out["min_head_clearance_m"]
        if clr is None or clr < CLEARANCE_MIN_M:
            why.append(f"head clearance {clr} m < {CLEARANCE_MIN_M:g}")
        out["feed"]["success"] = not why
        if why:
            out["feed"]["why"] = f"bite {i + 1}: " + "; ".join(why)
    return out


def score_run(run: dict[str, Any], bites_wanted: int = BITES,
              meal: bool = False) -> dict[str, Any]:
    """Per-seed record: sub-task results, per-bite numbers, task success and failure reasons.
    ``meal``: success is an emptied bowl (``EMPTIED_FRAC``), however many bites it took."""
    s = run.get("summary")
    if not s:
        return {"seed": run["seed"], "outcome": "crash", "success": False,
                "reasons": [f"no summary: {run.get('error', '')}"], "bites": [],
                "subtasks": {k: {"attempted": False, "success": False} for k in SUBTASKS}}
    m = s.get("measures") or {}
    actions = s.get("actions") or []
    est = score_estimate(run["events"], run.get("truth"))
    grasp = score_grasp(actions, run["events"])
    groups = segment_bites(actions)
    recs = list(m.get("bites") or [])
    bites = [score_bite(i, acts, recs[i] if i < len(recs) else None)
             for i, acts in enumerate(groups)]
    food_on_user = int(m.get("food_on_user", 0) or 0)
    reasons = []
    if s.get("outcome") != "success":
        why = s.get("reason") or ""
        violations = (s.get("safety") or {}).get("violations") or []
        if s.get("outcome") == "unsafe" and violations:
            more = " (and more)" if len(violations) > 1 else ""
            why = f"{violations[0]}{more}; the tree: {why or '-'}"
        reasons.append(f"{s.get('outcome')}: {why}")
    for name, r in (("estimate spoon pose", est), ("grasp spoon", grasp)):
        if r["attempted"] and not r["success"] and r.get("why"):
            reasons.append(f"{name}: {r['why']}")
    for b in bites:
        for part in ("grab", "feed"):
            if b[part].get("why"):
                reasons.append(b[part]["why"])
    fed = [b for b in bites if b["feed"]["attempted"]]
    start, left = m.get("food_start"), m.get("food_left")
    emptied = bool(start) and left is not None and left <= EMPTIED_FRAC * start
    if meal:      # as many bites as it takes: done when the bowl holds <= 10 % of its food
        if s.get("outcome") == "success" and not emptied:
            reasons.append(f"the meal ended with {left} of {start} pieces in the bowl")
    elif s.get("outcome") == "success" and len(fed) < bites_wanted:
        reasons.append(f"only {len(fed)} of {bites_wanted} bites fed")
    if food_on_user:
        reasons.append(f"{food_on_user} piece(s) of food on the user")
    carry_tilt = float(m.get("carry_max_tilt_deg", 0.0) or 0.0)
    if carry_tilt > TILT_MAX_DEG:
        reasons.append(f"the spoon tilted {carry_tilt:.1f} deg carrying food off the bowl")
    ok = (s.get("outcome") == "success" and (emptied if meal else len(fed) == bites_wanted)
          and all(b["feed"]["success"] for b in fed) and food_on_user == 0
          and carry_tilt <= TILT_MAX_DEG)
    return {
        "seed": run["seed"], "outcome": s.get("outcome"), "success": ok,
        "reason": s.get("reason", ""), "sim_s": s.get("sim_s"), "wall_s": s.get("wall_s"),
        "subtasks": {
            "estimate spoon pose": est, "grasp spoon": grasp,
            "grab food": {"attempted": sum(b["grab"]["attempted"] for b in bites),
                          "success": sum(b["grab"]["success"] for b in bites)},
            "feed user": {"attempted": sum(b["feed"]["attempted"] for b in bites),
                          "success": sum(b["feed"]["success"] for b in bites)}},
        "bites": bites, "food_on_user": food_on_user,
        "delivered_total": int(m.get("delivered_total", 0) or 0),
        "carry_max_tilt_deg": m.get("carry_max_tilt_deg"),
        "food_spilled": m.get("food_spilled"),
        "food_start": start, "food_left": left, "emptied": emptied,
        "arm_speed_at_end_rad_s": m.get("arm_speed_at_end_rad_s"),
        "reasons": reasons if not ok else []}


def _stats(values: list[float]) -> dict[str, Any]:
    vals = [float(v) for v in values if v is not None]
    if not vals:
        return {"n": 0}
    return {"n": len(vals), "min": round(min(vals), 4), "median": round(statistics.median(vals), 4),
            "mean": round(statistics.fmean(vals), 4), "max": round(max(vals), 4)}


def report(scored: list[dict[str, Any]], seeds: list[int], complete: bool,
           bites_wanted: int = BITES) -> dict[str, Any]:
    table = []
    for name in SUBTASKS:
        att = suc = 0
        for r in scored:
            st = r["subtasks"][name]
            att += int(st["attempted"])
            suc += int(st["success"])
        table.append({"subtask": name, "attempts": att, "successes": suc,
                      "rate": round(suc / att, 3) if att else None})
    ok = [r for r in scored if r["success"]]
    bites = [b for r in scored for b in r["bites"]]
    fed = [b for b in bites if b["feed"]["attempted"]]
    return {
        "complete": complete, "seeds": seeds, "runs_scored": len(scored),
        "definitions": DEFINITIONS,
        "thresholds": {"end_tol_m": END_TOL_M, "axis_tol_deg": AXIS_TOL_DEG,
                       "tilt_max_deg": TILT_MAX_DEG, "clearance_min_m": CLEARANCE_MIN_M,
                       "bites": bites_wanted},
        "table": table,
        "overall": {"attempts": len(scored), "successes": len(ok),
                    "rate": round(len(ok) / len(scored), 3) if scored else None},
        "outcomes": {o: sum(r["outcome"] == o for r in scored)
                     for o in sorted({str(r["outcome"]) for r in scored})},
        "bite_stats": {
            "bites_started": len(bites), "bites_fed": len(fed),
            "delivered_per_fed_bite": _stats([b["delivered"] for b in fed]),
            "food_on_spoon_per_bite": _stats([b["food_on_spoon"] for b in bites]),
            "scoops_per_bite": _stats([b["scoops"] for b in bites]),
            "max_tilt_deg": _stats([b["max_tilt_deg"] for b in fed]),
            "min_head_clearance_m": _stats([b["min_head_clearance_m"] for b in fed]),
            "spilled_total": sum(b["spilled"] for b in bites),
            "food_spilled_runs": _stats([r.get("food_spilled") for r in scored])},
        "food_check": food_check_table(bites),
        "meal": meal_stats(scored),
        "estimate_errors": {
            "end_error_mm": _stats([r["subtasks"]["estimate spoon pose"].get("end_error_mm")
                                    for r in scored]),
            "axis_error_deg": _stats([r["subtasks"]["estimate spoon pose"].get("axis_error_deg")
                                      for r in scored])},
        "sim_s_median": _stats([r.get("sim_s") for r in scored]).get("median"),
        "wall_s_median": _stats([r.get("wall_s") for r in scored]).get("median"),
        "failures": [{"seed": r["seed"], "outcome": r["outcome"], "reasons": r["reasons"]}
                     for r in scored if not r["success"]],
        "runs": scored,
    }


def meal_stats(scored: list[dict[str, Any]]) -> dict[str, Any]:
    """Per run: emptied or not, the share of food left; per fed bite while the bowl held
    enough (at least ``ENOUGH_FOOD`` pieces when it began): pieces delivered."""
    enough = []
    for r in scored:
        for b in r["bites"]:
            if b["feed"]["attempted"] and (b.get("in_bowl") or 0) >= ENOUGH_FOOD:
                enough.append(b["delivered"])
    return {"emptied": sum(bool(r.get("emptied")) for r in scored),
            "food_left_frac": _stats([r["food_left"] / r["food_start"] for r in scored
                                      if r.get("food_start")]),
            "bites_fed": _stats([sum(b["feed"]["attempted"] for b in r["bites"])
                                 for r in scored]),
            "delivered_while_enough": _stats(enough),
            "bites_3_plus_while_enough": f"{sum(d >= 3 for d in enough)}/{len(enough)}",
            "food_on_user_total": sum(int(r.get("food_on_user") or 0) for r in scored)}


def food_check_table(bites: list[dict[str, Any]]) -> dict[str, int]:
    """The camera's food check against the truth, per scoop (the scorer's ``scoop_log``): a
    scoop whose grabFood succeeded was accepted by the check (its verify); one that failed was
    rejected -- by the check, or (rarely) by the motion itself.  ``accepted_empty`` would feed
    an empty spoon; ``rejected_with_food`` costs a scoop."""
    out = {"scoops": 0, "accepted_with_food": 0, "accepted_empty": 0,
           "rejected_with_food": 0, "rejected_empty": 0}
    for b in bites:
        for sc in b.get("scoop_log") or []:
            food = int(sc.get("on_spoon", 0)) >= 1
            ok = sc.get("status") == "success"
            key = ("accepted" if ok else "rejected") + ("_with_food" if food else "_empty")
            out[key] += 1
            out["scoops"] += 1
    return out


def _pct(rate: float | None) -> str:
    return "-" if rate is None else f"{100 * rate:.0f}%"


def markdown(rep: dict[str, Any]) -> str:
    lines = ["| Sub-task | Attempts | Successes | Success rate |", "|---|---:|---:|---:|"]
    for row in rep["table"]:
        lines.append(f"| {row['subtask'].capitalize()} | {row['attempts']} | "
                     f"{row['successes']} | {_pct(row['rate'])} |")
    o = rep["overall"]
    lines.append(f"| **Overall task** | {o['attempts']} | {o['successes']} | "
                 f"**{_pct(o['rate'])}** |")
    bs = rep["bite_stats"]

    def s(key: str, scale: float = 1.0, unit: str = "") -> str:
        st = bs[key]
        if not st.get("n"):
            return "-"
        return (f"{st['min'] * scale:.3g} / {st['median'] * scale:.3g} / "
                f"{st['max'] * scale:.3g}{unit}")

    lines += ["", f"Bites: {bs['bites_started']} started, {bs['bites_fed']} fed; "
                  f"{bs['spilled_total']} piece(s) spilled in all.", "",
              "| Per bite (min / median / max) | |", "|---|---|",
              f"| pieces delivered (fed bites) | {s('delivered_per_fed_bite')} |",
              f"| pieces on the spoon after the scoop | {s('food_on_spoon_per_bite')} |",
              f"| scoops | {s('scoops_per_bite')} |",
              f"| max tilt carrying food (deg) | {s('max_tilt_deg')} |",
              f"| min head clearance (cm) | {s('min_head_clearance_m', 100.0)} |"]
    fc = rep.get("food_check") or {}
    if fc.get("scoops"):
        lines += ["", f"Food check, per scoop ({fc['scoops']} scoops): accepted with food "
                      f"{fc['accepted_with_food']}, accepted EMPTY {fc['accepted_empty']}, "
                      f"rejected with food {fc['rejected_with_food']}, rejected empty "
                      f"{fc['rejected_empty']}."]
    meal = rep.get("meal") or {}
    if meal:
        ml = meal["food_left_frac"]
        dw = meal["delivered_while_enough"]
        lines += ["", f"Meal: {meal['emptied']}/{rep['runs_scored']} runs emptied the bowl "
                      f"(<= {100 * EMPTIED_FRAC:.0f} % left); share left "
                      + (f"{ml['min']:.2f} / {ml['median']:.2f} / {ml['max']:.2f}"
                         if ml.get("n") else "-")
                      + f"; pieces per fed bite begun with >= {ENOUGH_FOOD} in the bowl "
                      + (f"{dw['min']:g} / {dw['median']:g} / {dw['max']:g}"
                         if dw.get("n") else "-")
                      + f", >= 3 in {meal['bites_3_plus_while_enough']}; food on the user "
                      f"{meal['food_on_user_total']}."]
    if rep["failures"]:
        lines += ["", "| Seed | Outcome | Failure reasons |", "|---:|---|---|"]
        for f in rep["failures"]:
            why = "; ".join(f["reasons"]) or "-"
            why = why.replace("|", "/")
            lines.append(f"| {f['seed']} | {f['outcome']} | {why[:400]} |")
    return "\n".join(lines)


def progress_line(i: int, n: int, r: dict[str, Any]) -> str:
    st = r["subtasks"]
    est = st["estimate spoon pose"]
    marks = "".join("+" if st[k]["success"] else ("-" if st[k]["attempted"] else ".")
                    for k in ("estimate spoon pose", "grasp spoon"))
    bites = " ".join(f"{b['delivered']}/{b['food_on_spoon']}@{b['max_tilt_deg']}deg"
                     for b in r["bites"]) or "no bites"
    err = (f"est {est.get('end_error_mm', '-')}mm/{est.get('axis_error_deg', '-')}deg"
           if est.get("attempted") else "est -")
    why = (r["reasons"][0] if r["reasons"] else "")[:110]
    return (f"[{i:3d}/{n}] seed {r['seed']:4d} {str(r['outcome']):9s} "
            f"{'OK  ' if r['success'] else 'FAIL'} pose/grasp {marks} {err:24s} "
            f"bites {bites:36s} sim {r.get('sim_s') or 0:5.1f} s wall "
            f"{r.get('wall_s') or 0:6.1f} s  {why}")


def write(rep: dict[str, Any], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(rep, indent=1) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="200-249", help="e.g. 200-249 or 1,5,7-9")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="runs/feeding_seeds", help="run folders (one per seed)")
    ap.add_argument("--world", default=str(WORLD))
    ap.add_argument("--results", default=str(RESULTS))
    ap.add_argument("--timeout", type=float, default=1200.0, help="wall s per run")
    ap.add_argument("--bites", type=int, default=None,
                    help=f"bites per run (--set bites=N; default the tree's, {BITES})")
    ap.add_argument("--meal", action="store_true",
                    help="a whole meal: success is an emptied bowl (set --bites high)")
    ap.add_argument("--rescore", action="store_true",
                    help="score the run folders already in --out; simulate nothing new")
    ap.add_argument("--truth-of", type=int, help=argparse.SUPPRESS)   # internal
    args = ap.parse_args(argv)
    world = Path(args.world).resolve()
    if args.truth_of is not None:
        print(json.dumps(spoon_truth(args.truth_of, world)))
        return 0
    seeds = parse_seeds(args.seeds)
    bites = BITES if args.bites is None else args.bites
    out_root = (ROOT / args.out) if not Path(args.out).is_absolute() else Path(args.out)
    results = Path(args.results)
    scored: list[dict[str, Any]] = []

    def one(seed: int) -> dict[str, Any]:
        out = out_root / f"seed{seed}"
        if args.rescore:
            if not (out / "summary.json").exists():
                return {"seed": seed, "summary": None, "events": [], "truth": None,
                        "error": f"no run in {out}"}
            return load_run(seed, out, world)
        return run_one(seed, out_root, world, args.timeout, args.bites)

    print(f"feeding: {len(seeds)} seed(s), {args.workers} worker(s), runs in {out_root}",
          flush=True)
    with ThreadPoolExecutor(max(1, args.workers)) as pool:
        futures = {pool.submit(one, s): s for s in seeds}
        for i, fut in enumerate(as_completed(futures), start=1):
            try:
                r = score_run(fut.result(), bites, args.meal)
            except Exception as exc:  # noqa: BLE001 - every seed is scored, none ends the run
                r = score_run({"seed": futures[fut], "summary": None, "events": [],
                               "error": f"benchmark error: {type(exc).__name__}: {exc}"},
                              bites, args.meal)
            scored.append(r)
            print(progress_line(i, len(seeds), r), flush=True)
            scored.sort(key=lambda x: x["seed"])
            write(report(scored, seeds, complete=False, bites_wanted=bites), results)
    rep = report(scored, seeds, complete=True, bites_wanted=bites)
    write(rep, results)
    print()
    print(markdown(rep))
    print(f"\nwrote {results}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
