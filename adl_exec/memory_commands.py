"""``adl-exec memory``: record demonstrations into the affordance memory and inspect it.

    adl-exec memory record "open the drawer" --world W --seeds 1000-1007 [--memory DIR]
    adl-exec memory list|check [--memory DIR] [--json]
    adl-exec memory show ID [--memory DIR] [--json]
    adl-exec memory add FILE.yaml [--memory DIR]          (a hand-annotated, custom record)

The default folder is ``memory/`` at the repository root (the shipped memory).  Exit codes:
0 done, 1 ``check`` found problems or ``record`` made no record, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from adl_exec.confine import active_roots, default_roots


def parse_seeds(text: str) -> list[int]:
    """``1000-1007``, ``5`` or ``1,4,9`` -> the seeds; ValueError for anything else."""
    out: list[int] = []
    for part in text.split(","):
        a, sep, b = part.strip().partition("-")
        try:
            lo, hi = int(a), int(b) if sep else int(a)
        except ValueError:
            raise ValueError(f"--seeds {text!r}: expected A-B, N or a comma list of them") \
                from None
        if hi < lo or lo < 0:
            raise ValueError(f"--seeds {text!r}: expected A-B with 0 <= A <= B")
        out.extend(range(lo, hi + 1))
    return out


def add_memory_parser(sub: Any) -> None:
    """The ``memory`` sub-command and its actions."""
    mem = sub.add_parser("memory", help="record and inspect the affordance memory")
    acts = mem.add_subparsers(dest="memory_cmd", required=True)

    def folder(p: argparse.ArgumentParser) -> None:
        p.add_argument("--memory", help="the memory folder (default: memory/ at the repo root)")

    rec = acts.add_parser("record", help="run a task's tree per seed; keep successful runs")
    rec.add_argument("text", help='the task ("open the drawer"), a task name or a tree file')
    rec.add_argument("--world", help="world file (default: the tree's world)")
    rec.add_argument("--seeds", required=True, help="A-B, N or a comma list")
    rec.add_argument("--trees", help="folder of task trees")
    rec.add_argument("--runs", default="runs/memory", help="where the runs' records go")
    folder(rec)
    for name, what in (("list", "the records"), ("check", "consistency of every record")):
        p = acts.add_parser(name, help=what)
        folder(p)
        p.add_argument("--json", action="store_true")
    show = acts.add_parser("show", help="one record")
    show.add_argument("id")
    folder(show)
    show.add_argument("--json", action="store_true")
    add = acts.add_parser("add", help="add a hand-annotated record from a YAML file")
    add.add_argument("file")
    folder(add)


def _root(args: argparse.Namespace) -> Path:
    from skills.affordance.memory import default_memory_dir
    return Path(args.memory) if args.memory else default_memory_dir()


def cmd_memory(args: argparse.Namespace) -> int:
    """Dispatch ``memory`` actions; SpecErrors / LookupError / ValueError go up (exit 2)."""
    cmd = args.memory_cmd
    if cmd == "record":
        return _record(args)
    if cmd == "add":
        return _add(args)
    from skills.affordance.memory import Memory
    mem = Memory(_root(args))
    if cmd == "list":
        return _list(mem, args.json)
    if cmd == "show":
        return _show(mem, args.id, args.json)
    problems = mem.check()
    if args.json:
        print(json.dumps({"memory": str(mem.root), "records": len(mem),
                          "problems": [{"where": p.where, "what": p.what} for p in problems]}))
    else:
        for p in problems:
            print(p)
        print(f"{len(mem)} records in {mem.root}, {len(problems)} problems")
    return 1 if problems else 0


def _record(args: argparse.Namespace) -> int:
    from adl_exec.triggers import default_trees_dir, discover_tasks, match_task
    from skills.affordance.recorder import record
    seeds = parse_seeds(args.seeds)
    entry = match_task(args.text, discover_tasks(args.trees or default_trees_dir()))
    root = _root(args)
    made = 0
    with active_roots(default_roots([entry.path, args.world], [args.trees] if args.trees
                                    else [])):
        for seed in seeds:
            r = record(args.text, seed, root, world=args.world, trees_dir=args.trees,
                       runs_root=args.runs)
            made += r.demo_id is not None
            tail = f"record {r.demo_id}" if r.demo_id else f"no record: {r.why}"
            print(f"seed {seed}: {r.outcome}, {tail}", flush=True)
    print(f"{made} of {len(seeds)} seeds recorded into {root}")
    return 0 if made else 1


def _add(args: argparse.Namespace) -> int:
    from skills.affordance.custom import load_custom
    from skills.affordance.demo import save
    demo = load_custom(args.file)
    root = _root(args)
    if (root / demo.id).exists():
        raise ValueError(f"{root / demo.id} exists already: give the file another 'id:'")
    print(f"added {demo.id} ({demo.task}, {demo.category}) to {save(demo, root)}")
    return 0


def _summary(d: Any) -> dict[str, Any]:
    h, w = d.image.shape
    return {"id": d.id, "task": d.task, "category": d.category, "source": d.source,
            "crop_px": [w, h], "trajectory_points": len(d.trajectory_px),
            "motion": d.motion}


def _list(mem: Any, as_json: bool) -> int:
    rows = [_summary(d) for d in mem.demos]
    if as_json:
        print(json.dumps({"memory": str(mem.root), "records": rows,
                          "broken": sorted(mem.broken)}))
        return 0
    for r in rows:
        m = r["motion"]
        how = f"{m.get('joint', '-')} {m.get('amount', '')}".strip()
        print(f"{r['id']:40s} {r['task']:24s} {r['category']:10s} {r['source']:6s} {how}")
    for b in sorted(mem.broken):
        print(f"{b}: does not load (run 'adl-exec memory check')")
    print(f"{len(rows)} records in {mem.root}: " + ", ".join(
        f"{n} '{t}'" for t, n in mem.tasks().items()))
    return 0


def _show(mem: Any, demo_id: str, as_json: bool) -> int:
    try:
        d = mem.get(demo_id)
    except KeyError as exc:
        raise LookupError(exc.args[0]) from None
    info = {**_summary(d), "folder": str(mem.root / d.id),
            "contact_px": d.contact_px.round(2).tolist(),
            "direction_px": d.direction_px.round(4).tolist(),
            "contact_obj": None if d.contact_obj is None else d.contact_obj.round(4).tolist(),
            "provenance": d.provenance}
    if as_json:
        print(json.dumps(info, default=str))
    else:
        for k, v in info.items():
            print(f"{k}: {v}")
    return 0


if __name__ == "__main__":     # pragma: no cover - use the adl-exec entry point
    sys.exit("use: adl-exec memory ...")
