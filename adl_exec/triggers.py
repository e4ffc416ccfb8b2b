"""Match a command ("please open the door") to a task tree by its ``triggers:`` phrases."""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field
from pathlib import Path

from adl_exec.errors import SpecErrors
from adl_exec.yamlpos import load_yaml


def default_trees_dir() -> Path:
    """The ``trees/`` folder beside the package (the repository root)."""
    return Path(__file__).resolve().parents[1] / "trees"


def normalise(text: str) -> str:
    """Lowercase, punctuation to spaces, single spaces."""
    return " ".join(re.sub(r"[^\w\s]", " ", text.lower()).split())


@dataclass
class TaskEntry:
    task: str
    path: Path
    triggers: list[str] = field(default_factory=list)


class NoTaskMatch(LookupError):
    """No task matches the command; ``suggestions`` are the closest trigger phrases."""

    def __init__(self, text: str, suggestions: list[str]) -> None:
        self.text = text
        self.suggestions = suggestions
        hint = ("; did you mean: " + ", ".join(f'"{s}"' for s in suggestions)) if suggestions \
            else ""
        super().__init__(f'no task matches "{text}"{hint}')


def discover_tasks(trees_dir: str | Path) -> list[TaskEntry]:
    """Task trees (files with ``task:`` and ``tree:``) in ``trees_dir``; others are skipped."""
    out = []
    for p in sorted(Path(trees_dir).glob("*.y*ml")):
        try:   # bounded and non-blocking: a FIFO, a huge or malformed file is skipped
            data = load_yaml(p).data
        except SpecErrors:
            continue
        if isinstance(data, dict) and "task" in data and "tree" in data:
            trig = data.get("triggers") or []
            out.append(TaskEntry(str(data["task"]), p,
                                 [str(t) for t in trig] if isinstance(trig, list) else []))
    return out


def match_task(text: str, tasks: list[TaskEntry]) -> TaskEntry:
    """The task for ``text``: a tree path, a task name, an exact phrase, or the longest phrase
    contained in the text.  Raises NoTaskMatch with suggestions otherwise."""
    p = Path(text)
    if p.suffix in (".yaml", ".yml") and p.is_file():
        return TaskEntry(p.stem, p)
    for t in tasks:
        if text.strip() == t.task:
            return t
    said = normalise(text)
    best: tuple[int, TaskEntry] | None = None
    for t in tasks:
        for phrase in t.triggers:
            ph = normalise(phrase)
            if not ph:
                continue
            if ph == said:
                return t
            if re.search(rf"\b{re.escape(ph)}\b", said) and (best is None or len(ph) > best[0]):
                best = (len(ph), t)
    if best:
        return best[1]
    phrases = {normalise(ph): ph for t in tasks for ph in t.triggers}
    close = difflib.get_close_matches(said, list(phrases), n=3, cutoff=0.3)
    suggestions = [phrases[c] for c in close] or [ph for t in tasks for ph in t.triggers[:1]][:3]
    raise NoTaskMatch(text, suggestions)
