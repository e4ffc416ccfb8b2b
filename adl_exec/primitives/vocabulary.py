"""The primitive vocabulary (``domains/primitives.yaml``): which primitives a plan may call,
with what arguments, under which symbolic preconditions, and which subtree runs each."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from adl_exec.errors import SpecErrors
from adl_exec.grammar import Call, GrammarError, parse_call
from adl_exec.yamlpos import Doc, load_yaml

KINDS = ("object", "surface")
REGISTERS = ("held", "target")
TOP_KEYS = ("domain", "world", "robot_init", "init", "objects", "surfaces", "primitives")
DEFAULT_VOCABULARY = Path(__file__).resolve().parents[2] / "domains" / "primitives.yaml"


@dataclass(frozen=True)
class Primitive:
    """One primitive: ``args`` name -> kind, atoms over the args and the registers."""

    name: str
    args: dict[str, str]
    pre: tuple[Call, ...]
    effects: tuple[Call, ...]
    sets: dict[str, str]                 # register -> arg
    subtree: Path | None
    params: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Vocabulary:
    file: Path
    domain: Path
    world: Path
    robot_init: tuple[str, ...]
    init: tuple[Call, ...]
    names: dict[str, dict[str, str]]     # kind -> name -> detector select
    primitives: dict[str, Primitive]


def _atoms(doc: Doc, path: tuple[Any, ...], value: Any, errors: SpecErrors) -> tuple[Call, ...]:
    if not isinstance(value, list):
        errors.add(doc.error(path, repr(value), "a list of atoms"))
        return ()
    out = []
    for k, text in enumerate(value):
        try:
            out.append(parse_call(str(text)))
        except GrammarError as exc:
            errors.add(doc.error(path + (k,), exc.message, "an atom such as In(obj, gripper)",
                                 offset=exc.col))
    return tuple(out)


def _mapping(doc: Doc, path: tuple[Any, ...], value: Any, errors: SpecErrors) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        errors.add(doc.error(path, repr(value), "a mapping"))
        return {}
    return value


def load_vocabulary(path: str | Path = DEFAULT_VOCABULARY) -> Vocabulary:
    """Read and check a vocabulary file (SpecErrors with positions)."""
    doc = load_yaml(path)
    errors = SpecErrors()
    top = _mapping(doc, (), doc.data, errors)
    for key in top:
        if key not in TOP_KEYS:
            errors.add(doc.error((key,), f"unknown key {key!r}", "one of " + ", ".join(TOP_KEYS),
                                 key=True))
    for key in ("domain", "world"):
        if not isinstance(top.get(key), str):
            errors.add(doc.error((key,) if key in top else (), f"{key}: {top.get(key)!r}",
                                 f"a {key} file path"))
    names = {"object": {str(k): str(v) for k, v in
                        _mapping(doc, ("objects",), top.get("objects"), errors).items()},
             "surface": {str(k): str(v) for k, v in
                         _mapping(doc, ("surfaces",), top.get("surfaces"), errors).items()}}
    prims: dict[str, Primitive] = {}
    for name, body in _mapping(doc, ("primitives",), top.get("primitives"), errors).items():
        at = ("primitives", name)
        body = _mapping(doc, at, body, errors)
        for key in body:
            if key not in ("args", "pre", "effects", "sets", "subtree", "params"):
                errors.add(doc.error(at + (key,), f"unknown key {key!r}", "args, pre, effects, "
                                     "sets, subtree or params", key=True))
        args = {str(k): str(v) for k, v in _mapping(doc, at + ("args",), body.get("args"),
                                                     errors).items()}
        for a, kind in args.items():
            if kind not in KINDS:
                errors.add(doc.error(at + ("args", a), repr(kind), " or ".join(KINDS)))
        sets = {str(k): str(v) for k, v in _mapping(doc, at + ("sets",), body.get("sets"),
                                                     errors).items()}
        for reg, arg in sets.items():
            if reg not in REGISTERS or arg not in args:
                errors.add(doc.error(at + ("sets", reg), f"{reg}: {arg}",
                                     f"a register ({', '.join(REGISTERS)}): an argument"))
        sub = body.get("subtree")
        prims[str(name)] = Primitive(
            str(name), args, _atoms(doc, at + ("pre",), body.get("pre", []), errors),
            _atoms(doc, at + ("effects",), body.get("effects", []), errors), sets,
            (Path(doc.file).parent / str(sub)).resolve() if sub else None,
            _mapping(doc, at + ("params",), body.get("params"), errors))
    init = _atoms(doc, ("init",), top.get("init", []), errors)
    robot_init = tuple(str(c) for c in _atoms(doc, ("robot_init",), top.get("robot_init", []),
                                               errors))
    errors.raise_if_any()
    here = Path(doc.file).parent
    return Vocabulary(Path(doc.file), (here / top["domain"]).resolve(),
                      (here / top["world"]).resolve(), robot_init, init, names, prims)
