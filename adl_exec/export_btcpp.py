"""``adl-exec export TREE --format btcpp4 -o F``: a task tree as BehaviorTree.CPP v4 XML.

The XML has ``BTCPP_format="4"``, the task as the main ``BehaviorTree``, every included
subtree file as its own ``BehaviorTree`` used through ``SubTree`` (``_autoremap``: the
executive's symbols are one blackboard), and a ``TreeNodesModel`` declaring every custom node
with typed ports, so Groot2 opens it.  Composites map as the two libraries' conventions match:

=========================  ==========================================================
adl-exec (py_trees)        BehaviorTree.CPP v4
=========================  ==========================================================
sequence (memory)          Sequence (a running child is resumed, a failure restarts)
reactive_sequence          ReactiveSequence
fallback (memory)          Fallback
reactive_fallback          ReactiveFallback
parallel policy all / one  Parallel success_count=-1 / 1, failure_count=1
retry times N              RetryUntilSuccessful num_attempts=N
repeat times N             Repeat num_cycles=N
timeout seconds S          Timeout msec=1000 S (BT.CPP counts wall time, adl-exec sim time)
wait seconds S             Sleep msec=1000 S
cleanup child, finally     IfThenElse(child, ForceSuccess(finally), ForceFailure(finally)),
                           finally as a SubTree (a halt's cleanup has no BT.CPP equivalent)
include FILE               SubTree ID=<file stem>
skill / action / condition custom Action / Action / Condition, ports from the skill's or
                           the domain action's typed parameters
guard, reset_state, plan   custom Decorator Guard, Action ResetState, Action Plan
=========================  ==========================================================
"""

from __future__ import annotations

import argparse
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from adl_exec.grammar import Arg, Call, Lit, Sym
from adl_exec.registry import SkillRegistry
from adl_exec.spec import ActionDef, Node, TaskSpec

CPP_TYPES = {"float": "double", "int": "int", "bool": "bool", "str": "std::string",
             "Symbol": "std::string"}
BUILTIN_COMPOSITES = {"sequence": "Sequence", "reactive_sequence": "ReactiveSequence",
                      "fallback": "Fallback", "reactive_fallback": "ReactiveFallback"}


def cpp_type(t: str) -> str:
    """The port type Groot2 shows: C++ names for scalars, the executive's type otherwise."""
    return CPP_TYPES.get(t, t or "Any")


@dataclass
class Port:
    direction: str          # input_port | output_port
    type: str
    description: str = ""


@dataclass
class Model:
    """A custom node type of the TreeNodesModel."""

    kind: str               # Action | Condition | Decorator
    ports: dict[str, Port] = field(default_factory=dict)

    def add(self, name: str, port: Port) -> None:
        old = self.ports.get(name)
        if old is None:
            self.ports[name] = port
        elif old.type != port.type:       # one node ID, several types seen: keep both
            types = sorted(set(old.type.split("|")) | set(port.type.split("|")))
            old.type = "|".join(types)


def _literal(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and value.is_integer():
        return repr(value)
    return str(value)


def _value(arg: Arg, ptype: str) -> str:
    """An XML attribute value: a blackboard entry ``{sym}``, or a literal."""
    if isinstance(arg, Lit):
        return _literal(arg.value)
    assert isinstance(arg, Sym)
    return arg.name if ptype == "Symbol" else "{" + arg.name + "}"


class Exporter:
    """Turns a validated TaskSpec into one BT.CPP v4 document."""

    def __init__(self, spec: TaskSpec, registry: SkillRegistry) -> None:
        self.spec, self.registry, self.domain = spec, registry, spec.domain
        self.models: dict[str, Model] = {}
        self.trees: dict[str, ET.Element] = {}
        self.signatures: dict[str, str] = {}

    def _model(self, ident: str, kind: str) -> Model:
        m = self.models.get(ident)
        if m is None:
            m = self.models[ident] = Model(kind)
        return m

    # --- leaves ------------------------------------------------------------------------
    def _skill(self, node: Node) -> ET.Element:
        name = node.opts["skill"]
        cls = self.registry.get(name)
        el = ET.Element(name)
        m = self._model(name, "Action")
        for p in cls.params if cls is not None else ():
            direction = "input_port" if p.direction == "in" else "output_port"
            m.add(p.name, Port(direction, cpp_type(p.type), getattr(p, "description", "")))
            if p.direction == "in":
                el.set(p.name, _value(node.opts["inputs"].get(p.name, Sym(p.name)), p.type))
            else:
                el.set(p.name, "{" + node.opts["outputs"].get(p.name, p.name) + "}")
        return el

    def _action_ports(self, action: ActionDef) -> dict[str, tuple[str, str]]:
        """Each param of a domain action: (direction, adl type), from the skills it calls; a
        param no skill reads (only the symbolic state does: ``gripper``) is a Symbol."""
        out: dict[str, tuple[str, str]] = {p: ("input_port", "") for p in action.params}
        for call in (*action.checks, *action.run):
            cls = self.registry.get(call.name)
            if cls is None:
                continue
            for p, a in zip(cls.params, call.args, strict=False):
                if isinstance(a, Sym) and a.name in out:
                    old_dir, old_type = out[a.name]
                    direction = "output_port" if p.direction == "out" else old_dir
                    out[a.name] = (direction, old_type if old_type not in ("", "Any")
                                   else p.type)
        return {k: (d, t or "Symbol") for k, (d, t) in out.items()}

    def _action(self, node: Node) -> ET.Element:
        action: ActionDef = node.opts["action"]
        call: Call = node.opts["call"]
        el = ET.Element(action.name)
        m = self._model(action.name, "Action")
        ports = self._action_ports(action)
        for pname, arg in zip(action.params, call.args, strict=True):
            direction, ptype = ports[pname]
            m.add(pname, Port(direction, cpp_type(ptype)))
            el.set(pname, _value(arg, ptype))
        return el

    def _condition(self, node: Node) -> ET.Element:
        call: Call = node.opts["call"]
        pred = self.domain.predicates.get(call.name)
        params = pred.params if pred is not None else tuple(f"arg{i}" for i in
                                                             range(len(call.args)))
        sensor = self.registry.get(pred.sensor) if pred is not None and pred.sensor else None
        types = [p.type for p in sensor.inputs()] if sensor is not None else []
        el = ET.Element(call.name)
        m = self._model(call.name, "Condition")
        for i, (pname, arg) in enumerate(zip(params, call.args, strict=False)):
            ptype = types[i] if i < len(types) else "Any"
            m.add(pname, Port("input_port", cpp_type(ptype)))
            el.set(pname, _value(arg, ptype))
        if not call.negated:
            return el
        inv = ET.Element("Inverter")
        inv.append(el)
        return inv

    # --- the tree ----------------------------------------------------------------------
    def _subtree(self, ident: str, body: ET.Element) -> str:
        """Register ``body`` as BehaviorTree ``ident`` (or ``ident_2``... if it differs)."""
        ident = re.sub(r"\W+", "_", ident).strip("_") or "subtree"
        text = ET.tostring(body, encoding="unicode")
        base, n = ident, 1
        while ident in self.trees and self.signatures[ident] != text:
            n += 1
            ident = f"{base}_{n}"
        if ident not in self.trees:
            bt = ET.Element("BehaviorTree", ID=ident)
            bt.append(body)
            self.trees[ident], self.signatures[ident] = bt, text
        return ident

    def element(self, node: Node) -> ET.Element:
        k, o = node.kind, node.opts
        kids = [self.element(c) for c in node.children]
        if k in BUILTIN_COMPOSITES:
            el = ET.Element(BUILTIN_COMPOSITES[k])
        elif k == "parallel":
            el = ET.Element("Parallel", success_count="1" if o.get("policy") == "one" else "-1",
                            failure_count="1")
        elif k == "retry":
            el = ET.Element("RetryUntilSuccessful", num_attempts=str(o["times"]))
        elif k == "repeat":
            el = ET.Element("Repeat", num_cycles=str(o["times"]))
        elif k == "timeout":
            el = ET.Element("Timeout", msec=str(round(float(o["seconds"]) * 1000)))
        elif k == "wait":
            el = ET.Element("Sleep", msec=str(round(float(o.get("seconds") or 0) * 1000)))
        elif k == "guard":
            el = ET.Element("Guard", condition=str(o["call"]))
            self._model("Guard", "Decorator").add("condition", Port("input_port",
                                                                    "std::string"))
        elif k == "cleanup":
            final = self._subtree(f"{node.name or 'cleanup'} finally", kids[1])
            el = ET.Element("IfThenElse")
            ok, bad = ET.SubElement(el, "ForceSuccess"), ET.SubElement(el, "ForceFailure")
            ET.SubElement(ok, "SubTree", ID=final, _autoremap="true")
            ET.SubElement(bad, "SubTree", ID=final, _autoremap="true")
            el.insert(0, kids[0])
            kids = []
        elif k == "include":
            ident = self._subtree(Path(node.children[0].loc.file).stem, kids[0])
            el = ET.Element("SubTree", ID=ident, _autoremap="true")
            kids = []
        elif k == "reset_state":
            el = ET.Element("ResetState", atoms="; ".join(str(a) for a in o["atoms"]))
            self._model("ResetState", "Action").add("atoms", Port("input_port", "std::string",
                                                                  "the symbolic state after"))
        elif k == "plan":
            el = ET.Element("Plan", goal=str(o.get("plan")))
            self._model("Plan", "Action").add("goal", Port("input_port", "std::string"))
        elif k == "skill":
            el = self._skill(node)
        elif k == "action":
            el = self._action(node)
        elif k == "condition":
            el = self._condition(node)
        else:
            raise ValueError(f"no BehaviorTree.CPP form for node kind {k!r}")
        if node.name and el.tag != "Inverter":
            el.set("name", node.name)
        for c in kids:
            el.append(c)
        return el

    def document(self) -> ET.Element:
        root = ET.Element("root", BTCPP_format="4", main_tree_to_execute=self.spec.task)
        main = ET.Element("BehaviorTree", ID=self.spec.task)
        main.append(self.element(self.spec.root))
        root.append(main)
        for ident in sorted(self.trees):
            root.append(self.trees[ident])
        model = ET.SubElement(root, "TreeNodesModel")
        for ident in sorted(self.models):
            m = self.models[ident]
            el = ET.SubElement(model, m.kind, ID=ident)
            for pname, port in m.ports.items():
                p = ET.SubElement(el, port.direction, name=pname, type=port.type)
                if port.description:
                    p.text = port.description
        return root


def export_btcpp4(spec: TaskSpec, registry: SkillRegistry) -> str:
    """The BT.CPP v4 XML text of a loaded task."""
    root = Exporter(spec, registry).document()
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") \
        + "\n"


def add_export_parser(sub: Any) -> None:
    ex = sub.add_parser("export", help="write a task tree for another tool (BehaviorTree.CPP)")
    ex.add_argument("file", metavar="TREE", help="a task tree file")
    ex.add_argument("--format", choices=("btcpp4",), default="btcpp4",
                    help="btcpp4: BehaviorTree.CPP v4 XML (Groot2 opens it)")
    ex.add_argument("-o", "--output", required=True, help="the file to write")


def cmd_export(args: argparse.Namespace, registry: SkillRegistry) -> int:
    from adl_exec.schema import load_task
    spec = load_task(args.file, registry)
    Path(args.output).write_text(export_btcpp4(spec, registry))
    print(f"wrote {args.output} ({args.format}: {len(spec_nodes(spec.root))} nodes)")
    return 0


def spec_nodes(node: Node) -> list[Node]:
    return [node, *(n for c in node.children for n in spec_nodes(c))]


__all__ = ["Exporter", "add_export_parser", "cmd_export", "export_btcpp4"]
