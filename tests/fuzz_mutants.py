"""Mutants of the shipped spec files for fuzzing ``adl-exec validate`` (no adl_exec import, so
benchmarks/fuzz_files.py can drive the code before and after the hardening alike).

A mutant is one operator applied to one shipped file with a seeded ``random.Random``.  Each
operator says whether its mutants are invalid by construction (``reject``):

- ``"load"``: the loader itself must refuse them (bytes that are not text, bad scalars,
  duplicate keys, non-finite or huge numbers, aliases and nesting past the bounds, files
  outside the allowed folders, FIFOs, devices, include fan-outs);
- ``"schema"``: a schema must refuse them (a typo in a fixed key, a number turned into a
  word, a negative count, a vector of the wrong length);
- ``""``: either outcome is fine (truncation, a deleted line), only no escape and no hang.

The sandbox (``make_sandbox``) is a copy of the shipped folders plus the hostile files the
include-level operators name: ``fifo.yaml`` (a FIFO), ``zero.yaml`` (a symlink to /dev/zero)
and ``fan/f0.yaml`` (each level includes the next twice, 18 levels, no cycle).
"""

from __future__ import annotations

import os
import random
import re
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

SHIPPED = ("trees/open_door.yaml", "trees/self_feeding.yaml", "trees/subtrees/safe_retreat.yaml",
           "domains/adl.yaml", "worlds/door.yaml", "worlds/feeding.yaml", "faults/standard.yaml")
FOLDERS = ("trees", "trees/subtrees", "domains", "worlds", "faults")
FAN_LEVELS = 18
KEY_LINE = re.compile(r"^(\s*)(- )?([A-Za-z_][A-Za-z0-9_]*):(?:(\s+)(\S.*)?)?$")
NUMBER = re.compile(r"^-?\d+(\.\d+)?([eE][-+]?\d+)?$")
FREE_PARENTS = {"predicates", "actions", "named_configs", "params", "in", "out", "views"}
HOSTILE_PATHS = ("/dev/zero", "zero.yaml", "fifo.yaml", "fan/f0.yaml", "/etc/passwd",
                 "../../../../../../../../etc/hostname", "/etc/shadow", "/proc/self/environ")


@dataclass(frozen=True)
class Mutant:
    """A mutated copy of ``source`` (a path relative to the sandbox) and what it must do."""

    source: str
    operator: str
    data: bytes
    reject: str          # "load", "schema" or "" (see the module docstring)

    @property
    def target(self) -> str:
        """Where the mutant is written: beside its source, so relative references resolve."""
        folder, _, name = self.source.rpartition("/")
        return f"{folder}/mutant-{name}"


def make_sandbox(src_root: Path, dest: Path) -> Path:
    """Copy the shipped folders of ``src_root`` into ``dest`` and add the hostile files."""
    for folder in FOLDERS:
        (dest / folder).mkdir(parents=True, exist_ok=True)
        for f in (src_root / folder).glob("*.y*ml"):
            shutil.copy(f, dest / folder / f.name)
    for folder in ("trees", "trees/subtrees"):
        d = dest / folder
        if not (d / "fifo.yaml").exists():
            os.mkfifo(d / "fifo.yaml")
        if not (d / "zero.yaml").is_symlink():
            (d / "zero.yaml").symlink_to("/dev/zero")
        fan = d / "fan"
        fan.mkdir(exist_ok=True)
        for k in range(FAN_LEVELS):
            nxt = f"f{k + 1}.yaml"
            body = ("  sequence:\n" + f"    - include: {{file: {nxt}}}\n" * 2
                    if k + 1 < FAN_LEVELS else "  wait: 0\n")
            (fan / f"f{k}.yaml").write_text(f"subtree: fan{k}\ntree:\n{body}")
    return dest


# ------------------------------------------------------------------ helpers


def _lines(text: str) -> list[str]:
    return text.split("\n")


def _key_lines(text: str) -> list[tuple[int, re.Match[str]]]:
    out = []
    for i, line in enumerate(_lines(text)):
        m = KEY_LINE.match(line)
        if m and not line.lstrip().startswith("#"):
            out.append((i, m))
    return out


def _scalar_value(m: re.Match[str]) -> str:
    """The value of a ``key: value`` line without its trailing comment ("" for none)."""
    v = (m.group(5) or "").split(" #")[0].strip()
    return "" if v.startswith(("{", "[", "&", "*", "|", ">", "#")) else v


def _set_value(text: str, rng: random.Random, pick: Callable[[str], bool], new: str) -> str | None:
    """Replace the value of a random ``key: value`` line whose value satisfies ``pick``."""
    cands = [(i, m) for i, m in _key_lines(text) if _scalar_value(m) and pick(_scalar_value(m))]
    if not cands:
        return None
    i, m = rng.choice(cands)
    lines = _lines(text)
    lines[i] = f"{m.group(1)}{m.group(2) or ''}{m.group(3)}:{m.group(4)}{new}"
    return "\n".join(lines)


def _parent_key(lines: list[str], i: int) -> str:
    indent = len(lines[i]) - len(lines[i].lstrip(" -"))
    for j in range(i - 1, -1, -1):
        m = KEY_LINE.match(lines[j])
        if m and not lines[j].lstrip().startswith("#"):
            ind = len(lines[j]) - len(lines[j].lstrip(" -"))
            if ind < indent:
                return m.group(3)
    return ""


def _insert_top(text: str, block: str) -> str:
    """Insert a top-level block after the leading comments (line 1 of the data)."""
    lines = _lines(text)
    i = next((k for k, ln in enumerate(lines) if ln and not ln.startswith("#")), 0)
    return "\n".join([*lines[:i], block.rstrip("\n"), *lines[i:]])


def _is_int(v: str) -> bool:
    return bool(re.fullmatch(r"\d+", v)) and int(v) > 0


# ------------------------------------------------------------------ operators: bytes


def _insert_bytes(data: bytes, rng: random.Random, chunk: bytes) -> bytes:
    at = rng.randrange(len(data) + 1)
    return data[:at] + chunk + data[at:]


def op_control(text: str, rng: random.Random) -> bytes:
    c = rng.choice([*range(1, 9), 11, 12, *range(14, 32), 127])
    return _insert_bytes(text.encode(), rng, bytes([c]))


def op_latin1(text: str, rng: random.Random) -> bytes:
    return _insert_bytes(text.encode(), rng, bytes([rng.choice([*range(0x80, 0xC0),
                                                                *range(0xF8, 0x100)])]))


def op_nul(text: str, rng: random.Random) -> bytes:
    return _insert_bytes(text.encode(), rng, b"\0")


def op_truncate(text: str, rng: random.Random) -> bytes:
    data = text.encode()
    return data[:rng.randrange(len(data))]


def op_delete_line(text: str, rng: random.Random) -> bytes:
    lines = _lines(text)
    del lines[rng.randrange(len(lines))]
    return "\n".join(lines).encode()


def op_flip_char(text: str, rng: random.Random) -> bytes:
    at = rng.randrange(len(text))
    return (text[:at] + rng.choice(" :-[]{}&*!|>'\"#,?%@`x0") + text[at + 1:]).encode()


# ------------------------------------------------------------------ operators: YAML


def op_alias_bomb(text: str, rng: random.Random) -> bytes:
    width, levels = rng.choice([(9, 9), (10, 8), (6, 12)])
    rows = [f"  l0: &l0 [{', '.join(['lol'] * width)}]"]
    rows += [f"  l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * width)}]" for k in range(1, levels)]
    return _insert_top(text, "bomb:\n" + "\n".join(rows)).encode()


def op_self_alias(text: str, rng: random.Random) -> bytes:
    return _insert_top(text, rng.choice(["loop: &l [*l]", "loop: &l {a: *l}",
                                         "loop: &l {a: [1, {b: *l}]}"])).encode()


def op_deep_nesting(text: str, rng: random.Random) -> bytes:
    n = rng.choice([65, 100, 400, 3000, 20000])
    body = rng.choice(["{a: " * n + "1" + "}" * n, "[" * n + "]" * n])
    return _insert_top(text, f"deep: {body}").encode()


def op_set_key(text: str, rng: random.Random) -> bytes:
    return _insert_top(text, rng.choice(["? !!set {a}\n: 1", "? [a, b]\n: 1",
                                         "? {x: 1}\n: 2"])).encode()


def op_bad_scalar(text: str, rng: random.Random) -> bytes | None:
    new = rng.choice(["!!timestamp soon", "2001-13-45", "!!float abc", "!!int 0xZZ",
                      "!!binary '@@@'x", "!!python/object:os.system x", "!!bool maybe"])
    out = _set_value(text, rng, lambda v: True, new)
    return None if out is None else out.encode()


def op_huge_int(text: str, rng: random.Random) -> bytes | None:
    new = rng.choice(["1" * 5000, "100000000000000000000000", "9" * 4000, "0x" + "f" * 40])
    out = _set_value(text, rng, lambda v: bool(NUMBER.match(v)), new)
    return None if out is None else out.encode()


def op_non_finite(text: str, rng: random.Random) -> bytes | None:
    new = rng.choice([".nan", ".inf", "-.inf", ".NaN", "1.0e+999"])
    out = _set_value(text, rng, lambda v: bool(NUMBER.match(v)), new)
    if out is None:
        return None
    return out.encode()


def op_duplicate_key(text: str, rng: random.Random) -> bytes | None:
    cands = [(i, m) for i, m in _key_lines(text) if not m.group(2) and _scalar_value(m)]
    if not cands:
        return None
    i, _ = rng.choice(cands)
    lines = _lines(text)
    lines.insert(i + 1, lines[i])
    return "\n".join(lines).encode()


def op_typo_key(text: str, rng: random.Random) -> bytes | None:
    lines = _lines(text)
    cands = [(i, m) for i, m in _key_lines(text)
             if len(m.group(3)) >= 2 and _parent_key(lines, i) not in FREE_PARENTS]
    if not cands:
        return None
    i, m = rng.choice(cands)
    key = m.group(3)
    k = rng.randrange(len(key) - 1)
    typo = key[:k] + key[k + 1] + key[k] + key[k + 2:]
    if typo == key:
        typo = key + rng.choice("sxz")
    lines[i] = lines[i].replace(f"{key}:", f"{typo}:", 1)
    return "\n".join(lines).encode()


def op_word_for_number(text: str, rng: random.Random) -> bytes | None:
    out = _set_value(text, rng, lambda v: bool(NUMBER.match(v)), rng.choice(["wide", "fast",
                                                                             "lots"]))
    return None if out is None else out.encode()


def op_negative_count(text: str, rng: random.Random) -> bytes | None:
    out = _set_value(text, rng, _is_int, "-5")
    return None if out is None else out.encode()


def op_short_vector(text: str, rng: random.Random) -> bytes | None:
    vec = re.compile(r"\[\s*-?\d[\d.eE+-]*(\s*,\s*-?\d[\d.eE+-]*){1,}\s*\]")
    hits = list(vec.finditer(text))
    if not hits:
        return None
    h = rng.choice(hits)
    return (text[:h.start()] + "[0.0]" + text[h.end():]).encode()


# ------------------------------------------------------------------ operators: includes


def op_hostile_include(text: str, rng: random.Random) -> bytes | None:
    """A tree's domain/world/include reference, or a new include in place of a leaf, names
    a device, a FIFO, a fan-out, a file outside the allowed folders or a path with a NUL."""
    if not re.search(r"(?m)^(tree|subtree):", text):
        return None
    new = rng.choice([*HOSTILE_PATHS, '"subtrees/safe_retreat.yaml\\0"'])
    refs = list(re.finditer(r"(file|domain|world):\s*([^\s,}#]+)", text))
    if refs and rng.random() < 0.7:
        r = rng.choice(refs)
        return (text[:r.start(2)] + new + text[r.end(2):]).encode()
    return _replace_leaf(text, rng, f"include: {{file: {new}}}")


def _replace_leaf(text: str, rng: random.Random, node: str) -> bytes | None:
    leaves = list(re.finditer(r"(?m)^(\s*)- (skill|condition|wait|action): .*$", text))
    if not leaves:
        return None
    leaf = rng.choice(leaves)
    return (text[:leaf.start()] + f"{leaf.group(1)}- {node}" + text[leaf.end():]).encode()


def op_fan_out(text: str, rng: random.Random) -> bytes | None:
    return _replace_leaf(text, rng, "include: {file: fan/f0.yaml}")


Operator = Callable[[str, random.Random], bytes | None]
# name: (function, reject, weight in the benchmark mix; the hang-prone ones are rare there
# so that the code before the fix, which hangs on them, is measured in minutes)
OPERATORS: dict[str, tuple[Operator, str, float]] = {
    "control_char": (op_control, "load", 1.0),
    "latin1_byte": (op_latin1, "load", 1.0),
    "nul_byte": (op_nul, "load", 1.0),
    "truncate": (op_truncate, "", 1.0),
    "delete_line": (op_delete_line, "", 1.0),
    "flip_char": (op_flip_char, "", 2.0),
    "alias_bomb": (op_alias_bomb, "load", 0.03),
    "self_alias": (op_self_alias, "load", 0.5),
    "deep_nesting": (op_deep_nesting, "load", 0.5),
    "set_key": (op_set_key, "load", 0.5),
    "bad_scalar": (op_bad_scalar, "load", 1.0),
    "huge_int": (op_huge_int, "load", 1.0),
    "non_finite": (op_non_finite, "load", 1.0),
    "duplicate_key": (op_duplicate_key, "load", 1.0),
    "typo_key": (op_typo_key, "schema", 2.0),
    "word_for_number": (op_word_for_number, "schema", 1.0),
    "negative_count": (op_negative_count, "schema", 1.0),
    "short_vector": (op_short_vector, "schema", 1.0),
    "hostile_include": (op_hostile_include, "load", 0.15),
    "fan_out": (op_fan_out, "load", 0.03),
}


def mutate(texts: dict[str, str], source: str, operator: str, seed: int) -> Mutant:
    """The mutant of ``source`` by ``operator`` with ``seed``; an operator that finds nothing
    to change in the file falls back to inserting a control character."""
    fn, reject, _ = OPERATORS[operator]
    data = fn(texts[source], random.Random(seed))
    if data is None:
        operator, reject = "control_char", "load"
        data = op_control(texts[source], random.Random(seed))
    return Mutant(source, operator, data, reject)


def draw_cases(n: int, seed: int) -> list[tuple[str, str, int]]:
    """``n`` (source, operator, seed) triples drawn with the benchmark weights."""
    rng = random.Random(seed)
    names = list(OPERATORS)
    weights = [OPERATORS[k][2] for k in names]
    return [(rng.choice(SHIPPED), rng.choices(names, weights)[0], rng.randrange(2 ** 32))
            for _ in range(n)]


def read_sources(root: Path) -> dict[str, str]:
    return {s: (root / s).read_text(encoding="utf-8") for s in SHIPPED}
