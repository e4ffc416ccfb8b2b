"""Trigger matching and the JSON-lines event log."""

import json

import numpy as np
import pytest
from core_fakes import *  # noqa: F403  (pytest fixtures: backend, fixtures, registry, script)

from adl_exec.events import EventLog
from adl_exec.triggers import NoTaskMatch, TaskEntry, discover_tasks, match_task, normalise

TASKS = [TaskEntry("open_door", "trees/open_door.yaml",
                   ["open the door", "open door", "please open the door", "door"]),
         TaskEntry("drink", "trees/drink.yaml", ["give me a drink", "drink"])]


def test_normalise():
    assert normalise("  Please, OPEN the door!! ") == "please open the door"


@pytest.mark.parametrize("text, task", [
    ("open the door", "open_door"),
    ("Open the door!", "open_door"),
    ("could you please open the door now", "open_door"),
    ("I want a drink", "drink"),
    ("drink", "drink"),
    ("open_door", "open_door"),
])
def test_matching(text, task):
    assert match_task(text, TASKS).task == task


def test_longest_phrase_wins():
    tasks = [TaskEntry("a", "a.yaml", ["door"]), TaskEntry("b", "b.yaml", ["close the door"])]
    assert match_task("close the door please", tasks).task == "b"


def test_no_match_suggests():
    with pytest.raises(NoTaskMatch) as info:
        match_task("opne teh dor", TASKS)
    assert "open the door" in info.value.suggestions
    assert str(info.value).startswith('no task matches "opne teh dor"; did you mean: "')


def test_tree_path_and_discovery(fixtures):
    entries = discover_tasks(fixtures)
    assert {e.task for e in entries} == {"test_door", "include_test"}
    assert match_task(str(fixtures / "door_task.yaml"), []).path == fixtures / "door_task.yaml"


def test_event_log_lines_are_json_and_flushed(tmp_path):
    path = tmp_path / "ev.jsonl"
    clock = [1.5]
    log = EventLog(path, sim_clock=lambda: clock[0])
    log.event("run_start", task="t")
    log.event("skill_call", skill="s", outputs={"q": np.arange(3.0)}, odd=object())
    lines = path.read_text().splitlines()  # read while the log is still open
    assert len(lines) == 2
    recs = [json.loads(line) for line in lines]
    assert recs[0]["kind"] == "run_start" and recs[0]["t_sim"] == 1.5 and "t_wall" in recs[0]
    assert recs[1]["outputs"] == {"q": [0.0, 1.0, 2.0]} and recs[1]["odd"] == "<object>"
    log.close()
