"""The whole primitive plan checked before anything moves: every call a known primitive with
the right arguments (names the vocabulary lists), and every precondition true in the symbolic
state the steps before it leave (from the vocabulary's ``init``).  A plan that cannot hold,
e.g. ``release()`` with nothing in the hand, is refused with the step and the reason."""

from __future__ import annotations

from dataclasses import dataclass

from adl_exec.errors import SpecError, SpecErrors, did_you_mean
from adl_exec.grammar import Call, Sym
from adl_exec.primitives.plan_text import Step
from adl_exec.primitives.vocabulary import REGISTERS, Primitive, Vocabulary

Atom = tuple[str, tuple[str, ...]]
UNSET = {"held": "nothing is in the hand (no grasp before it)",
         "target": "nothing says where the object goes (no move_to before it)"}


@dataclass(frozen=True)
class Checked:
    """A step with its primitive and the names its arguments and registers stand for."""

    step: Step
    primitive: Primitive
    names: dict[str, str]         # argument or register -> object/surface name
    next_target: str | None       # the surface of the next move_to, if one follows


def _atom(call: Call, names: dict[str, str]) -> Atom | None:
    """``call`` grounded by ``names``; None if it names a register nothing has set yet."""
    args = []
    for a in call.args:
        text = a.name if isinstance(a, Sym) else str(a)
        if text in REGISTERS and text not in names:
            return None
        args.append(names.get(text, text))
    return call.name, tuple(args)


def _show(atom: Atom) -> str:
    return f"{atom[0]}({', '.join(atom[1])})"


def check_plan(steps: list[Step], vocab: Vocabulary, source: str = "--plan") -> list[Checked]:
    """The plan's steps resolved, or SpecErrors at the first step that cannot run."""
    errors = SpecErrors()

    def refuse(step: Step, found: str, expected: str = "", hint: str = "") -> SpecErrors:
        errors.add(SpecError(source, step.line, step.col, found, expected, hint))
        return errors

    state: set[Atom] = {a for c in vocab.init if (a := _atom(c, {})) is not None}
    registers: dict[str, str] = {}
    out: list[Checked] = []
    for step in steps:
        prim = vocab.primitives.get(step.call.name)
        if prim is None:
            raise refuse(step, f"unknown primitive {step.call.name!r} (step {step.index})",
                         "one of " + ", ".join(sorted(vocab.primitives)),
                         did_you_mean(step.call.name, list(vocab.primitives)))
        if len(step.call.args) != len(prim.args):
            want = ", ".join(prim.args)
            raise refuse(step, f"{step} with {len(step.call.args)} argument(s) (step "
                         f"{step.index})", f"{prim.name}({want})")
        names = dict(registers)
        for (arg, kind), value in zip(prim.args.items(), step.call.args, strict=True):
            given = value.name if isinstance(value, Sym) else str(value)
            known = vocab.names[kind]
            if given not in known:
                article = "an" if kind[0] in "aeiou" else "a"
                raise refuse(step, f"{given!r} as the {kind} of {step} (step {step.index})",
                             f"{article} {kind} the vocabulary names: "
                             + ", ".join(sorted(known)), did_you_mean(given, list(known)))
            names[arg] = given
        for cond in prim.pre:
            atom = _atom(cond, names)
            holds = atom is not None and (atom in state) != cond.negated
            if not holds:
                why = ("; ".join(UNSET[r] for r in REGISTERS if r not in names)
                       if atom is None else f"{'not ' if cond.negated else ''}{_show(atom)} "
                       "does not hold")
                raise refuse(step, f"step {step.index} {step} cannot run: {why}",
                             "a plan whose every precondition holds",
                             "the steps before it must make it true (e.g. grasp before "
                             "release)")
        for reg, arg in prim.sets.items():
            registers[reg] = names[arg]
            names[reg] = names[arg]
        for eff in prim.effects:
            atom = _atom(eff, names)
            if atom is None:
                continue
            (state.discard if eff.negated else state.add)(atom)
        out.append(Checked(step, prim, names, None))
    return [_with_next_target(c, out[k + 1:]) for k, c in enumerate(out)]


def _with_next_target(c: Checked, later: list[Checked]) -> Checked:
    for other in later:
        if "target" in other.primitive.sets:
            return Checked(c.step, c.primitive, c.names,
                           other.names[other.primitive.sets["target"]])
    return c
