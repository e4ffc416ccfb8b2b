"""``adl-exec run --plan PLAN``: PLAN is the list itself or a JSON file holding it."""

from __future__ import annotations

from pathlib import Path

from adl_exec.confine import check_path, current_roots, read_text_bounded
from adl_exec.primitives.check import check_plan
from adl_exec.primitives.expand import plan_tree
from adl_exec.primitives.plan_text import MAX_PLAN_CHARS, parse_plan
from adl_exec.primitives.vocabulary import DEFAULT_VOCABULARY, load_vocabulary

PLAN_ARG = "--plan"


def plan_source(arg: str) -> tuple[str, str]:
    """(text, name for errors) of ``--plan``: the list written out, or a file's contents."""
    if arg.lstrip().startswith("["):
        return arg, PLAN_ARG
    path = Path(arg)
    if not path.is_file():
        return arg, PLAN_ARG      # not a list and not a file: parse_plan says what it expected
    # under the allowed folders, bounded and regular, as every other input file
    check_path(path, current_roots([path]))
    return read_text_bounded(path, limit=4 * MAX_PLAN_CHARS), str(path)


def primitive_plan_tree(arg: str, world: str | None,
                        vocabulary: str | Path = DEFAULT_VOCABULARY) -> Path:
    """Parse, check and expand ``--plan``; the generated tree's path (SpecErrors: exit 2)."""
    text, source = plan_source(arg)
    steps = parse_plan(text, source)
    vocab = load_vocabulary(vocabulary)
    checked = check_plan(steps, vocab, source)
    return plan_tree(checked, vocab, Path(world) if world else None, source)
