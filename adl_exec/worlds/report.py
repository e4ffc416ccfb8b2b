"""Pydantic's validation errors as positioned SpecErrors: ``file:line:col: found X, expected Y``.

Each pydantic error has a location (a tuple of keys and indices, plus the discriminator tags of
randomised numbers, dropped here), a type and its context; the location is looked up in the
document's position table, unknown keys point at the key itself with a did-you-mean, and a
required key the author evidently misspelt is not reported a second time as missing.
"""

from __future__ import annotations

import re
import types
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel, ValidationError

from adl_exec.errors import SpecError, did_you_mean
from adl_exec.worlds.fields import NUMBER_TAG, PROBLEM, RANDOMISED_TAG, Problem, short
from adl_exec.yamlpos import Doc, PathKey

TYPE_WORDS = {"float_type": "a number", "int_type": "an integer", "bool_type": "true or false",
              "string_type": "text", "model_type": "a mapping", "dict_type": "a mapping",
              "model_attributes_type": "a mapping", "list_type": "a list",
              "finite_number": "a finite number", "string_too_short": "non-empty text",
              "string_pattern_mismatch": "a name of letters, digits and _ (not starting with "
                                         "a digit)"}
BOUND_WORDS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
               "less_than_equal": "<="}


def _alternatives(annotation: Any) -> list[Any]:
    """The concrete types an annotation allows (Annotated and unions unwrapped)."""
    origin = get_origin(annotation)
    if origin is Annotated:
        return _alternatives(get_args(annotation)[0])
    if origin in (Union, types.UnionType):
        return [t for a in get_args(annotation) for t in _alternatives(a)]
    return [annotation]


def _is_model(t: Any) -> bool:
    return isinstance(t, type) and issubclass(t, BaseModel)


def section_at(root: type[BaseModel], loc: PathKey) -> type[BaseModel] | None:
    """The section model that validates the mapping at ``loc`` (None: not a section)."""
    alts: list[Any] = [root]
    for part in loc:
        nxt: list[Any] = []
        for t in alts:
            origin = get_origin(t)
            if _is_model(t) and part in t.model_fields:
                nxt += _alternatives(t.model_fields[part].annotation)
            elif origin is dict:
                nxt += _alternatives(get_args(t)[1])
            elif origin is list and isinstance(part, int):
                nxt += _alternatives(get_args(t)[0])
        alts = nxt
    return next((t for t in alts if _is_model(t)), None)


def label(loc: PathKey) -> str:
    """``feeding.distractors[0].kind`` for a location."""
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "the world"


def _for(loc: PathKey) -> str:
    """``for width in door``: which value a message is about."""
    if not loc:
        return ""
    if isinstance(loc[-1], int) or len(loc) == 1:
        return f" for {label(loc)}"
    return f" for {loc[-1]} in {label(loc[:-1])}"


def _bound(kind: str, ctx: dict[str, Any]) -> str:
    op = BOUND_WORDS[kind]
    limit = next(iter(ctx.values()))
    if limit == 0 and op in (">", ">="):
        return "a positive number" if op == ">" else "a non-negative number"
    shown = f"{limit:g}" if isinstance(limit, int | float) else str(limit)
    return f"a number {op} {shown}"


class Translator:
    """Turns one ValidationError into SpecErrors for one document."""

    def __init__(self, doc: Doc, root: type[BaseModel], not_read: dict[str, str] | None = None,
                 base: PathKey = (), title: str = "") -> None:
        self.doc, self.root, self.base = doc, root, base
        self.pre: PathKey = (title,) if title else ()   # messages name the entity: door.width
        self.not_read = not_read or {}    # top-level key -> why it is refused (a hint)

    def err(self, path: PathKey, found: str, expected: str = "", hint: str = "",
            key: bool = False) -> SpecError:
        return self.doc.error(self.base + tuple(path), found, expected, hint, key=key)

    def unknown_key(self, loc: PathKey) -> tuple[SpecError, str]:
        parent, key = loc[:-1], loc[-1]
        section = section_at(self.root, parent)
        allowed = list(section.model_fields) if section else []
        hint = did_you_mean(str(key), allowed)
        if not parent and not self.pre:      # an old section's name, perhaps misspelt
            hint = hint or did_you_mean(str(key), list(self.not_read))
            old = key if key in self.not_read else (
                hint.split("'")[1] if hint.startswith("did you mean") else "")
            if old in self.not_read:
                hint = (f"{hint} " if old != key else "") + self.not_read[old]
        where = "unknown top-level key" if not self.pre + parent else "unknown key"
        scope = self.pre + parent
        found = f"{where} {short(key)}" + (f" in {label(scope)}" if scope else "")
        expected = "one of " + ", ".join(allowed) if allowed else "no other keys"
        suggestion = hint.split("'")[1] if hint.startswith("did you mean") else ""
        return self.err(loc, found, expected, hint, key=True), suggestion

    def translate(self, exc: ValidationError) -> list[SpecError]:
        out: list[SpecError] = []
        entries = []
        for e in exc.errors(include_url=False):
            raw = tuple(e["loc"])
            loc = tuple(p for p in raw if p not in (NUMBER_TAG, RANDOMISED_TAG))
            entries.append((loc, raw, e))
        suggested: set[PathKey] = set()      # (parent + suggested key) of every unknown key
        for loc, _raw, e in entries:
            if e["type"] == "extra_forbidden":
                error, suggestion = self.unknown_key(loc)
                out.append(error)
                if suggestion:
                    suggested.add(loc[:-1] + (suggestion,))
        missing: dict[PathKey, list[str]] = {}   # parent -> required keys it lacks
        for loc, raw, e in entries:
            if e["type"] == "missing":
                if loc not in suggested:          # else reported once, as the misspelt key
                    missing.setdefault(loc[:-1], []).append(str(loc[-1]))
            elif e["type"] != "extra_forbidden":
                out.extend(self.one(loc, raw, dict(e)))   # pydantic's ErrorDetails TypedDict
        out.extend(self.missing(parent, keys) for parent, keys in missing.items())
        return out

    def missing(self, parent: PathKey, keys: list[str]) -> SpecError:
        """One error per mapping for all the required keys it lacks (one position each)."""
        what = "a world" if not self.pre + parent else label(self.pre + parent)
        names = ", ".join(f"'{k}'" for k in keys)
        wanted = ", ".join(f"'{k}:'" for k in keys)
        return self.err(parent, f"{what} without {names}",
                        f"a {wanted} key" if len(keys) == 1 else f"the keys {wanted}")

    def one(self, loc: PathKey, raw: PathKey, e: dict[str, Any]) -> list[SpecError]:
        kind, ctx, value = e["type"], e.get("ctx") or {}, e.get("input")
        if kind == PROBLEM:
            return [self.problem(loc, p) for p in ctx.get("problems", ())]
        if kind == "invalid_key":    # a mapping key that is not text (``1: x``)
            scope = self.pre + loc[:-1]
            return [self.err(loc, f"key {short(loc[-1])}", "a key written as text"
                             + (f" in {label(scope)}" if scope else ""), key=True)]
        if "[key]" in loc:           # a bad mapping key (e.g. a config name with a space)
            at = loc[:loc.index("[key]")]
            word = TYPE_WORDS.get(kind, e["msg"])
            return [self.err(at, f"key {short(at[-1])}", f"{word} as a key in "
                             f"{label(self.pre + at[:-1])}", key=True)]
        if kind == "literal_error":
            options = re.findall(r"'([^']*)'", str(ctx.get("expected", "")))
            hint = did_you_mean(value, options) if isinstance(value, str) else ""
            return [self.err(loc, short(value), f"{ctx.get('expected')}{_for(self.pre + loc)}",
                             hint)]
        if kind in BOUND_WORDS:
            return [self.err(loc, short(value), _bound(kind, ctx) + _for(self.pre + loc))]
        if kind == "float_type" and NUMBER_TAG in raw:
            expected = "a number or {nominal: N, range: R}"
        elif kind == "string_too_long":
            expected = f"text of at most {ctx.get('max_length')} characters"
        elif kind in ("too_long", "too_short"):
            n = ctx.get("max_length", ctx.get("min_length"))
            expected = f"a list of {'at most' if kind == 'too_long' else 'at least'} {n} items"
        else:
            expected = TYPE_WORDS.get(kind, str(e["msg"]).lower())
        return [self.err(loc, short(value), expected + _for(self.pre + loc))]

    def problem(self, loc: PathKey, p: Problem) -> SpecError:
        at = loc + tuple(p.at)
        return self.err(at, p.found, p.expected.replace("{for}", _for(self.pre + at)), p.hint)
