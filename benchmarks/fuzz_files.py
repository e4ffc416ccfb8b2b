"""Fuzz ``adl-exec validate`` with mutants of the shipped files and count what goes wrong.

Three numbers over the same inputs (``--cases`` mutants drawn with ``--seed``, operators and
weights from tests/fuzz_mutants.py):

- escapes: exit 3 (an internal error), a traceback, or exit 2 with a stderr line that is not
  ``file:line:col: error: ...``;
- hangs: a case that had no answer within ``--bound`` wall seconds, or that ran out of the
  worker's memory cap (``--mem-gb``; the loader would otherwise grow without bound);
- invalid accepted: a mutant invalid by construction (its operator's ``reject`` is set)
  that exited 0.

The code under test is whatever ``adl_exec`` the workers import: for the code before the
hardening, check it out beside this one (``git worktree add /tmp/base 626ecc7``) and run with
``PYTHONPATH=/tmp/base``.  Each worker is a persistent process (``--worker``) that validates
in-process through ``adl_exec.cli.main`` with a ``signal.alarm`` per case; the parent restarts
a worker that does not answer.  The mutated sources are the files under ``--sources``
(default: this checkout); give both runs the same ``--sources`` so they see the same bytes.

    PYTHONPATH=/tmp/base .venv/bin/python benchmarks/fuzz_files.py --label before \
        --sources /tmp/base
    .venv/bin/python benchmarks/fuzz_files.py --label after --sources /tmp/base
"""

from __future__ import annotations

import argparse
import base64
import contextlib
import io
import json
import os
import re
import select
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
import fuzz_mutants as fm  # noqa: E402

POSITIONED = re.compile(r"^\S+:\d+:\d+: error: ")
RESULTS = ROOT / "benchmarks" / "results" / "fuzz_files.json"


# ------------------------------------------------------------------ worker


class _CaseTimeout(BaseException):
    """Raised by the alarm; a BaseException so the CLI's own handlers cannot swallow it."""


def _on_alarm(signum: int, frame: object) -> None:
    raise _CaseTimeout()


def worker(sources: Path, bound: float, mem_gb: float) -> None:
    """Read one JSON case per stdin line, answer one JSON result per stdout line."""
    import resource
    limit = int(mem_gb * 2 ** 30)
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    from adl_exec.cli import main
    from adl_exec.registry import SkillRegistry
    out = sys.stdout
    registry = SkillRegistry()
    sandbox = fm.make_sandbox(sources, Path(tempfile.mkdtemp(prefix="fuzz-")))
    has_allow = "--allow" in Path(sys.modules["adl_exec.cli"].__file__).read_text()
    allow = ["--allow", str(sandbox)] if has_allow else []
    with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
        main(["validate", *allow, *(str(sandbox / s) for s in fm.SHIPPED)], registry=registry)
    # ^ warm-up: the first validation imports the skills' modules (seconds), not a case's cost
    signal.signal(signal.SIGALRM, _on_alarm)
    for line in sys.stdin:
        case = json.loads(line)
        target = sandbox / case["target"]
        target.write_bytes(base64.b64decode(case["data"]))
        argv = ["validate", *allow, str(target)]
        err, t0, rc = io.StringIO(), time.perf_counter(), None
        signal.setitimer(signal.ITIMER_REAL, bound)
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                rc = main(argv, registry=registry)
            kind = "exit"
        except _CaseTimeout:
            kind = "hang"
        except MemoryError:
            kind = "memory"
        except SystemExit as exc:
            kind, rc = "exit", exc.code if isinstance(exc.code, int) else 2
        except BaseException as exc:  # a traceback the CLI let through
            kind, rc = "exit", 3
            err.write(f"Traceback: {type(exc).__name__}\n")
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        lines = [ln for ln in err.getvalue().splitlines() if ln.strip()]
        out.write(json.dumps({"id": case["id"], "kind": kind, "rc": rc,
                              "positioned": bool(lines) and all(POSITIONED.match(ln)
                                                                for ln in lines),
                              "stderr": err.getvalue()[:600],
                              "wall_s": round(time.perf_counter() - t0, 3)}) + "\n")
        out.flush()


# ------------------------------------------------------------------ parent


class Worker:
    """A worker process; ``ask`` returns its answer or None when it gave none in time."""

    def __init__(self, args: argparse.Namespace) -> None:
        env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
        self.proc = subprocess.Popen(
            [sys.executable, __file__, "--worker", "--sources", str(args.sources),
             "--bound", str(args.bound), "--mem-gb", str(args.mem_gb)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
            text=True, env=env, cwd=str(ROOT))
        self.case: dict | None = None
        self.sent = 0.0

    def send(self, case: dict) -> None:
        self.case, self.sent = case, time.perf_counter()
        assert self.proc.stdin is not None
        self.proc.stdin.write(json.dumps(case) + "\n")
        self.proc.stdin.flush()

    def kill(self) -> None:
        self.proc.kill()
        self.proc.wait()


def classify(answer: dict | None, reject: str) -> str:
    """ok, escape, hang or accepted (an invalid mutant that exited 0)."""
    if answer is None or answer["kind"] in ("hang", "memory"):
        return "hang"
    rc = answer["rc"]
    if rc == 0:
        return "accepted" if reject else "ok"
    if rc == 2 and answer.get("positioned"):
        return "ok"
    return "escape"


def run(args: argparse.Namespace) -> dict:
    texts = fm.read_sources(args.sources)
    cases = fm.draw_cases(args.cases, args.seed)
    todo = list(enumerate(cases))[::-1]
    workers = [Worker(args) for _ in range(args.workers)]
    counts: Counter[str] = Counter()
    by_op: dict[str, Counter[str]] = {}
    examples: dict[str, list[dict]] = {"escape": [], "hang": [], "accepted": []}
    reject_of: dict[int, tuple[str, str, str]] = {}
    grace = args.bound + 30.0   # startup (imports, sandbox) and a slow machine
    t0, done = time.perf_counter(), 0

    def give(w: Worker) -> None:
        if not todo:
            w.case = None
            return
        i, (src, op, seed) = todo.pop()
        m = fm.mutate(texts, src, op, seed)
        reject_of[i] = (m.operator, m.reject, src)
        w.send({"id": i, "target": m.target, "data": base64.b64encode(m.data).decode()})

    def record(i: int, answer: dict | None) -> None:
        nonlocal done
        op, reject, src = reject_of[i]
        verdict = classify(answer, reject)
        counts[verdict] += 1
        by_op.setdefault(op, Counter())[verdict] += 1
        if verdict in examples and len(examples[verdict]) < 12:
            examples[verdict].append({"case": i, "operator": op, "source": src,
                                      "rc": None if answer is None else answer["rc"],
                                      "stderr": "" if answer is None else
                                      answer["stderr"][:300]})
        done += 1
        if done % 500 == 0:
            print(f"{done}/{args.cases} {dict(counts)} {time.perf_counter() - t0:.0f} s",
                  file=sys.stderr, flush=True)

    for w in workers:
        give(w)
    while any(w.case is not None for w in workers):
        live = {w.proc.stdout.fileno(): w for w in workers if w.case is not None}
        ready, _, _ = select.select(list(live), [], [], 1.0)
        for fd in ready:
            w = live[fd]
            assert w.case is not None and w.proc.stdout is not None
            line = w.proc.stdout.readline()
            answer = json.loads(line) if line else {"kind": "exit", "rc": 3,
                                                    "stderr": "worker died"}
            record(w.case["id"], answer)
            if not line or answer["kind"] in ("hang", "memory"):
                w.kill()    # dead, or its state may be damaged: a fresh worker for the rest
                workers[workers.index(w)] = w = Worker(args)
            give(w)
        now = time.perf_counter()
        for k, w in enumerate(workers):
            if w.case is not None and now - w.sent > grace:
                record(w.case["id"], None)
                w.kill()
                workers[k] = nw = Worker(args)
                give(nw)
    for w in workers:
        w.kill()
    return {"cases": args.cases, "seed": args.seed, "bound_s": args.bound,
            "mem_gb": args.mem_gb, "workers": args.workers,
            "escapes": counts["escape"], "hangs": counts["hang"],
            "invalid_accepted": counts["accepted"], "ok": counts["ok"],
            "must_reject_cases": sum(1 for op, rej, _ in reject_of.values() if rej),
            "by_operator": {k: dict(v) for k, v in sorted(by_op.items())},
            "examples": examples, "wall_s": round(time.perf_counter() - t0, 1)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--bound", type=float, default=5.0, help="wall seconds per case")
    ap.add_argument("--mem-gb", type=float, default=3.0, help="address-space cap per worker")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--sources", type=Path, default=ROOT, help="root of the files to mutate")
    ap.add_argument("--label", help="store the counts under this key in --out")
    ap.add_argument("--out", type=Path, default=RESULTS, help="results JSON file")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        worker(args.sources, args.bound, args.mem_gb)
        return 0
    result = run(args)
    import adl_exec  # the code the workers validated with (same PYTHONPATH)
    result["code"] = str(Path(adl_exec.__file__).parent)
    result["sources"] = str(args.sources)
    result["finished_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    result["command"] = " ".join(
        ([f"PYTHONPATH={os.environ['PYTHONPATH']}"] if os.environ.get("PYTHONPATH") else [])
        + [".venv/bin/python", "benchmarks/fuzz_files.py", *sys.argv[1:]])
    print(json.dumps({k: v for k, v in result.items() if k not in ("examples", "by_operator")},
                     indent=1))
    if args.label:
        stored = json.loads(args.out.read_text()) if args.out.exists() else {}
        stored[args.label] = result
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(stored, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
