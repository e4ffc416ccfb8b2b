"""Load YAML into plain Python values while remembering where every key and value was written.

Validation needs file:line:col for each offending node; pyyaml's composer keeps marks on its
node graph, so we compose, convert to dicts/lists/scalars and keep a side table of positions
keyed by the path of the value (a tuple of mapping keys and list indices).

Whatever a file holds, loading it ends in data or a positioned ``SpecErrors``: control
characters, bad scalars (``2001-13-45``, ``!!timestamp soon``), complex keys, duplicate keys,
non-finite or huge numbers, and the bounds on nesting (``MAX_DEPTH``) and on values after
alias expansion (``MAX_NODES``, so an alias bomb stops early), all point at file:line:col.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from adl_exec.confine import AllowedRoots, check_path, read_text_bounded
from adl_exec.errors import SpecError, SpecErrors

PathKey = tuple[Any, ...]


@dataclass(frozen=True)
class Mark:
    """1-based start of a node; ``quoted`` tells that the text starts one column later."""

    line: int
    col: int
    quoted: bool = False


@dataclass
class Doc:
    """A loaded YAML file: its data and the positions of every value (and mapping key)."""

    file: str
    data: Any
    values: dict[PathKey, Mark] = field(default_factory=dict)
    keys: dict[PathKey, Mark] = field(default_factory=dict)

    def mark(self, path: PathKey, key: bool = False) -> Mark:
        """Position of the value (or key) at ``path``, falling back to the nearest ancestor."""
        table = self.keys if key else self.values
        p = tuple(path)
        while p:
            if p in table:
                return table[p]
            if p in self.values:
                return self.values[p]
            p = p[:-1]
        return self.values.get((), Mark(1, 1))

    def error(self, path: PathKey, found: str, expected: str = "", hint: str = "",
              key: bool = False, offset: int = 0) -> SpecError:
        """A SpecError at ``path``; ``offset`` is a 0-based column inside a scalar's text."""
        m = self.mark(path, key)
        return SpecError(self.file, m.line, m.col + offset + (1 if m.quoted else 0),
                         found, expected, hint)


def _rejoin_calls(node: yaml.SequenceNode, text: str) -> list[yaml.Node]:
    """Undo YAML's comma split of calls in flow lists: ``[At(g, p1)]`` -> one item.

    In a flow sequence ``[Empty(g), At(g, p1)]`` YAML sees three items ("At(g" and "p1)");
    plain scalars are merged back, from the source text, until their parentheses balance.
    """
    items: list[yaml.Node] = []
    pending: list[yaml.ScalarNode] = []
    depth = 0
    for n in node.value:
        plain = isinstance(n, yaml.ScalarNode) and n.style is None
        if not pending and not (plain and n.value.count("(") > n.value.count(")")):
            items.append(n)
            continue
        if not plain:  # cannot merge: give up and keep the split items
            items.extend(pending)
            pending, depth = [], 0
            items.append(n)
            continue
        pending.append(n)
        depth += n.value.count("(") - n.value.count(")")
        if depth <= 0:
            first, last = pending[0], pending[-1]
            src = text[first.start_mark.index:last.end_mark.index]
            items.append(yaml.ScalarNode("tag:yaml.org,2002:str", src, first.start_mark,
                                         last.end_mark, style=None))
            pending, depth = [], 0
    items.extend(pending)
    return items


MAX_DEPTH = 64          # levels of nested mappings/lists; the shipped files use under 20
MAX_NODES = 50_000      # values after expanding aliases; the shipped files have under 1 000
MAX_INT = 2 ** 53       # larger integers are not exact as floats and mean nothing in a spec


class _Limit(Exception):
    """A bound was crossed; carries the positioned error and ends the load."""

    def __init__(self, error: SpecError) -> None:
        super().__init__(str(error))
        self.error = error


class _BoundedLoader(yaml.SafeLoader):
    """pyyaml's safe loader whose composer (recursive) stops at ``MAX_DEPTH`` levels."""

    def __init__(self, text: str, file: str) -> None:
        super().__init__(text)
        self.file = file
        self.depth = 0

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node:
        self.depth += 1
        try:
            if self.depth > MAX_DEPTH:
                m = self.peek_event().start_mark
                raise _Limit(SpecError(self.file, m.line + 1, m.column + 1,
                                       f"nesting deeper than {MAX_DEPTH} levels",
                                       f"at most {MAX_DEPTH} nested mappings or lists"))
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1


def _at(file: str, node: yaml.Node) -> tuple[str, int, int]:
    return file, node.start_mark.line + 1, node.start_mark.column + 1


class _Converter:
    """Node graph -> plain values with positions, bounded: every alias use counts its nodes
    again (so an alias bomb stops at ``MAX_NODES``), an alias inside itself is an error, and
    bad scalars, duplicate keys and non-finite or huge numbers are positioned errors."""

    def __init__(self, doc: Doc, loader: yaml.SafeLoader, text: str) -> None:
        self.doc, self.loader, self.text = doc, loader, text
        self.errors = SpecErrors()
        self.count = 0
        self.open: set[int] = set()

    def err(self, node: yaml.Node, found: str, expected: str = "", hint: str = "") -> None:
        self.errors.add(SpecError(*_at(self.doc.file, node), found, expected, hint))

    def scalar(self, node: yaml.Node) -> Any:
        """The constructed scalar (None after a positioned error)."""
        try:
            value = self.loader.construct_object(node, deep=True)
        except yaml.MarkedYAMLError as exc:
            self.err(node, f"invalid YAML value: {exc.problem or exc.context or 'bad value'}")
            return None
        except Exception as exc:  # constructors raise anything on bad text (2001-13-45)
            tag = node.tag.rsplit(":", 1)[-1]
            why = f" ({str(exc)[:80]})" if isinstance(exc, ValueError) else ""
            self.err(node, f"a value that is not a valid {tag}{why}",
                     f"a valid {tag} or quoted text")
            return None
        if isinstance(value, float) and not math.isfinite(value):
            self.err(node, f"the non-finite number {value}", "a finite number")
            return None
        if isinstance(value, int) and not isinstance(value, bool) and abs(value) > MAX_INT:
            self.err(node, f"an integer of {len(str(abs(value)))} digits",
                     f"an integer of at most {MAX_INT} in size")
            return None
        return value

    def key(self, knode: yaml.Node) -> Any:
        if not isinstance(knode, yaml.ScalarNode):
            self.err(knode, f"a {'list' if isinstance(knode, yaml.SequenceNode) else 'mapping'}"
                     " as a mapping key", "a plain name or number as the key")
            return None
        return self.scalar(knode)

    def convert(self, node: yaml.Node, path: PathKey) -> Any:
        self.count += 1
        if self.count > MAX_NODES:
            raise _Limit(SpecError(*_at(self.doc.file, node), f"more than {MAX_NODES} values "
                                   "(aliases expanded)", f"at most {MAX_NODES}",
                                   "an alias bomb? use fewer aliases"))
        if len(path) > MAX_DEPTH:
            raise _Limit(SpecError(*_at(self.doc.file, node), f"nesting deeper than "
                                   f"{MAX_DEPTH} levels (aliases expanded)",
                                   f"at most {MAX_DEPTH} nested mappings or lists"))
        self.doc.values[path] = Mark(node.start_mark.line + 1, node.start_mark.column + 1,
                                     isinstance(node, yaml.ScalarNode)
                                     and node.style in ("'", '"'))
        if isinstance(node, yaml.ScalarNode):
            return self.scalar(node)
        if id(node) in self.open:
            raise _Limit(SpecError(*_at(self.doc.file, node), "an alias inside its own anchor",
                                   "an alias to a value defined before it"))
        self.open.add(id(node))
        try:
            if isinstance(node, yaml.MappingNode):
                return self.mapping(node, path)
            items = _rejoin_calls(node, self.text) if node.flow_style else node.value
            return [self.convert(n, path + (i,)) for i, n in enumerate(items)]
        finally:
            self.open.discard(id(node))

    def mapping(self, node: yaml.MappingNode, path: PathKey) -> dict[Any, Any]:
        out: dict[Any, Any] = {}
        first: dict[Any, yaml.Node] = {}
        for knode, vnode in node.value:
            key = self.key(knode)
            if key in first:
                m = first[key].start_mark
                self.err(knode, f"duplicate key {key!r} (first at line {m.line + 1})",
                         "each key once per mapping")
                continue
            first[key] = knode
            self.doc.keys[path + (key,)] = Mark(knode.start_mark.line + 1,
                                                knode.start_mark.column + 1)
            out[key] = self.convert(vnode, path + (key,))
        return out


def _reader_error(exc: yaml.reader.ReaderError, text: str, file: str) -> SpecError:
    """A ReaderError (a control character) at its line and column."""
    pos = min(max(exc.position, 0), len(text))
    line = text.count("\n", 0, pos) + 1
    col = pos - (text.rfind("\n", 0, pos) + 1) + 1
    char = exc.character if isinstance(exc.character, str) else chr(exc.character)
    return SpecError(file, line, col, f"the control character U+{ord(char):04X}",
                     "printable text (write it as an escape in double quotes)")


def parse_yaml(text: str, file: str) -> Doc:
    """Parse YAML text; every problem (syntax, bad value, a bound) is a positioned SpecErrors."""
    doc = Doc(file, None)
    try:
        loader = _BoundedLoader(text, file)
    except yaml.reader.ReaderError as exc:
        raise SpecErrors([_reader_error(exc, text, file)]) from None
    conv = _Converter(doc, loader, text)
    try:
        node = loader.get_single_node()
        if node is not None:
            doc.data = conv.convert(node, ())
    except _Limit as exc:
        raise SpecErrors([exc.error]) from None
    except yaml.reader.ReaderError as exc:
        raise SpecErrors([_reader_error(exc, text, file)]) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        problem = exc.problem or exc.context or "invalid YAML"
        if exc.context and exc.problem:
            problem = f"{problem} ({exc.context})"
        raise SpecErrors([SpecError(file, line, col, f"invalid YAML: {problem}")]) from None
    except yaml.YAMLError as exc:
        raise SpecErrors([SpecError(file, 1, 1, f"invalid YAML: {exc}")]) from None
    except RecursionError:  # a backstop: the bounds above should make this unreachable
        raise SpecErrors([SpecError(file, 1, 1, "nesting too deep to read",
                                    f"at most {MAX_DEPTH} levels")]) from None
    finally:
        loader.dispose()
    conv.errors.raise_if_any()
    return doc


def load_yaml(path: str | Path, roots: AllowedRoots | None = None) -> Doc:
    """Read (bounded, regular files only) and parse a YAML file.

    With ``roots`` the path must lie under one of them.  A refused, missing or unreadable
    file raises ``UnreadableFile`` (at the file's 1:1) so a referring file can point at its
    reference instead."""
    if roots is not None:
        check_path(path, roots)
    name = str(path)
    return parse_yaml(read_text_bounded(name), name)
