"""The ``adl-exec`` command: run a task, validate files, list skills, show a tree.

Exit codes: 0 success, 1 task failure, 2 bad input (never a traceback), 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from adl_exec.confine import ENV_ALLOW, AllowedRoots, active_roots, default_roots
from adl_exec.errors import SpecError, SpecErrors
from adl_exec.registry import SkillRegistry, signature
from adl_exec.triggers import NoTaskMatch, default_trees_dir, discover_tasks, match_task


def _allow_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--allow", action="append", default=[], metavar="DIR",
                   help="a folder spec files may also be loaded from (repeatable); allowed "
                   "already: the project's trees/ domains/ worlds/ faults/ and the folders "
                   "of files named on the command line")


def _parser() -> argparse.ArgumentParser:
    from adl_exec.export_btcpp import add_export_parser
    from adl_exec.monitor.commands import add_monitor_options, add_replay_parser
    ap = argparse.ArgumentParser(prog="adl-exec", description="behaviour-tree task executive")
    sub = ap.add_subparsers(dest="cmd", required=True)
    run = sub.add_parser("run", help="run the task a command names")
    run.add_argument("text", nargs="?", help='a command ("open the door"), a task name or a '
                     "tree file (with --goal: optional, default the task of --world)")
    run.add_argument("--goal", action="append", default=[], metavar="ATOMS",
                     help='plan for these atoms instead of running the hand-written tree, e.g. '
                     '"DoorOpen(door)" (repeatable)')
    run.add_argument("--replans", type=int, default=3, help="with --goal: replans allowed")
    run.add_argument("--plan", metavar="PLAN", help="run a primitive plan instead of a task: "
                     "\"['grasp(mug)', 'move_to(shelf)', 'release()']\" or a JSON file holding "
                     "one (domains/primitives.yaml lists the primitives)")
    run.add_argument("--world", help="world file (default: the tree's world)")
    run.add_argument("--seed", type=int, default=0)
    run.add_argument("--gui", action="store_true")
    run.add_argument("--out", help="output directory (default: runs/<task>-<time>-seed<N>)")
    run.add_argument("--json", action="store_true", help="print the summary JSON last")
    run.add_argument("--trees", help="folder of task trees")
    run.add_argument("--sim-limit", type=float, default=None,
                     help="task sim-time limit, s (default: the world's limits.sim_s, 300)")
    run.add_argument("--wall-limit", type=float, default=None,
                     help="task wall-time limit, s (default: the world's limits.wall_s, 600)")
    run.add_argument("--faults", help="fault file (YAML) to inject, see faults/")
    run.add_argument("--fault", action="append", default=[], metavar="SPEC",
                     help="a fault, e.g. 'perception.nothing_found@call=1' (repeatable)")
    run.add_argument("--skill-deadline", type=float, default=60.0,
                     help="wall seconds a skill may take to answer before the watchdog stops")
    run.add_argument("--quiet", action="store_true", help="no live tree output")
    run.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", dest="params",
                     type=_param, help="a task parameter the tree declares under params, e.g. "
                     "bites=2 (repeatable)")
    run.add_argument("--tune", action="append", default=[], metavar="SKILL.FIELD=VALUE",
                     type=_tune, help="a skill's tuning parameter for this run, over the "
                     "world's skill_params, e.g. retrieveAffordance.geometric=false (repeatable)")
    run.add_argument("--memory", metavar="DIR", help="the affordance memory folder "
                     "retrieveAffordance reads (default: the project's memory/)")
    _allow_option(run)
    add_monitor_options(run)
    camp = sub.add_parser("campaign", help="run many seeded trials with faults, in parallel")
    camp.add_argument("task", help="a task name, command phrase or tree file")
    camp.add_argument("--trials", type=int, default=10)
    camp.add_argument("--faults", help="fault file (pick: one draws one fault per trial)")
    camp.add_argument("--workers", type=int, default=2)
    camp.add_argument("--seed", type=int, default=0, help="seed of the first trial")
    camp.add_argument("--out", help="output folder (default runs/campaign-<task>-<time>)")
    camp.add_argument("--json", action="store_true", help="print campaign.json last")
    camp.add_argument("--backend", choices=("local", "ray"), default="local")
    camp.add_argument("--address", help="Ray cluster to join with --backend ray (default: "
                      "RAY_ADDRESS, else a local cluster of --workers CPUs is started)")
    camp.add_argument("--resume", action="store_true", help="keep the trials --out's "
                      "results.jsonl already holds and run only the others")
    camp.add_argument("--launch", choices=("fork", "exec"), default="fork",
                      help="fork: trials forked from a server that imported the project once "
                      "(default); exec: a new interpreter per trial")
    camp.add_argument("--trial-timeout", type=float, default=600.0,
                      help="wall seconds before a trial is killed and counted as a hang")
    camp.add_argument("--trees", help="folder of task trees")
    _allow_option(camp)
    srv = sub.add_parser("serve", help="wait for commands on stdin and a local socket")
    srv.add_argument("--socket", help="UNIX socket path (default /tmp/adl-exec-<uid>.sock)")
    srv.add_argument("--tcp", type=int, metavar="PORT",
                     help="listen on TCP 127.0.0.1:PORT instead (a token is generated into a "
                     "0600 file unless --token or --token-file gives one)")
    srv.add_argument("--token", help="token (>= 16 bytes) a client must send first: auth "
                     "TOKEN; visible to other users in ps, prefer --token-file")
    srv.add_argument("--token-file", metavar="FILE", help="read the token from FILE (mode "
                     "0600), or generate one into it when it does not exist")
    srv.add_argument("--allow", action="append", default=[], metavar="DIR",
                     help="a further folder task files may be loaded from (repeatable)")
    srv.add_argument("--idle-timeout", type=float, default=300.0, metavar="S",
                     help="close a socket connection silent for S wall seconds")
    srv.add_argument("--seed", type=int, default=0)
    srv.add_argument("--faults", help="fault file injected into every task")
    srv.add_argument("--trees", help="folder of task trees")
    srv.add_argument("--verbose", action="store_true", help="live tree output on stderr")
    add_monitor_options(srv)
    add_replay_parser(sub)
    add_export_parser(sub)
    val = sub.add_parser("validate", help="validate tree, domain, world, subtree, primitives "
                                          "or fault files")
    val.add_argument("files", nargs="+")
    _allow_option(val)
    sub.add_parser("skills", help="list registered skills")
    rob = sub.add_parser("robots", help="list the robot descriptions (DoF, reach, gripper)")
    rob.add_argument("--json", action="store_true", help="one JSON object per description")
    tree = sub.add_parser("tree", help="show the behaviour tree of a task file")
    tree.add_argument("file")
    tree.add_argument("--dot", help="write Graphviz DOT here")
    tree.add_argument("--svg", help="write an SVG here (needs graphviz 'dot')")
    from adl_exec.planning.commands import add_pddl_parser
    add_pddl_parser(sub)
    from adl_exec.memory_commands import add_memory_parser
    add_memory_parser(sub)
    return ap


def validate_file(f: str, registry: SkillRegistry, roots: AllowedRoots) -> str:
    """Validate one file of any kind under ``roots``; its kind, or SpecErrors."""
    from adl_exec.faultspec import load_faults
    from adl_exec.schema import detect_kind, load_domain, load_subtree, load_task, load_world
    from adl_exec.yamlpos import load_yaml
    data = load_yaml(f, roots).data
    kind = "faults" if isinstance(data, list) or (
        isinstance(data, dict) and "faults" in data and detect_kind(data) != "world") \
        else detect_kind(data)
    if kind == "faults":
        load_faults(f, roots)
    elif kind == "tree":
        load_task(f, registry, roots=roots)
    elif kind == "domain":
        load_domain(f, registry, roots)
    elif kind == "world":
        load_world(f, roots)
        from adl_exec.schema.tuning import check_tuning
        errors = SpecErrors()      # skill_params: as a run checks them, before it starts
        check_tuning(load_yaml(f, roots), registry, errors)
        errors.raise_if_any()
    elif kind == "subtree":
        load_subtree(f, registry, roots)
    elif kind == "primitives":
        from adl_exec.primitives.vocabulary import load_vocabulary
        load_vocabulary(f)
    else:
        raise SpecErrors([SpecError(f, 1, 1, "a file of unknown kind", "top-level keys "
                                    "task/tree, domain/actions, world/backend, subtree, "
                                    "primitives or faults")])
    return kind


def cmd_validate(files: list[str], registry: SkillRegistry, allow: list[str] | None = None
                 ) -> int:
    """Validate every file (never stopping at a bad one): exit 0, 2 if any file is bad, 3 if
    validating one failed inside (a bug: reported unpositioned so it is not mistaken)."""
    roots = default_roots(files, allow or [])
    status = 0
    for f in files:
        try:
            kind = validate_file(f, registry, roots)
            print(f"ok: {f} ({kind})")
        except SpecErrors as exc:
            status = max(status, 2)
            print(str(exc), file=sys.stderr)
        except Exception as exc:
            if os.environ.get("ADL_EXEC_DEBUG"):
                raise
            status = 3
            print(f"error: internal error validating {f}: {type(exc).__name__}: {exc} "
                  "(set ADL_EXEC_DEBUG=1 for the traceback)", file=sys.stderr)
    return status


def cmd_skills(registry: SkillRegistry) -> int:
    for name in registry.names():
        cls = registry.get(name)
        assert cls is not None
        print(signature(cls))
    for p in registry.problems:
        print(str(p))
    for tp in registry.type_problems:   # value-type plug-ins (adl_exec/values.py)
        print(str(tp))
    if not registry.names():
        print("no skills registered")
    return 0


def _build_offline(file: str, registry: SkillRegistry):
    from adl_exec.builder import build
    from adl_exec.schema import load_task
    from adl_exec.skill import SkillContext
    from adl_exec.skillcall import Runtime
    spec = load_task(file, registry)
    return build(spec.root, Runtime(registry, SkillContext(), spec.domain))


def cmd_tree(args: argparse.Namespace, registry: SkillRegistry) -> int:
    import py_trees
    root = _build_offline(args.file, registry)
    print(py_trees.display.unicode_tree(root))
    if args.dot or args.svg:
        try:
            graph = py_trees.display.dot_tree(root)
        except ImportError:
            print("error: DOT output needs pydot (pip install pydot)", file=sys.stderr)
            return 2
        if args.dot:
            Path(args.dot).write_text(graph.to_string())
            print(f"wrote {args.dot}")
        if args.svg:
            if shutil.which("dot") is None:
                print("error: SVG output needs graphviz's 'dot' on PATH; use --dot and render it "
                      "elsewhere", file=sys.stderr)
                return 2
            subprocess.run(["dot", "-Tsvg", "-o", args.svg], input=graph.to_string(), text=True,
                           check=True)
            print(f"wrote {args.svg}")
    return 0


def faults_for_run(files: list[str], specs: list[str], seed: int) -> list:
    """The faults of one run: from fault files (``pick: one`` draws by ``seed``) and --fault."""
    from adl_exec.faultspec import load_faults, parse_fault_arg
    out = []
    for f in files:
        out.extend(load_faults(f).for_seed(seed))
    out.extend(parse_fault_arg(s) for s in specs)
    return out


def _param(text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip() or not value.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=VALUE, e.g. bites=2")
    return name.strip(), value.strip()


def _tune(text: str) -> tuple[str, str, object]:
    import yaml
    key, sep, value = text.partition("=")
    skill, dot, field = key.strip().partition(".")
    if not sep or not dot or not skill or not field or not value.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: expected SKILL.FIELD=VALUE, e.g. "
                                         "retrieveAffordance.k=3")
    try:
        parsed = yaml.safe_load(value)
    except yaml.YAMLError:
        parsed = value.strip()
    return skill, field.strip(), parsed


def tune_table(args: argparse.Namespace) -> dict[str, dict[str, object]]:
    """``--tune`` and ``--memory`` as a skill_params table (skill -> field -> value)."""
    table: dict[str, dict[str, object]] = {}
    for skill, field, value in getattr(args, "tune", []) or []:
        table.setdefault(skill, {})[field] = value
    if getattr(args, "memory", None):
        table.setdefault("retrieveAffordance", {})["memory"] = os.path.abspath(args.memory)
    return table


def cmd_run(args: argparse.Namespace, registry: SkillRegistry) -> int:
    if args.plan is not None:
        return _run_plan(args, registry)
    tasks = discover_tasks(args.trees or default_trees_dir())
    if args.goal and not args.text:       # plan from a goal: the task of --world
        from adl_exec.planning.commands import task_for_world
        entry = task_for_world(tasks, args.world)
    elif not args.text:
        raise NoTaskMatch("run needs a command, a task name or a tree file", [])
    else:
        entry = match_task(args.text, tasks)
    allow = [*args.allow, *([args.trees] if args.trees else [])]
    roots = default_roots([entry.path, args.world, args.faults], allow)
    with active_roots(roots):
        if args.goal:     # a generated tree with one plan: node (adl_exec.planning.commands)
            from adl_exec.planning.commands import goal_tree
            tree = goal_tree(entry.path, args.goal, args.replans, registry)
            with active_roots(default_roots([tree, entry.path, args.world, args.faults], allow)):
                return _run(args, registry, tree)
        return _run(args, registry, entry.path)


def _run_plan(args: argparse.Namespace, registry: SkillRegistry) -> int:
    """``run --plan``: a primitive plan, checked whole, run as a generated tree."""
    from adl_exec.primitives.commands import primitive_plan_tree
    if args.text or args.goal:
        print("error: --plan runs a primitive plan instead of a task: give no command text "
              "or --goal with it", file=sys.stderr)
        return 2
    allow = list(args.allow)
    plan_file = [args.plan] if Path(args.plan).is_file() else []
    with active_roots(default_roots([*plan_file, args.world, args.faults], allow)):
        tree = primitive_plan_tree(args.plan, args.world)
    with active_roots(default_roots([tree, *plan_file, args.world, args.faults], allow)):
        return _run(args, registry, tree)


def _run(args: argparse.Namespace, registry: SkillRegistry, tree: Path) -> int:
    from adl_exec.console import ConsoleReporter
    from adl_exec.monitor.commands import run_monitor
    from adl_exec.runner import run_task
    faults = faults_for_run([args.faults] if args.faults else [], args.fault, args.seed)
    mon = run_monitor(args)     # --monitor: prints the page's URL first
    summary = run_task(tree, world_path=args.world, seed=args.seed, out_dir=args.out,
                       gui=args.gui, registry=registry, sim_limit=args.sim_limit,
                       wall_limit=args.wall_limit, faults=faults,
                       skill_deadline_s=args.skill_deadline, hard_exit_on_stall=True,
                       console=ConsoleReporter(None) if args.quiet else None,
                       params=dict(args.params), tune=tune_table(args),
                       **(mon.run_kwargs() if mon else {}))
    if mon:
        mon.close()
    if args.json:
        print(json.dumps(summary, default=str))
    if summary.get("interrupted"):
        return 130
    return 0 if summary["success"] else 1


def cmd_campaign(args: argparse.Namespace) -> int:
    from adl_exec.campaign import run_campaign
    from adl_exec.faultspec import load_faults
    entry = match_task(args.task, discover_tasks(args.trees or default_trees_dir()))
    if args.allow:   # the trials are child processes: they inherit the folders this way
        os.environ[ENV_ALLOW] = os.pathsep.join(
            [*filter(None, os.environ.get(ENV_ALLOW, "").split(os.pathsep)),
             *(os.path.abspath(d) for d in args.allow)])
    roots = default_roots([entry.path, args.faults], args.allow)
    with active_roots(roots):
        if args.faults:
            load_faults(args.faults)  # bad input fails here, positioned, not in 100 trials
        from adl_exec.schema import load_task
        load_task(entry.path, SkillRegistry(), check_types=False)  # likewise the task's files
    report = run_campaign(entry.path, entry.task, args.trials, args.faults, args.workers,
                          args.seed, args.out, args.backend, args.trial_timeout,
                          address=args.address, resume=args.resume, launch=args.launch)
    o, lat = report["outcomes"], report["stop_latency_s"]
    print(f"campaign {report['task']}: {report['trials']} trials in {report['wall_s']} s -> "
          + ", ".join(f"{k} {v}" for k, v in o.items())
          + f"; stop latency median {lat['median']} s, max {lat['max']} s ({lat['n']} stops)")
    print(f"report: {Path(report['out_dir']) / 'report.md'}")
    if args.json:
        print(json.dumps({k: v for k, v in report.items() if k != "runs"}, default=str))
    return 0 if report["defects"] == 0 else 1


def cmd_serve(args: argparse.Namespace, registry: SkillRegistry) -> int:
    """Files load only from the project's folders, the --trees folder, the --faults file's
    folder and --allow folders; a bad token or folder is exit 2 before anything listens."""
    from adl_exec.confine import active_roots, default_roots
    from adl_exec.console import ConsoleReporter
    from adl_exec.serve import Executive, Limits, serve
    from adl_exec.serve_auth import check_token
    if args.token is not None:
        check_token(args.token)
    if args.tcp is not None and not 0 <= args.tcp <= 65535:
        raise ValueError(f"--tcp {args.tcp}: expected a port number 0..65535")
    if not args.idle_timeout > 0:
        raise ValueError(f"--idle-timeout {args.idle_timeout}: expected a positive number")
    for d in args.allow:
        if not Path(d).is_dir():
            raise ValueError(f"--allow {d}: not a folder")
    trees = args.trees or default_trees_dir()
    roots = default_roots([args.faults], [*args.allow, trees])
    with active_roots(roots):
        faults = faults_for_run([args.faults] if args.faults else [], [], args.seed)
        from adl_exec.monitor.commands import serve_monitor
        extra = serve_monitor(args, lambda word: exe.command(word))   # --monitor: URL first
        exe = Executive(trees, registry, seed=args.seed, faults=faults, roots=roots,
                        console=ConsoleReporter(sys.stderr if args.verbose else None), **extra)
        return serve(exe, unix_path=args.socket, tcp_port=args.tcp, token=args.token,
                     token_file=args.token_file, limits=Limits(idle_timeout_s=args.idle_timeout))


def main(argv: list[str] | None = None, registry: SkillRegistry | None = None) -> int:
    """Entry point; every bad input ends as a message and exit code 2, never a traceback."""
    args = _parser().parse_args(argv)
    try:
        registry = registry or SkillRegistry()
        if args.cmd == "validate":
            return cmd_validate(args.files, registry, args.allow)
        if args.cmd == "skills":
            return cmd_skills(registry)
        if args.cmd == "robots":
            from skills.robots.listing import cmd_robots
            return cmd_robots(args.json)
        if args.cmd == "tree":
            return cmd_tree(args, registry)
        if args.cmd == "campaign":
            return cmd_campaign(args)
        if args.cmd == "serve":
            return cmd_serve(args, registry)
        if args.cmd == "replay":
            from adl_exec.monitor.commands import cmd_replay
            return cmd_replay(args)
        if args.cmd == "export":
            from adl_exec.export_btcpp import cmd_export
            return cmd_export(args, registry)
        if args.cmd == "memory":
            from adl_exec.memory_commands import cmd_memory
            return cmd_memory(args)
        if args.cmd == "pddl":
            from adl_exec.planning.commands import cmd_pddl
            return cmd_pddl(args, registry)
        return cmd_run(args, registry)
    except SpecErrors as exc:
        print(str(exc), file=sys.stderr)
        return 2
    except NoTaskMatch as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (LookupError, OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if os.environ.get("ADL_EXEC_DEBUG"):
            raise
        print(f"error: internal error: {type(exc).__name__}: {exc} "
              "(set ADL_EXEC_DEBUG=1 for the traceback)", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
