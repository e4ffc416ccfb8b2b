"""Summaries and the printed table of a MotionBenchMaker run (benchmarks/mbm.py).

A record is one problem: {"scenario", "index", "valid", "invalid_reason", "planners": {name:
{"ok", "reason", "seed_ms", "total_ms", "path_length_rad", "clearance_m", ...}}}.  Times are
over the solved problems; success_rate is solved / valid (invalid problems are not planned).
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

TIME_KEYS = ("seed_ms_median", "seed_ms_p95", "total_ms_median", "total_ms_p95", "total_ms_max")


def _stat(xs: list[float], how: str) -> float | None:
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    if not xs:
        return None
    a = np.asarray(xs, float)
    value = {"median": np.median(a), "p95": np.percentile(a, 95), "max": np.max(a),
             "min": np.min(a)}[how]
    return round(float(value), 4 if how == "min" else 2)


def planner_summary(records: list[dict], name: str) -> dict:
    """valid, solved, success_rate, seed/total ms (median, p95, max), path length, clearance,
    and the failures (reason counts, problem keys) of planner ``name`` over ``records``."""
    valid = [r for r in records if r["valid"]]
    runs = [r["planners"][name] for r in valid if name in r["planners"]]
    ok = [o for o in runs if o.get("ok")]
    reasons = Counter(_short(o.get("reason", "")) for o in runs if not o.get("ok"))
    clear = [o.get("clearance_m") for o in ok]
    return {
        "valid": len(valid), "attempted": len(runs), "solved": len(ok),
        "success_rate": round(len(ok) / len(valid), 4) if valid else None,
        "seed_ms_median": _stat([o["seed_ms"] for o in ok], "median"),
        "seed_ms_p95": _stat([o["seed_ms"] for o in ok], "p95"),
        "total_ms_median": _stat([o["total_ms"] for o in ok], "median"),
        "total_ms_p95": _stat([o["total_ms"] for o in ok], "p95"),
        "total_ms_max": _stat([o["total_ms"] for o in ok], "max"),
        "path_length_rad_median": _stat([o.get("path_length_rad") for o in ok], "median"),
        "clearance_m_median": _stat(clear, "median"),
        "clearance_m_min": _stat(clear, "min"),
        "penetrating_paths": sum(1 for c in clear if c is not None and c < 0),
        # mplib's verdict on its own timed path / checked polyline (FCL, its own geometry)
        "own_model_colliding_paths": sum(1 for o in ok if (o.get("own_clearance_m") or 0) < 0),
        "own_model_colliding_polylines": sum(
            1 for o in ok if (o.get("own_clearance_polyline_m") or 0) < 0),
        "failure_reasons": dict(reasons.most_common()),
        "failed": [f"{r['scenario']}/{r['index']:04d}" for r in valid
                   if name in r["planners"] and not r["planners"][name].get("ok")],
    }


def _short(reason: str) -> str:
    """A reason without its numbers, so that failures of one kind count together."""
    out = "".join("#" if ch.isdigit() else ch for ch in reason)
    while "##" in out:
        out = out.replace("##", "#")
    return out[:120]


def invalid_summary(records: list[dict]) -> dict:
    bad = [r for r in records if not r["valid"]]
    return {"count": len(bad), "reasons": dict(Counter(_short(r["invalid_reason"])
                                                       for r in bad).most_common()),
            "problems": {f"{r['scenario']}/{r['index']:04d}": r["invalid_reason"] for r in bad}}


def summarise(records: list[dict], planners: list[str]) -> dict:
    """The report: {"problems", "planners": {...}, "scenarios": {name: {"problems",
    "planners"}}, "invalid": {...}, "ratios_vs_ompl": {...}}."""
    scenarios = sorted({r["scenario"] for r in records})
    out: dict = {"problems": len(records),
                 "valid": sum(1 for r in records if r["valid"]),
                 "planners": {n: planner_summary(records, n) for n in planners},
                 "scenarios": {}, "invalid": invalid_summary(records)}
    for s in scenarios:
        rs = [r for r in records if r["scenario"] == s]
        out["scenarios"][s] = {"problems": len(rs), "valid": sum(1 for r in rs if r["valid"]),
                               "planners": {n: planner_summary(rs, n) for n in planners},
                               "invalid": invalid_summary(rs)["reasons"]}
    out["ratios_vs_ompl"] = ratios(out["planners"], "ompl")
    return out


def ratios(summ: dict, baseline: str) -> dict:
    """Each planner's times and path length over the baseline's (< 1: faster / shorter)."""
    base = summ.get(baseline)
    if base is None:
        return {}
    out = {}
    for name, s in summ.items():
        if name == baseline:
            continue
        out[name] = {k: round(s[k] / base[k], 3) for k in TIME_KEYS + ("path_length_rad_median",)
                     if s.get(k) is not None and base.get(k)}
    return out


ROWS = (("valid / solved", "valid", "solved"), ("success rate", "success_rate", None),
        ("seed ms median / p95", "seed_ms_median", "seed_ms_p95"),
        ("total ms median / p95", "total_ms_median", "total_ms_p95"),
        ("total ms max", "total_ms_max", None),
        ("path length rad (median)", "path_length_rad_median", None),
        ("clearance m median / min", "clearance_m_median", "clearance_m_min"),
        ("paths into an obstacle", "penetrating_paths", None),
        ("colliding in own model", "own_model_colliding_paths", None))


def table(report: dict, planners: list[str], baseline: str = "ompl") -> str:
    """The printed comparison: one column per planner, then each one's ratio to ``baseline``."""
    summ = report["planners"]
    width = 24
    lines = [f"{'':28s}" + "".join(f"{n:>{width}s}" for n in planners)]
    for label, a, b in ROWS:
        cells = []
        for n in planners:
            s = summ[n]
            cells.append(f"{s.get(a)}" + (f" / {s.get(b)}" if b else ""))
        lines.append(f"{label:28s}" + "".join(f"{c:>{width}s}" for c in cells))
    rat = report.get("ratios_vs_ompl", {})
    for n in planners:
        if n == baseline or n not in rat:
            continue
        r = rat[n]
        lines.append(f"{n}/{baseline}: " + ", ".join(f"{k} {v}" for k, v in r.items()))
    if "ours" in summ and "mplib" in summ:
        mine, peer = summ["ours"], summ["mplib"]
        parts = [f"{k} {round(mine[k] / peer[k], 3)}" for k in TIME_KEYS
                 if mine.get(k) is not None and peer.get(k)]
        lines.append("ours/mplib: " + ", ".join(parts))
    lines.append("")
    lines.append(f"{'scenario':18s}{'valid':>7s}" + "".join(
        f"{n + ' solved / total ms med':>30s}" for n in planners))
    for s, sc in report["scenarios"].items():
        cells = [f"{sc['planners'][n]['solved']} / {sc['planners'][n]['total_ms_median']}"
                 for n in planners]
        lines.append(f"{s:18s}{sc['valid']:>4d}/{sc['problems']:<3d}"
                     + "".join(f"{c:>30s}" for c in cells))
    inv = report["invalid"]
    if inv["count"]:
        lines.append(f"\ninvalid for our Panda model: {inv['count']} - " + "; ".join(
            f"{k} ({v})" for k, v in list(inv["reasons"].items())[:6]))
    return "\n".join(lines)
