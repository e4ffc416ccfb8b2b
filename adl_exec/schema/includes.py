"""References between files: a tree's domain/world, and ``include:`` of subtree files.

A referenced path is relative to the referring file and must lie under the allowed roots
(``adl_exec.confine``); an include expands the subtree in place, its formal ``params`` renamed
to the caller's symbols, with bounds on depth, count and cycles.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from adl_exec.confine import AllowedRoots, UnreadableFile, refusal
from adl_exec.errors import SpecErrors, did_you_mean
from adl_exec.grammar import Arg, Sym
from adl_exec.schema.checker import Checker, show
from adl_exec.spec import Node
from adl_exec.yamlpos import Doc, PathKey, load_yaml

if TYPE_CHECKING:
    from adl_exec.schema.tree import TreeLoader

MAX_INCLUDE_DEPTH = 8      # nested includes; the shipped trees nest one level
MAX_INCLUDES = 256         # include expansions per task (a fan-out without a cycle stops here)


def ref_path(ck: Checker, path: PathKey, rel: str) -> Path | None:
    """The file a reference at ``path`` names, relative to the referring file; a NUL in it
    is an error at the reference."""
    if "\0" in rel:
        ck.err(path, "a file path with a NUL character", "a plain file path")
        return None
    return Path(os.path.normpath(Path(ck.doc.file).parent / rel))


def load_ref(ck: Checker, path: PathKey, target: Path, what: str, roots: AllowedRoots,
             errors: SpecErrors) -> Doc | None:
    """Load the file a reference at ``path`` names: refused outside ``roots`` and unreadable
    files are errors at the reference (never quoting the file); its own errors are kept."""
    at = ck.loc(path)
    refused = refusal(at.file, at.line, at.col, target, roots, what)
    if refused is not None:
        errors.add(refused)
        return None
    try:
        return load_yaml(target)
    except UnreadableFile as exc:
        ck.err(path, f"{what} {str(target)!r} that cannot be read ({exc.reason})",
               f"an existing {what}")
    except SpecErrors as exc:
        errors.extend(exc.errors)
    return None



def expand_include(loader: TreeLoader, ck: Checker, kpath: PathKey, body: Any,
                   node: Node, outer: dict[str, Arg]) -> Node | None:
    """Expand ``include: {file, params, name}`` at ``kpath`` into ``node``'s one child."""
    m = ck.mapping(kpath, body, "include", ("file",), ("params", "name"))
    if m is None or not isinstance(m.get("file"), str):
        if m is not None and "file" in m:
            ck.err(kpath + ("file",), show(m["file"]), "a file path")
        return None
    fpath = kpath + ("file",)
    if len(loader.include_stack) >= MAX_INCLUDE_DEPTH:
        ck.err(fpath, f"includes nested more than {MAX_INCLUDE_DEPTH} deep",
               f"at most {MAX_INCLUDE_DEPTH} nested includes")
        return None
    loader.includes += 1
    if loader.includes > MAX_INCLUDES:
        if loader.includes == MAX_INCLUDES + 1:
            ck.err(fpath, f"more than {MAX_INCLUDES} includes in one task",
                   f"at most {MAX_INCLUDES} (includes expanded)")
        return None
    sub_path = ref_path(ck, fpath, m["file"])
    if sub_path is not None and str(sub_path.resolve()) in loader.include_stack:
        ck.err(fpath, f"include cycle through {m['file']}", "no recursion")
        return None
    if sub_path is None:
        return None
    key = str(sub_path.resolve())
    if key not in loader.loaded:
        loader.loaded[key] = load_ref(ck, fpath, sub_path, "subtree file", loader.roots,
                                      loader.errors)
    sub = loader.loaded[key]
    if sub is None:
        return None
    sck = Checker(sub, loader.errors)
    top = sck.mapping((), sub.data, "a subtree file", ("subtree", "tree"),
                      ("params", "description"))
    if top is None:
        return None
    formals = sck.str_list(("params",), top.get("params", []), "params", ident=True)
    actual = m.get("params") or {}
    mapping: dict[str, Arg] = {}
    if not isinstance(actual, dict):
        ck.err(kpath + ("params",), show(actual), "a mapping formal: actual")
        actual = {}
    for k, v in actual.items():
        if k not in formals:
            ck.err(kpath + ("params", k), f"unknown parameter {k!r} of subtree "
                   f"{top.get('subtree')}", "one of " + (", ".join(formals) or "(none)"),
                   did_you_mean(k, formals), key=True)
            continue
        arg = loader.arg_value(ck, kpath + ("params", k), v)
        if arg is not None:
            mapping[k] = outer.get(arg.name, arg) if isinstance(arg, Sym) else arg
    for f in formals:
        if f not in actual:
            ck.err(kpath + ("params",) if "params" in m else kpath,
                   f"include of {m['file']} without parameter '{f}'",
                   "every parameter of the subtree: " + ", ".join(formals))
    if "tree" not in top:
        return None
    loader.include_stack.append(key)
    try:
        child = loader.node(sck, ("tree",), top["tree"], mapping)
    finally:
        loader.include_stack.pop()
    if child is None:
        return None
    args = ", ".join(f"{k}={v}" for k, v in mapping.items())
    node.name = m.get("name") or f"{top.get('subtree', 'subtree')}({args})"
    node.children.append(child)
    return node
