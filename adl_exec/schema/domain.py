"""Domain files: predicates (with their sensor skills) and PDDL-style actions whose checks and
run parts call registered skills."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from adl_exec import values
from adl_exec.confine import AllowedRoots, current_roots
from adl_exec.errors import SpecErrors, did_you_mean
from adl_exec.grammar import Call, Sym
from adl_exec.registry import SkillRegistry
from adl_exec.schema.checker import IDENT, Checker, show
from adl_exec.skill import Skill
from adl_exec.spec import ActionDef, Domain, Predicate
from adl_exec.yamlpos import Doc, PathKey, load_yaml


def unknown_skill_hint(name: str, registry: SkillRegistry) -> str:
    """A did-you-mean for an unregistered skill, or why its plug-in failed to load."""
    hint = did_you_mean(name, registry.names())
    for p in registry.problems:
        if p.name == name:
            return f"its plug-in is broken: {p.problem}"
    return hint


def unknown_skill(ck: Checker, path: PathKey, name: str, registry: SkillRegistry,
                  what: str = "skill", offset: int = 0) -> None:
    """The error for a call of a skill that is not registered, at ``path``: a skill refused
    because a parameter uses an unregistered value type says so, naming the type."""
    bad = registry.problem(name)
    if bad is not None and bad.unknown_type:
        t = bad.unknown_type
        ck.err(path, f"{what} {name!r} whose {bad.problem.split(' has ')[0]} has the "
               f"unregistered value type {t!r}", "a value type of the core or of a plug-in "
               "(entry-point group adl_exec.value_types)", did_you_mean(t, values.VALUE_TYPES),
               offset=offset)
        return
    ck.err(path, f"unknown {what} {name!r}", "a registered skill (see adl-exec skills)",
           unknown_skill_hint(name, registry), offset=offset)


def check_atom(ck: Checker, path: PathKey, call: Call, preds: dict[str, Predicate]) -> bool:
    """True when ``call`` names a declared predicate with its number of arguments."""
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


def check_skill_call(ck: Checker, path: PathKey, call: Call, registry: SkillRegistry,
                     what: str) -> type[Skill] | None:
    """The registered class a checks/run ``call`` names, if it exists and the call fits."""
    if call.negated:
        ck.err(path, f"'not' before the {what} {call.name}", f"a plain {what} call")
    cls = registry.get(call.name)
    if cls is None:
        unknown_skill(ck, path, call.name, registry, offset=call.name_col)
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


def action_defaults(ck: Checker, path: PathKey, value: Any, params: list[str]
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
            ck.err(path + (k,), show(v), f"a number or text as the default of {k}")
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
                unknown_skill(ck, spath, str(sensor), registry, "sensor skill")
            elif len(cls.inputs()) != len(params):
                ck.err(spath, f"sensor {sensor} with {len(cls.inputs())} input(s)",
                       f"{len(params)} inputs to match {pname}({', '.join(params)})")
            elif cls.writes or cls.long_running:   # verify must not change what it senses
                what = (f"writes world-model entries {', '.join(e.name for e in cls.writes)}"
                        if cls.writes else "is long-running (it acts)")
                ck.err(spath, f"sensor {sensor}, which {what}",
                       "a sensor skill with no side effects (move state updates into their "
                       "own skill called before the verify)")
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
                ok = (check_skill_call(ck, ipath, c, registry, kind) is not None
                      if kind == "skill call" else check_atom(ck, ipath, c, dom.predicates))
                for a, col in zip(c.args, c.cols, strict=False):
                    if isinstance(a, Sym) and a.name not in params:
                        ck.err(ipath, f"symbol {a.name!r} in {c}",
                               f"one of the action's params ({', '.join(params)}) or a literal",
                               did_you_mean(a.name, params), offset=col)
                        ok = False
                if ok:
                    good.append(c)
            parts[part] = tuple(good)
        defaults = action_defaults(ck, path + ("defaults",), av.get("defaults"), params)
        dom.actions[str(aname)] = ActionDef(str(aname), tuple(params), **parts,
                                            defaults=defaults)
    return dom


def load_domain(path: str | Path, registry: SkillRegistry,
                roots: AllowedRoots | None = None) -> Domain:
    """Load and validate a domain file (raises SpecErrors); ``roots``: allowed folders."""
    errors = SpecErrors()
    dom = check_domain(load_yaml(path, roots or current_roots([path])), registry, errors)
    errors.raise_if_any()
    assert dom is not None
    return dom
