"""Property: whatever a mutant of a shipped file holds, ``adl-exec validate`` ends in exit 0
or in exit 2 with every stderr line ``file:line:col: error: ...``, within a wall bound.

Mutants come from tests/fuzz_mutants.py (byte-, YAML- and include-level operators); those
the loader must refuse by construction (``reject == "load"``) must end in exit 2.  Runs
in-process through ``adl_exec.cli.main`` (the code path of the command), one case at a time
under ``signal.setitimer``; ``derandomize`` makes every run draw the same cases.
benchmarks/fuzz_files.py counts escapes, hangs and accepted invalid files over 10 000.
"""

from __future__ import annotations

import contextlib
import io
import re
import signal
from pathlib import Path

import fuzz_mutants as fm
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from adl_exec.cli import main
from adl_exec.registry import SkillRegistry

ROOT = Path(__file__).resolve().parent.parent
POSITIONED = re.compile(r"^\S+:\d+:\d+: error: ")
BOUND_S = 30.0   # wall seconds per case: a hang, not a slow machine (cases take ~0.05 s)
CASES = st.tuples(st.sampled_from(fm.SHIPPED), st.sampled_from(sorted(fm.OPERATORS)),
                  st.integers(0, 2 ** 32 - 1))
SETTINGS = {"derandomize": True, "deadline": None, "database": None,
            "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large]}


class CaseOverBound(BaseException):
    """A case ran past BOUND_S (a BaseException: the CLI's handlers must not swallow it)."""


def _over_bound(signum: int, frame: object) -> None:
    raise CaseOverBound(f"a case took more than {BOUND_S} s")


@pytest.fixture(scope="module")
def sandbox(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return fm.make_sandbox(ROOT, tmp_path_factory.mktemp("fuzz"))


@pytest.fixture(scope="module")
def skills() -> SkillRegistry:
    return SkillRegistry()


@pytest.fixture(scope="module")
def texts(sandbox: Path) -> dict[str, str]:
    return fm.read_sources(sandbox)


def check_case(sandbox: Path, skills: SkillRegistry, texts: dict[str, str],
               case: tuple[str, str, int]) -> None:
    mutant = fm.mutate(texts, *case)
    target = sandbox / mutant.target
    target.write_bytes(mutant.data)
    err = io.StringIO()
    old = signal.signal(signal.SIGALRM, _over_bound)
    signal.setitimer(signal.ITIMER_REAL, BOUND_S)
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            rc = main(["validate", "--allow", str(sandbox), str(target)], registry=skills)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    lines = [ln for ln in err.getvalue().splitlines() if ln.strip()]
    what = f"{mutant.operator} on {mutant.source}: exit {rc}\n{err.getvalue()[:1500]}"
    assert rc in (0, 2), what
    if rc == 2:
        assert lines and all(POSITIONED.match(ln) for ln in lines), what
    if mutant.reject == "load":
        assert rc == 2, f"accepted a mutant the loader must refuse: {what}"


def test_shipped_sources_validate_in_the_sandbox(sandbox, skills):
    rc = main(["validate", "--allow", str(sandbox), *(str(sandbox / s) for s in fm.SHIPPED)],
              registry=skills)
    assert rc == 0


@settings(max_examples=300, **SETTINGS)
@given(case=CASES)
def test_mutants_end_positioned_or_accepted(sandbox, skills, texts, case):
    check_case(sandbox, skills, texts, case)


@pytest.mark.slow
@settings(max_examples=10_000, **SETTINGS)
@given(case=CASES)
def test_many_mutants_end_positioned_or_accepted(sandbox, skills, texts, case):
    check_case(sandbox, skills, texts, case)
