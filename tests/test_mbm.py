"""benchmarks/mbm.py: MotionBenchMaker problems load as written, the harness runs end to end
and writes its report, and a planner that raises is a recorded failure, not a crash."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from adl_exec.errors import SpecErrors  # noqa: E402
from benchmarks import mbm  # noqa: E402
from benchmarks.mbm_problems import load_problem, load_problems  # noqa: E402
from benchmarks.mbm_stats import summarise  # noqa: E402

# the full set beside the checkout when there is one, else the suite's copy of problems 1-2
MBM = ROOT.parent / "shared" / "benchmarks" / "mbm_panda"
if not MBM.is_dir():
    MBM = ROOT / "tests" / "fixtures" / "mbm_panda"
needs_data = pytest.mark.skipif(not MBM.is_dir(), reason=f"no MotionBenchMaker data at {MBM}")
START = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
# problem 1 of each scenario: primitives in the scene, goal joint values (rad, 4 decimals)
FIRST = {
    "bookshelf_small": (7, [1.489, -0.1467, -2.885, -2.1746, 2.7099, 2.3532, 1.062]),
    "bookshelf_tall": (15, [-2.7783, -0.759, -2.4919, -2.1355, 2.8973, 2.0248, 0.4576]),
    "box": (7, [0.4534, 1.7628, 0.1941, -0.8668, -0.3799, 2.6069, -0.1899]),
    "table_pick": (12, [-1.4511, -0.951, 2.419, -1.1391, -2.6474, 2.8246, 0.887]),
}


@needs_data
@pytest.mark.parametrize("scenario", sorted(FIRST))
def test_first_problem_of_each_scenario(scenario: str) -> None:
    folder = MBM / f"{scenario}_panda"
    pr = load_problem(scenario, 1, folder / "scene0001.yaml", folder / "request0001.yaml")
    n_objects, goal = FIRST[scenario]
    assert len(pr.primitives) == n_objects
    np.testing.assert_allclose(pr.q_start, START, atol=1e-9)
    np.testing.assert_allclose(pr.q_goal, goal, atol=6e-5)
    assert pr.fingers_start == (0.065, 0.065)
    assert frozenset(("panda_link0", "panda_link1")) in pr.acm_allowed
    assert frozenset(("panda_link0", "panda_hand")) not in pr.acm_allowed


@needs_data
def test_box_primitives_as_written() -> None:
    """MoveIt cylinder dimensions are [height, radius]; boxes are full sizes; poses x-y-z-w."""
    folder = MBM / "box_panda"
    pr = load_problem("box", 1, folder / "scene0001.yaml", folder / "request0001.yaml")
    by = {p.name: p for p in pr.primitives}
    can, base = by["Can1"], by["base"]
    assert (can.kind, can.dims) == ("cylinder", (0.14, 0.03))
    np.testing.assert_allclose(can.position, [0.5408380884576693, 0.3580155146897772,
                                              -0.3762264457751537])
    np.testing.assert_allclose(can.quat_xyzw, [0, 0, 0.07406844364750122, 0.9972531602635496])
    assert (base.kind, base.dims) == ("box", (0.7, 0.7, 0.04))


def test_bad_dimension_points_at_its_line(tmp_path: Path) -> None:
    (tmp_path / "scene0001.yaml").write_text(
        "world:\n  collision_objects:\n    - id: a\n      primitives:\n"
        "        - type: box\n          dimensions: [0.1, -0.2, 0.3]\n"
        "      primitive_poses:\n        - position: [0, 0, 0]\n"
        "          orientation: [0, 0, 0, 1]\n")
    (tmp_path / "request0001.yaml").write_text("start_state: {}\n")
    with pytest.raises(SpecErrors) as err:
        load_problems(tmp_path)
    where = f"{tmp_path / 'scene0001.yaml'}:6:23"
    assert f"{where}: error: found dimensions [0.1, -0.2, 0.3]" in str(err.value)
    assert mbm.main(["--problems", str(tmp_path), "--quiet"]) == 2


class Broken:
    """A stub planner that raises on every problem."""

    name = "broken"

    def set_scene(self, primitives: list) -> None:
        pass

    def plan(self, q_start: np.ndarray, q_goal: np.ndarray) -> dict:
        raise RuntimeError(f"boom at {np.round(q_goal[:2], 2).tolist()}")


@pytest.fixture(scope="module")
def two_problem_run(tmp_path_factory: pytest.TempPathFactory) -> dict:
    if not MBM.is_dir():
        pytest.skip(f"no MotionBenchMaker data at {MBM}")
    root = tmp_path_factory.mktemp("mbm")
    folder = root / "table_pick_panda"
    folder.mkdir()
    for k in (1, 2):
        for kind in ("scene", "request"):
            shutil.copy(MBM / "table_pick_panda" / f"{kind}{k:04d}.yaml", folder)
    out = root / "mbm.json"
    code = mbm.main(["--problems", str(root), "--out", str(out), "--budget", "10",
                     "--planners", "ours,ompl,mplib", "--mplib-python", str(root / "none"),
                     "--quiet"], extra_planners=[Broken()])
    assert code == 0
    return dict(json.loads(out.read_text()))


def test_two_problems_end_to_end(two_problem_run: dict) -> None:
    rep = two_problem_run
    assert rep["problems"] == 2 and rep["valid"] == 2
    assert set(rep["planners"]) == {"ours", "ompl", "mplib", "broken"}
    for name in ("ours", "ompl"):
        s = rep["planners"][name]
        assert (s["valid"], s["solved"], s["success_rate"]) == (2, 2, 1.0)
        for key in ("seed_ms_median", "seed_ms_p95", "total_ms_median", "total_ms_p95",
                    "total_ms_max"):
            assert s[key] >= 0.0
        assert s["total_ms_max"] >= s["total_ms_median"]
        assert s["path_length_rad_median"] > 0.0
    assert set(rep["scenarios"]) == {"table_pick"}
    assert rep["scenarios"]["table_pick"]["planners"]["ours"]["solved"] == 2
    for rec in rep["per_problem"]:
        ours = rec["planners"]["ours"]
        assert ours["goal_error_rad"] < 1e-6
        assert ours["clearance_m"] >= 0.0     # ours keeps out of every obstacle
        assert ours["total_ms"] >= ours["seed_ms"]


def test_unavailable_and_raising_planners_are_recorded(two_problem_run: dict) -> None:
    mp = two_problem_run["planners"]["mplib"]
    assert (mp["valid"], mp["solved"], mp["success_rate"]) == (2, 0, 0.0)
    assert mp["total_ms_median"] is None
    assert all("mplib unavailable: no mplib venv" in r for r in mp["failure_reasons"])
    broken = two_problem_run["planners"]["broken"]
    assert broken["solved"] == 0 and broken["failed"] == ["table_pick/0001", "table_pick/0002"]
    reasons = [r["planners"]["broken"]["reason"] for r in two_problem_run["per_problem"]]
    assert reasons[0].startswith("broken raised RuntimeError: boom at [-1.45, -0.95]")


def test_success_rate_counts_valid_problems_only() -> None:
    ok = {"ok": True, "seed_ms": 2.0, "total_ms": 5.0, "path_length_rad": 1.0,
          "clearance_m": 0.01}
    records = [{"scenario": "s", "index": 1, "valid": True, "invalid_reason": "",
                "planners": {"a": ok}},
               {"scenario": "s", "index": 2, "valid": True, "invalid_reason": "",
                "planners": {"a": {"ok": False, "reason": "no path 12", "seed_ms": 1.0,
                                   "total_ms": 9.0}}},
               {"scenario": "s", "index": 3, "valid": False,
                "invalid_reason": "goal: joint 4 at 0.0166 rad", "planners": {}}]
    rep = summarise(records, ["a"])
    s = rep["planners"]["a"]
    assert (s["valid"], s["solved"], s["success_rate"]) == (2, 1, 0.5)
    assert s["total_ms_max"] == 5.0           # times over solved problems only
    assert s["failure_reasons"] == {"no path #": 1}
    assert rep["invalid"]["count"] == 1
