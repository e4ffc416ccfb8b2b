"""The text of a primitive plan: a list of quoted calls, ``['grasp(mug)', 'release()']`` (or
the same as a JSON file).  A hand-written tokenizer (never ``eval``); every call keeps the line
and column it was written at, for errors."""

from __future__ import annotations

from dataclasses import dataclass

from adl_exec.errors import SpecError, SpecErrors
from adl_exec.grammar import Call, GrammarError, parse_call

MAX_PLAN_CHARS = 20_000
MAX_STEPS = 64


@dataclass(frozen=True)
class Step:
    """One primitive call of the plan, where it was written (1-based line and column)."""

    index: int          # 1-based position in the list
    call: Call
    line: int
    col: int

    def __str__(self) -> str:
        return f"{self.call.name}({', '.join(str(a) for a in self.call.args)})"


def _position(text: str, offset: int) -> tuple[int, int]:
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def parse_plan(text: str, source: str = "--plan") -> list[Step]:
    """The steps of ``text``; SpecErrors (``source:line:col``) for anything but a list of
    quoted primitive calls."""
    errors = SpecErrors()

    def err(offset: int, found: str, expected: str) -> SpecErrors:
        line, col = _position(text, offset)
        errors.add(SpecError(source, line, col, found, expected))
        return errors

    if len(text) > MAX_PLAN_CHARS:
        raise err(0, f"a plan of {len(text)} characters", f"at most {MAX_PLAN_CHARS}")
    i, n = 0, len(text)

    def skip() -> int:
        j = i
        while j < n and text[j] in " \t\r\n":
            j += 1
        return j

    i = skip()
    if i >= n or text[i] != "[":
        raise err(i, f"{text[i]!r}" if i < n else "an empty plan",
                  "a list of quoted calls, e.g. ['grasp(mug)', 'release()']")
    i += 1
    steps: list[Step] = []
    while True:
        i = skip()
        if i < n and text[i] == "]" :
            i += 1
            break
        if i >= n or text[i] not in "'\"":
            raise err(i, f"{text[i]!r}" if i < n else "the end of the plan",
                      "a quoted call or ']'")
        quote, start = text[i], i + 1
        end = text.find(quote, start)
        if end < 0 or "\n" in text[start:end]:
            raise err(i, "an unterminated string", f"a closing {quote}")
        body = text[start:end]
        try:
            call = parse_call(body)
        except GrammarError as exc:
            raise err(start + exc.col, f"{exc.message} in {body!r}",
                      "a call such as grasp(mug) or release()") from None
        if call.negated:
            raise err(start, f"'not' in {body!r}", "a primitive call")
        line, col = _position(text, start)
        steps.append(Step(len(steps) + 1, call, line, col))
        if len(steps) > MAX_STEPS:
            raise err(start, f"more than {MAX_STEPS} steps", f"at most {MAX_STEPS}")
        i = skip_after = end + 1
        i = skip()
        if i < n and text[i] == ",":
            i += 1
        elif i < n and text[i] == "]":
            continue
        else:
            raise err(i if i < n else skip_after, f"{text[i]!r}" if i < n
                      else "the end of the plan", "',' or ']'")
    i = skip()
    if i < n:
        raise err(i, f"{text[i:i + 20]!r} after the list", "nothing after ']'")
    if not steps:
        raise err(0, "an empty plan", "at least one primitive call")
    return steps
