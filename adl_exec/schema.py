"""Validate domain, tree and world YAML files into the typed specs of ``adl_exec.spec``.

Every problem is collected (not just the first) with the file:line:col of the offending node,
so an author fixes a file in one pass.  Type flow through the tree (which symbol holds which
value type after each skill output) is checked here, before anything runs.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from adl_exec.confine import AllowedRoots, UnreadableFile, current_roots, refusal
from adl_exec.errors import SpecError, SpecErrors, did_you_mean
from adl_exec.grammar import Arg, Call, GrammarError, Lit, Sym, parse_arg, parse_call
from adl_exec.registry import SkillRegistry
from adl_exec.skill import Param, Skill, alternatives, types_compatible
from adl_exec.spec import ActionDef, Domain, Loc, Node, Predicate, TaskSpec, WorldSpec
from adl_exec.yamlpos import Doc, PathKey, load_yaml

IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
COMPOSITES = ("sequence", "fallback", "selector", "parallel", "reactive_sequence",
              "reactive_fallback")
DECORATORS = {"retry": "times", "timeout": "seconds", "repeat": "times", "guard": "condition"}
LEAF_SIBLINGS = {"action": ("name",), "skill": ("in", "out", "name"), "condition": ("name",),
                 "wait": ("name",), "plan": ("name",)}
SCOPES = ("cleanup", "reset_state")   # scoped cleanup; reset the symbolic state
NODE_KINDS = (*COMPOSITES, *DECORATORS, "include", *SCOPES, *LEAF_SIBLINGS)
MAX_INCLUDE_DEPTH = 8      # nested includes; the shipped trees nest one level
MAX_INCLUDES = 256         # include expansions per task (a fan-out without a cycle stops here)
MAX_TREE_NODES = 20_000    # tree nodes per task, includes expanded


def _tname(value: Any) -> str:
    if value is None:
        return "nothing"
    return {dict: "a mapping", list: "a list", str: "text", bool: "true/false",
            int: "an integer", float: "a number"}.get(type(value), type(value).__name__)


def _show(value: Any) -> str:
    if isinstance(value, dict | list):
        return _tname(value)
    return f"{value!r}"


class Checker:
    """Validation helpers bound to one document and a shared error collector."""

    def __init__(self, doc: Doc, errors: SpecErrors) -> None:
        self.doc = doc
        self.errors = errors

    def err(self, path: PathKey, found: str, expected: str = "", hint: str = "",
            key: bool = False, offset: int = 0) -> None:
        self.errors.add(self.doc.error(path, found, expected, hint, key, offset))

    def loc(self, path: PathKey, key: bool = False) -> Loc:
        m = self.doc.mark(path, key)
        return Loc(self.doc.file, m.line, m.col + (1 if m.quoted and not key else 0))

    def mapping(self, path: PathKey, value: Any, what: str, required: tuple[str, ...] = (),
                optional: tuple[str, ...] = (), strict: bool = True) -> dict[str, Any] | None:
        """Check that ``value`` is a mapping with the required keys and (if strict) no others."""
        if not isinstance(value, dict):
            self.err(path, _show(value), f"a mapping for {what}")
            return None
        allowed = (*required, *optional)
        suggested: set[str] = set()
        if strict:
            for k in value:
                if k not in allowed:
                    hint = did_you_mean(k, allowed)
                    if hint:
                        suggested.add(hint.split("'")[1])
                    self.err(path + (k,), f"unknown key {k!r} in {what}",
                             "one of " + ", ".join(allowed), hint, key=True)
        for k in required:
            if k not in value and k not in suggested:
                self.err(path, f"{what} without '{k}'", f"a '{k}:' key")
        return value

    def string(self, path: PathKey, value: Any, what: str) -> str | None:
        if not isinstance(value, str) or not value.strip():
            self.err(path, _show(value), f"text for {what}")
            return None
        return value

    def str_list(self, path: PathKey, value: Any, what: str, ident: bool = False) -> list[str]:
        if not isinstance(value, list):
            self.err(path, _show(value), f"a list for {what}")
            return []
        out = []
        for i, v in enumerate(value):
            if not isinstance(v, str) or (ident and not IDENT.match(v)):
                self.err(path + (i,), _show(v), "a name" if ident else "text")
            else:
                out.append(v)
        return out

    def pos_int(self, path: PathKey, value: Any, what: str) -> int | None:
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            self.err(path, _show(value), f"a positive integer for {what}")
            return None
        return value

    def number(self, path: PathKey, value: Any, what: str, positive: bool = False,
               nonneg: bool = False) -> float | None:
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.err(path, _show(value), f"a number for {what}")
            return None
        if (positive and value <= 0) or (nonneg and value < 0):
            self.err(path, _show(value), f"a {'positive' if positive else 'non-negative'} "
                                         f"number for {what}")
            return None
        return float(value)

    def call(self, path: PathKey, value: Any, what: str) -> Call | None:
        """Parse a call/atom string, reporting grammar errors at their column."""
        if not isinstance(value, str):
            self.err(path, _show(value), f"{what} written as text, e.g. \"In(obj, gripper)\"")
            return None
        try:
            return parse_call(value)
        except GrammarError as exc:
            self.err(path, f"{exc.message} in {what} {value!r}", offset=exc.col)
            return None

    def calls(self, path: PathKey, value: Any, what: str) -> list[tuple[PathKey, Call]]:
        """Parse a list of calls; returns (path of the item, call) for the good ones."""
        if value is None:
            return []
        if not isinstance(value, list):
            self.err(path, _show(value), f"a list of {what}s")
            return []
        out = []
        for i, v in enumerate(value):
            c = self.call(path + (i,), v, what)
            if c is not None:
                out.append((path + (i,), c))
        return out


def _unknown_skill_hint(name: str, registry: SkillRegistry) -> str:
    hint = did_you_mean(name, registry.names())
    for p in registry.problems:
        if p.name == name:
            return f"its plug-in is broken: {p.problem}"
    return hint


# ---------------------------------------------------------------- domain


def _check_atom(ck: Checker, path: PathKey, call: Call, preds: dict[str, Predicate]) -> bool:
    pred = preds.get(call.name)
    if pred is None:
        ck.err(path, f"unknown predicate {call.name!r}", "a predicate declared in the domain",
               did_you_mean(call.name, preds), offset=call.name_col + (4 if call.negated else 0))
        return False
    if len(call.args) != len(pred.params):
        ck.err(path, f"{call} with {len(call.args)} argument(s)",
               f"{len(pred.params)} for {pred.name}({', '.join(pred.params)})",
               offset=call.name_col)
        return False
    return True


def _check_skill_call(ck: Checker, path: PathKey, call: Call, registry: SkillRegistry,
                      what: str) -> type[Skill] | None:
    if call.negated:
        ck.err(path, f"'not' before the {what} {call.name}", f"a plain {what} call")
    cls = registry.get(call.name)
    if cls is None:
        ck.err(path, f"unknown skill {call.name!r}", "a registered skill (see adl-exec skills)",
               _unknown_skill_hint(call.name, registry), offset=call.name_col)
        return None
    if len(call.args) != len(cls.params):
        sig = ", ".join(f"{p.direction} {p.name}" for p in cls.params)
        ck.err(path, f"{call} with {len(call.args)} argument(s)",
               f"{len(cls.params)} for {cls.name}({sig})", offset=call.name_col)
        return None
    for p, a, col in zip(cls.params, call.args, call.cols, strict=False):
        if p.direction == "out" and not isinstance(a, Sym):
            ck.err(path, f"literal {a} for output '{p.name}' of {cls.name}",
                   "a symbol to bind the output to", offset=col)
    return cls


def _action_defaults(ck: Checker, path: PathKey, value: Any, params: list[str]
                     ) -> dict[str, Any]:
    """An action's ``defaults: {param: literal}``: the value a planner gives a param that is
    in no atom and bound by no skill (``angle`` of turn)."""
    if value is None:
        return {}
    if ck.mapping(path, value, "action defaults", strict=False) is None:
        return {}
    out: dict[str, Any] = {}
    for k, v in value.items():
        if k not in params:
            ck.err(path + (k,), f"default for {k!r}", "one of the action's params",
                   did_you_mean(str(k), params), key=True)
        elif isinstance(v, bool) or not isinstance(v, int | float | str):
            ck.err(path + (k,), _show(v), f"a number or text as the default of {k}")
        else:
            out[str(k)] = v
    return out


def check_domain(doc: Doc, registry: SkillRegistry, errors: SpecErrors) -> Domain | None:
    """Validate a domain document; errors go to ``errors``."""
    ck = Checker(doc, errors)
    top = ck.mapping((), doc.data, "a domain", ("domain", "predicates", "actions"),
                     ("description",))
    if top is None:
        return None
    name = ck.string(("domain",), top.get("domain"), "the domain name") if "domain" in top \
        else None
    dom = Domain(name or "?", doc.file)
    preds = ck.mapping(("predicates",), top.get("predicates", {}), "predicates", strict=False)
    for pname, pval in (preds or {}).items():
        path = ("predicates", pname)
        if not IDENT.match(str(pname)):
            ck.err(path, repr(pname), "a predicate name", key=True)
        pv = ck.mapping(path, pval, f"predicate {pname}", ("params",), ("sensor", "description"))
        if pv is None:
            continue
        params = ck.str_list(path + ("params",), pv.get("params", []), "params", ident=True)
        sensor = pv.get("sensor")
        if sensor is not None:
            spath = path + ("sensor",)
            cls = registry.get(sensor) if isinstance(sensor, str) else None
            if cls is None:
                ck.err(spath, f"unknown sensor skill {sensor!r}", "a registered skill",
                       _unknown_skill_hint(str(sensor), registry))
            elif len(cls.inputs()) != len(params):
                ck.err(spath, f"sensor {sensor} with {len(cls.inputs())} input(s)",
                       f"{len(params)} inputs to match {pname}({', '.join(params)})")
        dom.predicates[str(pname)] = Predicate(str(pname), tuple(params), sensor)
    actions = ck.mapping(("actions",), top.get("actions", {}), "actions", strict=False)
    for aname, aval in (actions or {}).items():
        path = ("actions", aname)
        av = ck.mapping(path, aval, f"action {aname}", ("params",),
                        ("pre", "checks", "run", "verify", "effects", "defaults",
                         "description"))
        if av is None:
            continue
        params = ck.str_list(path + ("params",), av.get("params", []), "params", ident=True)
        parts: dict[str, tuple[Call, ...]] = {}
        for part in ("pre", "checks", "run", "verify", "effects"):
            ppath = path + (part,)
            kind = "skill call" if part in ("checks", "run") else "atom"
            items = ck.calls(ppath, av.get(part), kind)
            good = []
            for ipath, c in items:
                ok = (_check_skill_call(ck, ipath, c, registry, kind) is not None
                      if kind == "skill call" else _check_atom(ck, ipath, c, dom.predicates))
                for a, col in zip(c.args, c.cols, strict=False):
                    if isinstance(a, Sym) and a.name not in params:
                        ck.err(ipath, f"symbol {a.name!r} in {c}",
                               f"one of the action's params ({', '.join(params)}) or a literal",
                               did_you_mean(a.name, params), offset=col)
                        ok = False
                if ok:
                    good.append(c)
            parts[part] = tuple(good)
        defaults = _action_defaults(ck, path + ("defaults",), av.get("defaults"), params)
        dom.actions[str(aname)] = ActionDef(str(aname), tuple(params), **parts,
                                            defaults=defaults)
    return dom


# ---------------------------------------------------------------- world


def check_world(doc: Doc, errors: SpecErrors) -> WorldSpec | None:
    """Validate a world document against the world schema (``adl_exec.worlds``); the data is
    passed unchanged to the backend, whose defaults the schema shares."""
    from adl_exec.worlds import validate_world

    errors.extend(validate_world(doc))
    top = doc.data
    if not isinstance(top, dict):
        return None
    name, backend = top.get("world"), top.get("backend")
    return WorldSpec(name if isinstance(name, str) else "?",
                     backend if isinstance(backend, str) else "?", doc.file, top)


# ---------------------------------------------------------------- tree


class TreeLoader:
    """Parses tree nodes (following includes) for one task."""

    def __init__(self, domain: Domain | None, registry: SkillRegistry, errors: SpecErrors,
                 task_params: dict[str, Any] | None = None, roots: AllowedRoots | None = None):
        self.domain = domain
        self.registry = registry
        self.errors = errors
        self.include_stack: list[str] = []
        self.task_params = task_params or {}
        self.roots = roots or current_roots()
        self.includes = 0            # include expansions so far (bounded by MAX_INCLUDES)
        self.nodes = 0               # tree nodes so far (bounded by MAX_TREE_NODES)
        self.loaded: dict[str, Doc | None] = {}   # subtree files, parsed once per task

    def _option(self, ck: Checker, path: PathKey, value: Any) -> Any:
        """A decorator's number, or ``$name`` of a task parameter (the tree's ``params``)."""
        if isinstance(value, str) and value.startswith("$"):
            name = value[1:]
            if name not in self.task_params:
                known = sorted(self.task_params)
                ck.err(path, f"unknown task parameter {value!r}",
                       "one of " + (", ".join("$" + k for k in known) or "(the tree declares "
                                    "no params)"), did_you_mean(name, known))
                return None
            return self.task_params[name]
        return value

    # -- leaves
    def _arg_value(self, ck: Checker, path: PathKey, value: Any) -> Arg | None:
        if isinstance(value, bool | int | float):
            return Lit(value)
        if isinstance(value, str):
            if IDENT.match(value):
                return Sym(value)
            try:
                return parse_arg(value)
            except GrammarError as exc:
                ck.err(path, f"{value!r}: {exc.message}", "a symbol, number or quoted string",
                       offset=exc.col)
                return None
        ck.err(path, _show(value), "a symbol, number or quoted string")
        return None

    def _skill_leaf(self, ck: Checker, path: PathKey, m: dict[str, Any], node: Node) -> None:
        name = ck.string(path + ("skill",), m["skill"], "the skill name")
        if name is None:
            return
        cls = self.registry.get(name)
        if cls is None:
            ck.err(path + ("skill",), f"unknown skill {name!r}",
                   "a registered skill (see adl-exec skills)",
                   _unknown_skill_hint(name, self.registry))
        node.opts.update(skill=name, inputs={}, outputs={}, in_locs={}, out_locs={})
        for key, direction in (("in", "in"), ("out", "out")):
            given = m.get(key)
            if given is None:
                continue
            if not isinstance(given, dict):
                ck.err(path + (key,), _show(given), f"a mapping for '{key}:' (param: symbol)")
                continue
            names = [p.name for p in cls.params if p.direction == direction] if cls else None
            for pname, v in given.items():
                ppath = path + (key, pname)
                if names is not None and pname not in names:
                    ck.err(ppath, f"{'input' if key == 'in' else 'output'} {pname!r} of {name}",
                           "one of " + (", ".join(names) or "(none)"),
                           did_you_mean(pname, names), key=True)
                    continue
                if key == "in":
                    arg = self._arg_value(ck, ppath, v)
                    if arg is not None:
                        node.opts["inputs"][pname] = arg
                        node.opts["in_locs"][pname] = ck.loc(ppath)
                elif not isinstance(v, str) or not IDENT.match(v):
                    ck.err(ppath, _show(v), "a symbol name to bind the output to")
                else:
                    node.opts["outputs"][pname] = v
                    node.opts["out_locs"][pname] = ck.loc(ppath)

    def _atom(self, ck: Checker, path: PathKey, value: Any, node: Node) -> None:
        call = ck.call(path, value, "an atom")
        if call is None:
            return
        if self.domain is not None and not _check_atom(ck, path, call, self.domain.predicates):
            return
        node.opts["call"] = call
        node.opts["call_loc"] = ck.loc(path)

    def _action(self, ck: Checker, path: PathKey, value: Any, node: Node) -> None:
        call = ck.call(path, value, "an action call")
        if call is None or self.domain is None:
            return
        act = self.domain.actions.get(call.name)
        if call.negated:
            ck.err(path, f"'not' before action {call.name}", "a plain action call")
        if act is None:
            ck.err(path, f"unknown action {call.name!r}", "an action of domain "
                   f"{self.domain.name!r}", did_you_mean(call.name, self.domain.actions),
                   offset=call.name_col)
            return
        if len(call.args) != len(act.params):
            ck.err(path, f"{call} with {len(call.args)} argument(s)",
                   f"{len(act.params)} for {act.name}({', '.join(act.params)})",
                   offset=call.name_col)
            return
        node.opts.update(call=call, action=act, call_loc=ck.loc(path))

    # -- nodes
    def node(self, ck: Checker, path: PathKey, value: Any, params: dict[str, Arg]) -> Node | None:
        """Parse one node; ``params`` renames symbols inside an included subtree."""
        self.nodes += 1
        if self.nodes > MAX_TREE_NODES:
            if self.nodes == MAX_TREE_NODES + 1:
                ck.err(path, f"a tree of more than {MAX_TREE_NODES} nodes (includes expanded)",
                       f"at most {MAX_TREE_NODES} nodes")
            return None
        if not isinstance(value, dict) or not value:
            ck.err(path, _show(value), "a node: a one-key mapping such as {sequence: [...]}")
            return None
        kinds = [k for k in value if k in NODE_KINDS]
        if len(kinds) != 1:
            if not kinds:
                k0 = next(iter(value))
                ck.err(path + (k0,), f"unknown node kind {k0!r}", "one of " + ", ".join(NODE_KINDS),
                       did_you_mean(k0, NODE_KINDS), key=True)
            else:
                ck.err(path + (kinds[1],), f"two node kinds ({kinds[0]}, {kinds[1]}) in one node",
                       "one node kind per mapping", key=True)
            return None
        kind = kinds[0]
        kpath = path + (kind,)
        body = value[kind]
        allowed = LEAF_SIBLINGS.get(kind, ())
        for k in value:
            if k != kind and k not in allowed:
                hint = did_you_mean(k, allowed) or (f"put '{k}' inside the {kind} mapping"
                                                    if kind in DECORATORS else "")
                ck.err(path + (k,), f"unknown key {k!r} beside {kind}",
                       ("one of " + ", ".join(allowed)) if allowed else "no other key", hint,
                       key=True)
        node = Node("fallback" if kind == "selector" else kind, ck.loc(kpath, key=True))
        if isinstance(value.get("name"), str):
            node.name = value["name"]
        if kind in COMPOSITES:
            children_path, children = kpath, body
            if isinstance(body, dict):
                extra = ("policy",) if kind == "parallel" else ()
                m = ck.mapping(kpath, body, kind, ("children",), ("name", *extra))
                if m is None:
                    return None
                if isinstance(m.get("name"), str):
                    node.name = m["name"]
                children_path, children = kpath + ("children",), m.get("children", [])
                pol = m.get("policy", "all")
                if pol not in ("all", "one"):
                    ck.err(kpath + ("policy",), _show(pol), "policy 'all' or 'one'",
                           did_you_mean(str(pol), ("all", "one")))
                node.opts["policy"] = pol
            elif kind == "parallel":
                node.opts["policy"] = "all"
            if not isinstance(children, list) or not children:
                ck.err(children_path, _show(children), f"a non-empty list of children for {kind}")
                return None
            for i, c in enumerate(children):
                child = self.node(ck, children_path + (i,), c, params)
                if child is not None:
                    node.children.append(child)
            return node
        if kind in DECORATORS:
            key = DECORATORS[kind]
            m = ck.mapping(kpath, body, kind, (key, "child"), ("name",))
            if m is None:
                return None
            if isinstance(m.get("name"), str):
                node.name = m["name"]
            if key == "times" and key in m:
                v = self._option(ck, kpath + (key,), m[key])
                node.opts["times"] = None if v is None else ck.pos_int(kpath + (key,), v,
                                                                        f"{kind} times")
            elif key == "seconds" and key in m:
                v = self._option(ck, kpath + (key,), m[key])
                node.opts["seconds"] = None if v is None else ck.number(
                    kpath + (key,), v, "timeout seconds", positive=True)
            elif key == "condition" and key in m:
                self._atom(ck, kpath + (key,), m[key], node)
                if "call" in node.opts:
                    node.opts["call"] = node.opts["call"].substitute(params)
            if "child" in m:
                child = self.node(ck, kpath + ("child",), m["child"], params)
                if child is not None:
                    node.children.append(child)
            return node
        if kind == "include":
            return self._include(ck, kpath, body, node, params)
        if kind == "cleanup":
            m = ck.mapping(kpath, body, "cleanup", ("child", "finally"), ("name",))
            if m is None:
                return None
            if isinstance(m.get("name"), str):
                node.name = m["name"]
            for key in ("child", "finally"):
                if key in m:
                    child = self.node(ck, kpath + (key,), m[key], params)
                    if child is None:
                        return None
                    node.children.append(child)
            return node if len(node.children) == 2 else None
        if kind == "reset_state":
            atoms = []
            for ipath, c in ck.calls(kpath, body, "atom"):
                if c.negated:
                    ck.err(ipath, f"negated atom {c} in reset_state", "positive atoms only")
                elif self.domain is None or _check_atom(ck, ipath, c, self.domain.predicates):
                    atoms.append(c.substitute(params))
            node.opts["atoms"] = atoms
            return node
        if kind == "plan":          # goal -> planner -> action leaves (adl_exec.planning)
            from adl_exec.planning.loader import plan_node
            return plan_node(self, ck, kpath, body, node, params)
        if kind == "skill":
            self._skill_leaf(ck, path, value, node)
            if "skill" in node.opts:
                o = node.opts
                o["inputs"] = {k: (params.get(a.name, a) if isinstance(a, Sym) else a)
                               for k, a in o["inputs"].items()}
                for k, s in list(o["outputs"].items()):
                    new = params.get(s, Sym(s))
                    if isinstance(new, Sym):
                        o["outputs"][k] = new.name
                    else:
                        ck.err(path + ("out", k), f"output symbol {s!r} renamed to literal {new}",
                               "a symbol from the include's params")
        elif kind == "action":
            self._action(ck, kpath, body, node)
            if "call" in node.opts:
                node.opts["call"] = node.opts["call"].substitute(params)
        elif kind == "condition":
            self._atom(ck, kpath, body, node)
            if "call" in node.opts:
                node.opts["call"] = node.opts["call"].substitute(params)
        elif kind == "wait":
            secs = body.get("seconds") if isinstance(body, dict) else body
            if isinstance(body, dict):
                ck.mapping(kpath, body, "wait", ("seconds",))
            spath = kpath + ("seconds",) if isinstance(body, dict) else kpath
            if secs is not None or not isinstance(body, dict):
                node.opts["seconds"] = ck.number(spath, secs, "wait seconds", nonneg=True)
        return node

    def _include(self, ck: Checker, kpath: PathKey, body: Any, node: Node,
                 outer: dict[str, Arg]) -> Node | None:
        m = ck.mapping(kpath, body, "include", ("file",), ("params", "name"))
        if m is None or not isinstance(m.get("file"), str):
            if m is not None and "file" in m:
                ck.err(kpath + ("file",), _show(m["file"]), "a file path")
            return None
        fpath = kpath + ("file",)
        if len(self.include_stack) >= MAX_INCLUDE_DEPTH:
            ck.err(fpath, f"includes nested more than {MAX_INCLUDE_DEPTH} deep",
                   f"at most {MAX_INCLUDE_DEPTH} nested includes")
            return None
        self.includes += 1
        if self.includes > MAX_INCLUDES:
            if self.includes == MAX_INCLUDES + 1:
                ck.err(fpath, f"more than {MAX_INCLUDES} includes in one task",
                       f"at most {MAX_INCLUDES} (includes expanded)")
            return None
        sub_path = ref_path(ck, fpath, m["file"])
        if sub_path is not None and str(sub_path.resolve()) in self.include_stack:
            ck.err(fpath, f"include cycle through {m['file']}", "no recursion")
            return None
        if sub_path is None:
            return None
        key = str(sub_path.resolve())
        if key not in self.loaded:
            self.loaded[key] = load_ref(ck, fpath, sub_path, "subtree file", self.roots,
                                        self.errors)
        sub = self.loaded[key]
        if sub is None:
            return None
        sck = Checker(sub, self.errors)
        top = sck.mapping((), sub.data, "a subtree file", ("subtree", "tree"),
                          ("params", "description"))
        if top is None:
            return None
        formals = sck.str_list(("params",), top.get("params", []), "params", ident=True)
        actual = m.get("params") or {}
        mapping: dict[str, Arg] = {}
        if not isinstance(actual, dict):
            ck.err(kpath + ("params",), _show(actual), "a mapping formal: actual")
            actual = {}
        for k, v in actual.items():
            if k not in formals:
                ck.err(kpath + ("params", k), f"unknown parameter {k!r} of subtree "
                       f"{top.get('subtree')}", "one of " + (", ".join(formals) or "(none)"),
                       did_you_mean(k, formals), key=True)
                continue
            arg = self._arg_value(ck, kpath + ("params", k), v)
            if arg is not None:
                mapping[k] = outer.get(arg.name, arg) if isinstance(arg, Sym) else arg
        for f in formals:
            if f not in actual:
                ck.err(kpath + ("params",) if "params" in m else kpath,
                       f"include of {m['file']} without parameter '{f}'",
                       "every parameter of the subtree: " + ", ".join(formals))
        if "tree" not in top:
            return None
        self.include_stack.append(key)
        try:
            child = self.node(sck, ("tree",), top["tree"], mapping)
        finally:
            self.include_stack.pop()
        if child is None:
            return None
        args = ", ".join(f"{k}={v}" for k, v in mapping.items())
        node.name = m.get("name") or f"{top.get('subtree', 'subtree')}({args})"
        node.children.append(child)
        return node


# ---------------------------------------------------------------- type flow


def _literal_type(value: Any) -> str:
    return {bool: "bool", int: "int", float: "float", str: "str"}.get(type(value), "Any")


def _literal_fits(have: str, want: str) -> bool:
    return want in ("Any", have) or (want == "float" and have == "int") or \
        (want == "Symbol" and have == "str")


def _either(type_name: str) -> str:
    """A union type for messages: "A|B|C" -> "A, B or C"."""
    alts = alternatives(type_name)
    return alts[0] if len(alts) == 1 else f"{', '.join(alts[:-1])} or {alts[-1]}"


def arg_problem(arg: Arg, param: Param, types: dict[str, str]) -> tuple[str, str] | None:
    """(found, expected) when ``arg`` cannot feed input ``param`` given the symbol types."""
    want = param.type
    if isinstance(arg, Lit):
        have = _literal_type(arg.value)
        if any(_literal_fits(have, w) for w in alternatives(want)):
            return None
        return f"literal {arg} ({have})", f"{_either(want)} for input '{param.name}'"
    if want == "Symbol":
        return None
    have = types.get(arg.name)
    if have is None:
        return (f"symbol {arg.name!r} that nothing has bound yet",
                f"a {_either(want)} value for input '{param.name}' (bind it with an earlier "
                "skill output)")
    if not types_compatible(have, want):
        return (f"symbol {arg.name!r} of type {_either(have)}",
                f"{_either(want)} for input '{param.name}'")
    return None


class TypeFlow:
    """Walks the tree in order, binding output types and checking every input."""

    def __init__(self, domain: Domain, registry: SkillRegistry, errors: SpecErrors,
                 types: dict[str, str]) -> None:
        self.domain = domain
        self.registry = registry
        self.errors = errors
        self.types = types

    def _err(self, loc: Loc, found: str, expected: str, hint: str = "") -> None:
        self.errors.add(SpecError(loc.file, loc.line, loc.col, found, expected, hint))

    def _call(self, cls: type[Skill], args: list[tuple[Arg, Loc]], where: str) -> None:
        for p, (a, loc) in zip(cls.params, args, strict=False):
            if p.direction == "in":
                bad = arg_problem(a, p, self.types)
                if bad:
                    self._err(loc, bad[0], f"{bad[1]} of {cls.name}", where)
        for p, (a, _loc) in zip(cls.params, args, strict=False):
            if p.direction == "out" and isinstance(a, Sym):
                self.types[a.name] = p.type

    def node(self, node: Node) -> None:
        o = node.opts
        if node.kind == "action" and "action" in o:
            act: ActionDef = o["action"]
            call: Call = o["call"]
            base: Loc = o["call_loc"]
            actual = {p: (a, base.at(c)) for p, a, c in zip(act.params, call.args, call.cols,
                                                           strict=False)}
            def resolve(c: Call) -> list[tuple[Arg, Loc]]:
                return [actual.get(a.name, (a, node.loc)) if isinstance(a, Sym) else (a, node.loc)
                        for a in c.args]
            for part, calls in (("check", act.checks), ("run", act.run)):
                for c in calls:
                    cls = self.registry.get(c.name)
                    if cls:
                        self._call(cls, resolve(c), f"in {part} {c} of action {act.name}")
            for atom in act.verify:
                self._sensor(atom, resolve(atom), f"in verify {atom} of action {act.name}")
        elif node.kind == "skill" and "skill" in o:
            cls = self.registry.get(o["skill"])
            if cls:
                args = []
                for p in cls.params:
                    if p.direction == "in":
                        args.append((o["inputs"].get(p.name, Sym(p.name)),
                                     o["in_locs"].get(p.name, node.loc)))
                    else:
                        args.append((Sym(o["outputs"].get(p.name, p.name)), node.loc))
                self._call(cls, args, f"in skill leaf {cls.name}")
        elif node.kind == "condition" and "call" in o:
            c = o["call"]
            self._sensor(c, [(a, o["call_loc"].at(col)) for a, col in zip(c.args, c.cols,
                                                                          strict=False)],
                         f"in condition {c}")
        for child in node.children:
            self.node(child)

    def _sensor(self, atom: Call, args: list[tuple[Arg, Loc]], where: str) -> None:
        pred = self.domain.predicates.get(atom.name)
        cls = self.registry.get(pred.sensor) if pred and pred.sensor else None
        if cls:
            ins = cls.inputs()
            for p, (a, loc) in zip(ins, args, strict=False):
                bad = arg_problem(a, p, self.types)
                if bad:
                    self._err(loc, bad[0], f"{bad[1]} of sensor {cls.name}", where)


# ---------------------------------------------------------------- entry points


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


def load_domain(path: str | Path, registry: SkillRegistry,
                roots: AllowedRoots | None = None) -> Domain:
    """Load and validate a domain file (raises SpecErrors); ``roots``: allowed folders."""
    errors = SpecErrors()
    dom = check_domain(load_yaml(path, roots or current_roots([path])), registry, errors)
    errors.raise_if_any()
    assert dom is not None
    return dom


def load_world(path: str | Path, roots: AllowedRoots | None = None) -> WorldSpec:
    """Load and validate a world file (raises SpecErrors); ``roots``: allowed folders."""
    errors = SpecErrors()
    world = check_world(load_yaml(path, roots or current_roots([path])), errors)
    errors.raise_if_any()
    assert world is not None
    return world


def _sub_doc(ck: Checker, top: dict[str, Any], key: str, errors: SpecErrors,
             roots: AllowedRoots) -> Doc | None:
    """Load the file a tree refers to under ``key`` (domain/world), relative to the tree."""
    rel = top.get(key)
    if not isinstance(rel, str):
        if key in top:
            ck.err((key,), _show(rel), f"a path to the {key} file")
        return None
    path = ref_path(ck, (key,), rel)
    return None if path is None else load_ref(ck, (key,), path, f"{key} file", roots, errors)


def task_params(ck: Checker, top: dict, overrides: dict[str, str] | None) -> dict[str, Any]:
    """The tree's ``params`` (name: default number), with ``--set name=value`` overrides."""
    params: dict[str, Any] = {}
    declared = top.get("params") or {}
    if not isinstance(declared, dict):
        ck.err(("params",), _show(declared), "a mapping of task parameter: default number")
        declared = {}
    for name, default in declared.items():
        if not isinstance(name, str) or not IDENT.match(name):
            ck.err(("params", name), f"parameter name {name!r}", "an identifier", key=True)
        elif isinstance(default, bool) or not isinstance(default, int | float):
            ck.err(("params", name), _show(default), f"a number as the default of {name}")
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
    ddoc = _sub_doc(ck, top, "domain", errors, roots)
    if ddoc is not None:
        domain = check_domain(ddoc, registry, errors)
    world, wpath = None, None
    if world_path is not None:
        wpath = Path(world_path)
        try:
            world = check_world(load_yaml(wpath, roots), errors)
        except SpecErrors as exc:
            errors.extend(exc.errors)
    else:
        wdoc = _sub_doc(ck, top, "world", errors, roots)
        if wdoc is not None:
            wpath = Path(wdoc.file)
            world = check_world(wdoc, errors)
    init = []
    for ipath, c in ck.calls(("init",), top.get("init"), "atom"):
        if c.negated:
            ck.err(ipath, f"negated initial atom {c}", "positive atoms only")
        elif domain is None or _check_atom(ck, ipath, c, domain.predicates):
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
    errors.raise_if_any()
    assert root is not None and domain is not None
    return TaskSpec(task or "?", doc.file, domain, root, str(top.get("description", "")),
                    triggers, wpath, world, init)


def detect_kind(data: Any) -> str | None:
    """Which kind of file a loaded document is: domain, tree, world or subtree."""
    if not isinstance(data, dict):
        return None
    keys = set(data)
    if "subtree" in keys:
        return "subtree"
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
