"""A tiny grammar for atoms and calls, e.g. ``not In(handle, gripper)`` or ``turn(h, g, 45)``.

Hand-written tokenizer + recursive parser (never ``eval``): the tree and domain files are
data, and a typo must come back as a message with the column where it happened.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any


class GrammarError(ValueError):
    """A parse error at 0-based column ``col`` of the parsed text."""

    def __init__(self, message: str, col: int) -> None:
        super().__init__(message)
        self.message = message
        self.col = col


@dataclass(frozen=True)
class Sym:
    """A symbol: an object name or a variable bound at run time."""

    name: str

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class Lit:
    """A literal number or string written in the call."""

    value: Any

    def __str__(self) -> str:
        return repr(self.value) if isinstance(self.value, str) else str(self.value)


Arg = Sym | Lit


@dataclass(frozen=True)
class Call:
    """``[not] name(args...)``; ``cols`` holds each arg's 0-based column (for messages)."""

    name: str
    args: tuple[Arg, ...] = ()
    negated: bool = False
    cols: tuple[int, ...] = field(default=(), compare=False, repr=False)
    name_col: int = field(default=0, compare=False, repr=False)

    def __str__(self) -> str:
        text = f"{self.name}({', '.join(str(a) for a in self.args)})"
        return f"not {text}" if self.negated else text

    def substitute(self, mapping: dict[str, Arg]) -> Call:
        """The call with every symbol in ``mapping`` replaced (params -> actual args)."""
        args = tuple(mapping.get(a.name, a) if isinstance(a, Sym) else a for a in self.args)
        return Call(self.name, args, self.negated, self.cols, self.name_col)


_TOKEN = re.compile(r"""
    (?P<ws>\s+)
  | (?P<num>-?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?)
  | (?P<ident>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<str>"(?:[^"\\]|\\.)*"|'(?:[^'\\]|\\.)*')
  | (?P<punct>[(),])
""", re.VERBOSE)


def tokenize(text: str) -> list[tuple[str, str, int]]:
    """(kind, text, column) tokens; kinds: num, ident, str, punct, end."""
    tokens, pos = [], 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m:
            if text[pos] in "\"'":
                raise GrammarError("unterminated string", pos)
            raise GrammarError(f"unexpected character {text[pos]!r}", pos)
        if m.lastgroup != "ws":
            tokens.append((m.lastgroup or "", m.group(), pos))
        pos = m.end()
    tokens.append(("end", "", len(text)))
    return tokens


def _literal(kind: str, text: str) -> Lit:
    if kind == "num":
        return Lit(float(text) if any(c in text for c in ".eE") else int(text))
    body = text[1:-1]
    return Lit(re.sub(r"\\(.)", r"\1", body))


def _describe(tok: tuple[str, str, int]) -> str:
    return "end of text" if tok[0] == "end" else repr(tok[1])


def parse_call(text: str) -> Call:
    """Parse ``[not] Name(arg, ...)`` (``Name`` alone means no args)."""
    if not isinstance(text, str):
        raise GrammarError(f"expected a call written as text, found {type(text).__name__}", 0)
    toks = tokenize(text)
    i = 0
    negated = False
    if toks[i][0] == "ident" and toks[i][1] == "not":
        negated, i = True, i + 1
    kind, name, name_col = toks[i]
    if kind != "ident" or name == "not":
        raise GrammarError(f"expected a name, found {_describe(toks[i])}", name_col)
    i += 1
    args: list[Arg] = []
    cols: list[int] = []
    if toks[i][1] == "(":
        i += 1
        if toks[i][1] == ")":
            i += 1
        else:
            while True:
                kind, tx, col = toks[i]
                if kind == "ident":
                    args.append(Sym(tx))
                elif kind in ("num", "str"):
                    args.append(_literal(kind, tx))
                else:
                    raise GrammarError(f"expected an argument, found {_describe(toks[i])}", col)
                cols.append(col)
                i += 1
                if toks[i][1] == ",":
                    i += 1
                    continue
                if toks[i][1] == ")":
                    i += 1
                    break
                raise GrammarError(f"expected ',' or ')', found {_describe(toks[i])}", toks[i][2])
    if toks[i][0] != "end":
        raise GrammarError(f"unexpected {_describe(toks[i])} after the call", toks[i][2])
    return Call(name, tuple(args), negated, tuple(cols), name_col)


def parse_arg(text: str) -> Arg:
    """One argument alone: identifier -> Sym, number or quoted string -> Lit."""
    toks = tokenize(text)
    if len(toks) != 2:
        col = toks[min(1, len(toks) - 1)][2]
        raise GrammarError("expected one symbol, number or quoted string", col)
    kind, tx, col = toks[0]
    if kind == "ident":
        return Sym(tx)
    if kind in ("num", "str"):
        return _literal(kind, tx)
    raise GrammarError(f"expected a symbol or literal, found {tx!r}", col)
