"""Tree files: nodes (composites, decorators, scopes, leaves) parsed into ``spec.Node``.

Leaves name actions of the domain, skills (with their ``in``/``out`` bindings), atoms
(conditions) or waits; ``include`` expands a subtree file (``schema.includes``); ``plan`` is
parsed by ``adl_exec.planning.loader``.  Sizes are bounded (``MAX_TREE_NODES``).
"""

from __future__ import annotations

from typing import Any

from adl_exec.confine import AllowedRoots, current_roots
from adl_exec.errors import SpecErrors, did_you_mean
from adl_exec.grammar import Arg, GrammarError, Lit, Sym, parse_arg
from adl_exec.registry import SkillRegistry
from adl_exec.schema.checker import IDENT, Checker, show
from adl_exec.schema.domain import check_atom, unknown_skill
from adl_exec.schema.includes import expand_include
from adl_exec.spec import Domain, Node
from adl_exec.yamlpos import Doc, PathKey

COMPOSITES = ("sequence", "fallback", "selector", "parallel", "reactive_sequence",
              "reactive_fallback")
DECORATORS = {"retry": "times", "timeout": "seconds", "repeat": "times", "guard": "condition"}
LEAF_SIBLINGS = {"action": ("name",), "skill": ("in", "out", "name"), "condition": ("name",),
                 "wait": ("name",), "plan": ("name",)}
SCOPES = ("cleanup", "reset_state")   # scoped cleanup; reset the symbolic state
NODE_KINDS = (*COMPOSITES, *DECORATORS, "include", *SCOPES, *LEAF_SIBLINGS)
MAX_TREE_NODES = 20_000    # tree nodes per task, includes expanded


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
    def arg_value(self, ck: Checker, path: PathKey, value: Any) -> Arg | None:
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
        ck.err(path, show(value), "a symbol, number or quoted string")
        return None

    def _skill_leaf(self, ck: Checker, path: PathKey, m: dict[str, Any], node: Node) -> None:
        name = ck.string(path + ("skill",), m["skill"], "the skill name")
        if name is None:
            return
        cls = self.registry.get(name)
        if cls is None:
            unknown_skill(ck, path + ("skill",), name, self.registry)
        node.opts.update(skill=name, inputs={}, outputs={}, in_locs={}, out_locs={})
        for key, direction in (("in", "in"), ("out", "out")):
            given = m.get(key)
            if given is None:
                continue
            if not isinstance(given, dict):
                ck.err(path + (key,), show(given), f"a mapping for '{key}:' (param: symbol)")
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
                    arg = self.arg_value(ck, ppath, v)
                    if arg is not None:
                        node.opts["inputs"][pname] = arg
                        node.opts["in_locs"][pname] = ck.loc(ppath)
                elif not isinstance(v, str) or not IDENT.match(v):
                    ck.err(ppath, show(v), "a symbol name to bind the output to")
                else:
                    node.opts["outputs"][pname] = v
                    node.opts["out_locs"][pname] = ck.loc(ppath)

    def _atom(self, ck: Checker, path: PathKey, value: Any, node: Node) -> None:
        call = ck.call(path, value, "an atom")
        if call is None:
            return
        if self.domain is not None and not check_atom(ck, path, call, self.domain.predicates):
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
            ck.err(path, show(value), "a node: a one-key mapping such as {sequence: [...]}")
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
                    ck.err(kpath + ("policy",), show(pol), "policy 'all' or 'one'",
                           did_you_mean(str(pol), ("all", "one")))
                node.opts["policy"] = pol
            elif kind == "parallel":
                node.opts["policy"] = "all"
            if not isinstance(children, list) or not children:
                ck.err(children_path, show(children), f"a non-empty list of children for {kind}")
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
            return expand_include(self, ck, kpath, body, node, params)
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
                elif self.domain is None or check_atom(ck, ipath, c, self.domain.predicates):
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

