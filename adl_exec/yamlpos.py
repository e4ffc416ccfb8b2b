"""Load YAML into plain Python values while remembering where every key and value was written.

Validation needs file:line:col for each offending node; pyyaml's composer keeps marks on its
node graph, so we compose, convert to dicts/lists/scalars and keep a side table of positions
keyed by the path of the value (a tuple of mapping keys and list indices).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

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


def _convert(node: yaml.Node, path: PathKey, doc: Doc, loader: yaml.SafeLoader,
             text: str) -> Any:
    doc.values[path] = Mark(node.start_mark.line + 1, node.start_mark.column + 1,
                            isinstance(node, yaml.ScalarNode) and node.style in ("'", '"'))
    if isinstance(node, yaml.MappingNode):
        out: dict[Any, Any] = {}
        for knode, vnode in node.value:
            key = loader.construct_object(knode, deep=True)
            if isinstance(key, list | dict):
                key = str(key)
            doc.keys[path + (key,)] = Mark(knode.start_mark.line + 1, knode.start_mark.column + 1)
            out[key] = _convert(vnode, path + (key,), doc, loader, text)
        return out
    if isinstance(node, yaml.SequenceNode):
        items = _rejoin_calls(node, text) if node.flow_style else node.value
        return [_convert(n, path + (i,), doc, loader, text) for i, n in enumerate(items)]
    return loader.construct_object(node, deep=True)


def parse_yaml(text: str, file: str) -> Doc:
    """Parse YAML text; a syntax error becomes a positioned SpecErrors."""
    doc = Doc(file, None)
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        if node is not None:
            doc.data = _convert(node, (), doc, loader, text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        problem = exc.problem or exc.context or "invalid YAML"
        if exc.context and exc.problem:
            problem = f"{problem} ({exc.context})"
        raise SpecErrors([SpecError(file, line, col, f"invalid YAML: {problem}")]) from None
    except yaml.YAMLError as exc:
        raise SpecErrors([SpecError(file, 1, 1, f"invalid YAML: {exc}")]) from None
    finally:
        loader.dispose()
    return doc


def load_yaml(path: str | Path) -> Doc:
    """Read and parse a YAML file; a missing or unreadable file is a positioned error too."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise SpecErrors([SpecError(str(p), 0, 0, f"cannot read file: {exc.strerror or exc}")]) \
            from None
    return parse_yaml(text, str(p))
