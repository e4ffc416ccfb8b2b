"""Type flow through a tree: which symbol holds which value type after each skill output, and
whether every skill input (in leaves, action checks/run and verify sensors) gets a fitting
value.  Checked before anything runs."""

from __future__ import annotations

from typing import Any

from adl_exec.errors import SpecError, SpecErrors
from adl_exec.grammar import Arg, Call, Lit, Sym
from adl_exec.registry import SkillRegistry
from adl_exec.skill import Param, Skill, alternatives, types_compatible
from adl_exec.spec import ActionDef, Domain, Loc, Node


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
    bound = types.get(arg.name)
    if bound is None:
        return (f"symbol {arg.name!r} that nothing has bound yet",
                f"a {_either(want)} value for input '{param.name}' (bind it with an earlier "
                "skill output)")
    if not types_compatible(bound, want):
        return (f"symbol {arg.name!r} of type {_either(bound)}",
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

