"""World-model entries through a tree: what the skills a task calls read, and who writes it.

Skills declare the entries they write (``Skill.writes``: name and value type), read
(``Skill.reads``) and may read (``Skill.reads_optional``; adl_exec/worldmodel.py).  For one
task, the skills called are collected in tree order -- skill leaves, the checks, run and
verify sensors of action calls, conditions and guards, and, for a ``plan:`` node, every action
of the domain (as possible writers: which ones run is the planner's choice).  Then:

- every entry a called skill ``reads`` is written by some called skill, else an error at the
  first call of the reading skill;
- the writers of one entry agree on its type;
- an entry's type is a registered value type (adl_exec/values.py).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from adl_exec.errors import SpecError, SpecErrors
from adl_exec.registry import SkillRegistry
from adl_exec.skill import Skill
from adl_exec.spec import ActionDef, Domain, Loc, Node
from adl_exec.values import unknown_types
from adl_exec.worldmodel import Entry


@dataclass(frozen=True)
class SkillCall:
    """One place a tree calls a skill: its class, where (the tree node), and how."""

    cls: type[Skill]
    loc: Loc
    where: str           # e.g. "in run execute(traj) of action turn", "" for a skill leaf
    may_read: bool = True  # False for skills that may run (a plan's actions) but need not


def _sensor(domain: Domain, name: str) -> str | None:
    pred = domain.predicates.get(name)
    return pred.sensor if pred else None


def _action_calls(act: ActionDef, domain: Domain) -> Iterator[tuple[str, str]]:
    """(skill name, where) for the skills an action calls, in order."""
    for part, calls in (("check", act.checks), ("run", act.run)):
        for c in calls:
            yield c.name, f"in {part} {c} of action {act.name}"
    for atom in act.verify:
        sensor = _sensor(domain, atom.name)
        if sensor:
            yield sensor, f"in verify {atom} of action {act.name}"


def skill_calls(root: Node, domain: Domain, registry: SkillRegistry) -> list[SkillCall]:
    """The skills a task's tree calls, in tree order (unregistered names are left out: they
    are reported where the tree names them)."""
    out: list[SkillCall] = []

    def add(name: str | None, loc: Loc, where: str, may_read: bool = True) -> None:
        cls = registry.get(name) if name else None
        if cls is not None:
            out.append(SkillCall(cls, loc, where, may_read))

    def walk(node: Node) -> None:
        o = node.opts
        if node.kind == "action" and "action" in o:
            for name, where in _action_calls(o["action"], domain):
                add(name, o["call_loc"], where)
        elif node.kind == "skill" and "skill" in o:
            add(o["skill"], node.loc, "")
        elif node.kind in ("condition", "guard") and "call" in o:
            add(_sensor(domain, o["call"].name), o.get("call_loc", node.loc),
                f"in {node.kind} {o['call']}")
        elif node.kind == "plan":
            for act in domain.actions.values():
                for name, where in _action_calls(act, domain):
                    add(name, node.loc, f"{where} (planned)", may_read=False)
        for child in node.children:
            walk(child)

    walk(root)
    return out


def _at(call: SkillCall, found: str, expected: str = "", hint: str = "") -> SpecError:
    where = call.where
    return SpecError(call.loc.file, call.loc.line, call.loc.col, found, expected,
                     "; ".join(h for h in (hint, where) if h))


def _writers_in(registry: SkillRegistry, entry: str) -> list[tuple[str, Entry]]:
    """(skill name, entry) of every registered skill that writes ``entry``."""
    out = []
    for name in registry.names():
        cls = registry.get(name)
        for e in (cls.writes if cls else ()):
            if e.name == entry:
                out.append((name, e))
    return out


def check_entries(root: Node, domain: Domain, registry: SkillRegistry,
                  errors: SpecErrors) -> None:
    """Check the world-model entries the task's skills read and write (see the module doc)."""
    calls = skill_calls(root, domain, registry)
    written: dict[str, tuple[Entry, SkillCall]] = {}     # entry -> its first writer
    for call in calls:
        for e in call.cls.writes:
            bad = unknown_types(e.type)
            if bad:
                errors.add(_at(call, f"skill {call.cls.name!r} writes world-model entry "
                                     f"{e.name!r} of the unregistered value type {bad[0]!r}",
                               "a value type of the core or of a plug-in (entry-point group "
                               "adl_exec.value_types)"))
            first = written.setdefault(e.name, (e, call))
            if first[0].type != e.type:
                other = first[1]
                errors.add(_at(call, f"skill {call.cls.name!r} writes world-model entry "
                                     f"{e.name!r} as {e.type}",
                               f"{first[0].type}, as skill {other.cls.name!r} writes it "
                               f"({other.loc.file}:{other.loc.line}:{other.loc.col})"))
    reported: set[tuple[str, str]] = set()
    for call in calls:
        if not call.may_read:
            continue
        for name in call.cls.reads:
            if name in written or (call.cls.name, name) in reported:
                continue
            reported.add((call.cls.name, name))
            elsewhere = _writers_in(registry, name)
            kind = f" ({elsewhere[0][1].type})" if elsewhere else ""
            hint = ("written by " + ", ".join(sorted({s for s, _ in elsewhere})) +
                    ", not called here") if elsewhere else "no registered skill writes it"
            errors.add(_at(call, f"skill {call.cls.name!r} reads world-model entry {name!r}"
                                 f"{kind} that no skill in this tree writes", hint=hint))
