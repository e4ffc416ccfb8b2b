"""Task loading: a tree file with its domain and world, its task parameters and initial
state, validated together (structure first, then type flow); and single subtree files."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from adl_exec.confine import AllowedRoots, current_roots
from adl_exec.errors import SpecErrors, did_you_mean
from adl_exec.registry import SkillRegistry
from adl_exec.schema.checker import IDENT, Checker, show
from adl_exec.schema.domain import check_atom, check_domain
from adl_exec.schema.entries import check_entries
from adl_exec.schema.includes import load_ref, ref_path
from adl_exec.schema.tree import TreeLoader
from adl_exec.schema.tuning import check_tuning
from adl_exec.schema.typeflow import TypeFlow
from adl_exec.schema.world import check_world
from adl_exec.spec import Node, TaskSpec
from adl_exec.yamlpos import Doc, load_yaml


def sub_doc(ck: Checker, top: dict[str, Any], key: str, errors: SpecErrors,
            roots: AllowedRoots) -> Doc | None:
    """Load the file a tree refers to under ``key`` (domain/world), relative to the tree."""
    rel = top.get(key)
    if not isinstance(rel, str):
        if key in top:
            ck.err((key,), show(rel), f"a path to the {key} file")
        return None
    path = ref_path(ck, (key,), rel)
    return None if path is None else load_ref(ck, (key,), path, f"{key} file", roots, errors)


def task_params(ck: Checker, top: dict, overrides: dict[str, str] | None) -> dict[str, Any]:
    """The tree's ``params`` (name: default number), with ``--set name=value`` overrides."""
    params: dict[str, Any] = {}
    declared = top.get("params") or {}
    if not isinstance(declared, dict):
        ck.err(("params",), show(declared), "a mapping of task parameter: default number")
        declared = {}
    for name, default in declared.items():
        if not isinstance(name, str) or not IDENT.match(name):
            ck.err(("params", name), f"parameter name {name!r}", "an identifier", key=True)
        elif isinstance(default, bool) or not isinstance(default, int | float):
            ck.err(("params", name), show(default), f"a number as the default of {name}")
        else:
            params[name] = default
    for name, text in (overrides or {}).items():
        if name not in params:
            known = sorted(params)
            ck.err(("params",), f"--set {name}={text}: no task parameter {name!r}",
                   "one of " + (", ".join(known) or "(the tree declares none)"),
                   did_you_mean(name, known))
            continue
        try:
            value = float(text)
        except ValueError:
            ck.err(("params", name), f"--set {name}={text!r}", f"a number for {name}")
            continue
        params[name] = int(value) if value.is_integer() and isinstance(params[name], int) \
            else value
    return params


def load_task(path: str | Path, registry: SkillRegistry, world_path: str | Path | None = None,
              check_types: bool = True, overrides: dict[str, str] | None = None,
              roots: AllowedRoots | None = None) -> TaskSpec:
    """Load a tree file, its domain and world, validating all three (raises SpecErrors).

    ``overrides`` set task parameters declared under the tree's ``params``.  Every file must
    lie under ``roots`` (default: ``confine.current_roots`` with the folders of ``path`` and
    ``world_path``, the files the caller named)."""
    errors = SpecErrors()
    roots = roots or current_roots([path, world_path])
    doc = load_yaml(path, roots)
    ck = Checker(doc, errors)
    top = ck.mapping((), doc.data, "a task tree", ("task", "domain", "tree"),
                     ("description", "triggers", "world", "init", "params"))
    if top is None:
        errors.raise_if_any()
        raise AssertionError("unreachable")
    task = ck.string(("task",), top["task"], "the task name") if "task" in top else None
    triggers = ck.str_list(("triggers",), top.get("triggers", []), "triggers")
    domain = None
    ddoc = sub_doc(ck, top, "domain", errors, roots)
    if ddoc is not None:
        domain = check_domain(ddoc, registry, errors)
    world, wpath = None, None
    if world_path is not None:
        wpath = Path(world_path)
        try:
            wd = load_yaml(wpath, roots)
            world = check_world(wd, errors)
            check_tuning(wd, registry, errors)
        except SpecErrors as exc:
            errors.extend(exc.errors)
    else:
        wdoc = sub_doc(ck, top, "world", errors, roots)
        if wdoc is not None:
            wpath = Path(wdoc.file)
            world = check_world(wdoc, errors)
            check_tuning(wdoc, registry, errors)
    init = []
    for ipath, c in ck.calls(("init",), top.get("init"), "atom"):
        if c.negated:
            ck.err(ipath, f"negated initial atom {c}", "positive atoms only")
        elif domain is None or check_atom(ck, ipath, c, domain.predicates):
            init.append(c)
    params = task_params(ck, top, overrides)
    root = None
    if "tree" in top:
        root = TreeLoader(domain, registry, errors, params, roots).node(ck, ("tree",),
                                                                        top["tree"], {})
    # type flow only on a structurally sound task: otherwise one typo cascades into many errors
    if check_types and root is not None and domain is not None and not errors:
        types = {name: "JointConfig" for name in (world.named_configs if world else {})}
        TypeFlow(domain, registry, errors, types).node(root)
        check_entries(root, domain, registry, errors)     # world-model entries read/written
    errors.raise_if_any()
    assert root is not None and domain is not None
    return TaskSpec(task or "?", doc.file, domain, root, str(top.get("description", "")),
                    triggers, wpath, world, init)


def detect_kind(data: Any) -> str | None:
    """Which kind of file a loaded document is: domain, tree, world, subtree or primitives
    (a primitive plan's vocabulary, which names a domain and a world)."""
    if not isinstance(data, dict):
        return None
    keys = set(data)
    if "subtree" in keys:
        return "subtree"
    if "primitives" in keys:
        return "primitives"
    if keys & {"task", "tree"}:
        return "tree"
    if keys & {"actions", "predicates", "domain"}:
        return "domain"
    if keys & {"world", "backend"}:
        return "world"
    return None


def load_subtree(path: str | Path, registry: SkillRegistry,
                 roots: AllowedRoots | None = None) -> Node:
    """Validate a subtree file on its own (actions and atoms are checked where included)."""
    errors = SpecErrors()
    roots = roots or current_roots([path])
    doc = load_yaml(path, roots)
    wrapper = Doc(doc.file, {"include": {"file": Path(doc.file).name, "params": {
        p: p for p in (doc.data.get("params") or []) if isinstance(p, str)}
        if isinstance(doc.data, dict) and isinstance(doc.data.get("params"), list) else {}}},
        doc.values, doc.keys)
    node = TreeLoader(None, registry, errors, roots=roots).node(Checker(wrapper, errors), (),
                                                               wrapper.data, {})
    errors.raise_if_any()
    assert node is not None
    return node
