"""What a fault is, which fault types exist, and how they are written (YAML and command line).

A fault is data, never code: a type name from ``FAULT_TYPES``, a trigger (the n-th call of its
target, a probability per call, or a sim time), how many times it may fire and the type's
parameters.  Faults are applied at named points by the executive (skill calls) and by the
backend (``backend.inject``), so neither trees nor skills change to be tested.

YAML (``--faults FILE``)::

    faults:                       # or a bare list
      - fault: perception.offset
        at: {call: 1}             # call: N | probability: P | sim_time: T   (default call: 1)
        times: 1                  # how many times it may fire (default 1)
        offset: [0.0, 0.03, 0.0]  # type parameters, see FAULT_TYPES
    pick: all                     # all (default) or one: a campaign trial draws one entry,
                                  # seeded by the run's seed (entries may carry `weight:`)

Command line (``--fault SPEC``, repeatable)::

    TYPE[@TRIGGER] [key=value ...]
    perception.nothing_found@call=1
    execution.slip@t=6.5
    planning.failure@p=0.3 times=2
    perception.offset@call=1 offset=0,0.03,0
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from adl_exec.confine import AllowedRoots, current_roots
from adl_exec.errors import SpecError, SpecErrors, did_you_mean
from adl_exec.yamlpos import Doc, PathKey, load_yaml

PLANNERS = ("isMotionPossible", "isTurnPossible", "isPullPossible", "isReturnHandlePossible",
            "isRetreatPossible", "isGraspPossible")


@dataclass(frozen=True)
class FaultType:
    """One kind of fault: where it acts (``layer``), on which skills, and its parameters.

    layer ``skill``: applied in the executive's skill-call runner (replace, perturb, raise,
    hang, delay); ``sim``: handed to ``backend.inject`` when its target skill starts (or at its
    sim time); ``user``: a command to the run (stop, pause, resume) at a sim time.
    """

    name: str
    layer: str
    effect: str
    targets: tuple[str, ...]
    params: dict[str, Any]
    description: str


def _t(name: str, layer: str, effect: str, targets: tuple[str, ...], params: dict[str, Any],
       description: str) -> FaultType:
    return FaultType(name, layer, effect, targets, params, description)


FAULT_TYPES: dict[str, FaultType] = {t.name: t for t in (
    _t("perception.nothing_found", "skill", "fail", ("detect_handle",),
       {"message": "no handle found"}, "the detector reports nothing (its result is replaced)"),
    _t("perception.offset", "skill", "offset", ("detect_handle",),
       {"field": "handle.pivot", "offset": [0.0, 0.03, 0.0]},
       "a wrong pose: a fixed offset (m, world) added to an output field"),
    _t("perception.noise", "skill", "noise", ("detect_handle",),
       {"field": "handle.pivot", "sigma": 0.01},
       "extra Gaussian noise (m) on an output field"),
    _t("perception.false_positive", "skill", "phantom", ("detect_handle",), {"shift": 0.25},
       "a handle reported where there is none: moved along the door by `shift` m"),
    _t("planning.failure", "skill", "fail", PLANNERS, {"message": "no collision-free path"},
       "a planner reports failure"),
    _t("planning.timeout", "skill", "delay_fail", PLANNERS, {"seconds": 2.0},
       "a planner runs `seconds` of sim time and then gives up (time-out)"),
    _t("execution.tracking_error", "sim", "tracking_error", ("execute",),
       {"joint": 1, "offset": 0.2, "after": 0.4, "duration": 1.5, "kind": ""},
       "a joint drifts `offset` rad off its command `after` s into a trajectory"),
    _t("execution.collision", "sim", "collision", ("execute",),
       {"mode": "obstacle", "ahead": 0.35, "after": 0.3, "size": 0.06, "duration": 2.0,
        "force": 250.0, "kind": "free"},
       "an obstacle appears in the arm's path (mode obstacle) or the arm is pushed (mode push)"),
    _t("execution.slip", "sim", "slip", ("execute",),
       {"after": 1.0, "duration": 0.6, "kind": "turn"},
       "the grasped object slips out of the gripper during a trajectory"),
    _t("execution.gripper_no_close", "sim", "gripper_no_close", ("closeGripper",), {},
       "the gripper does not close when commanded"),
    _t("execution.stall", "sim", "stall", ("execute",),
       {"joint": 3, "after": 0.4, "duration": 2.0, "kind": ""},
       "a joint stalls (stops following its command) for `duration` s"),
    _t("sensor.camera_dropout", "sim", "camera_dropout", ("detect_handle",),
       {"frames": 1, "fraction": 1.0}, "the depth camera returns no data for `frames` frames"),
    _t("user.stop", "user", "stop", (), {}, "the user says stop"),
    _t("user.pause", "user", "pause", (), {"resume_after": 0.0},
       "the user says pause (and resume `resume_after` s later, when > 0)"),
    _t("user.resume", "user", "resume", (), {}, "the user says resume"),
    _t("skill.raise", "skill", "raise", (), {"message": "injected exception"},
       "a skill raises an exception (give `skill:`)"),
    _t("skill.hang", "skill", "hang", (), {}, "a skill never returns from start (give `skill:`)"),
)}
COMMON_KEYS = ("fault", "at", "times", "skill", "weight", "name")
MAX_TIMES = 1_000_000        # a fault firing more often than this is a typo (times: 10**23)
MAX_CALL = 1_000_000         # the n-th call of a skill; no run makes a million calls
MAX_SIM_TIME = 1e6           # seconds of sim time (11 days); larger is a typo
MAX_PARAM = 1e9              # magnitude of a numeric fault parameter
SIGNED_PARAMS = ("offset", "shift")  # the numeric parameters that may be negative (m, rad)
TRIGGER_KEYS = ("call", "probability", "sim_time")


@dataclass
class Trigger:
    """When a fault fires: the n-th call of its target, a probability per call, or a sim time."""

    call: int | None = None
    probability: float | None = None
    sim_time: float | None = None

    def describe(self) -> str:
        if self.sim_time is not None:
            return f"sim_time={self.sim_time:g}"
        if self.probability is not None:
            return f"probability={self.probability:g}"
        return f"call={self.call or 1}"


@dataclass
class Fault:
    """One configured fault (a FaultType + trigger + parameters); ``where`` is its source."""

    type: FaultType
    trigger: Trigger = field(default_factory=Trigger)
    times: int = 1
    params: dict[str, Any] = field(default_factory=dict)
    skills: tuple[str, ...] = ()
    weight: float = 1.0
    where: str = ""

    @property
    def name(self) -> str:
        return self.type.name

    @property
    def targets(self) -> tuple[str, ...]:
        return self.skills or self.type.targets

    def param(self, key: str) -> Any:
        return self.params.get(key, self.type.params.get(key))

    def to_log(self) -> dict[str, Any]:
        return {"fault": self.name, "trigger": self.trigger.describe(), "times": self.times,
                "targets": list(self.targets), "params": {**self.type.params, **self.params},
                "where": self.where}


@dataclass
class FaultPlan:
    """The faults of one run (``pick: all``) or a menu to draw one from (``pick: one``)."""

    faults: list[Fault] = field(default_factory=list)
    pick: str = "all"
    source: str = ""

    def for_seed(self, seed: int) -> list[Fault]:
        """The faults a run with ``seed`` gets: all of them, or one drawn by weight."""
        if self.pick != "one" or not self.faults:
            return list(self.faults)
        import numpy as np
        rng = np.random.default_rng([seed, 7919])
        w = np.array([f.weight for f in self.faults], float)
        chosen = self.faults[int(rng.choice(len(self.faults), p=w / w.sum()))]
        return [] if chosen.name == "none" else [chosen]


NONE_TYPE = FaultType("none", "none", "none", (), {}, "no fault (a fault-free trial)")


# ------------------------------------------------------------------ validation


def _check(entry: Any, err: Any, path: PathKey, where: str) -> Fault | None:
    """Validate one fault mapping; ``err(path, found, expected, hint, key)`` records errors."""
    if not isinstance(entry, dict):
        err(path, f"{type(entry).__name__}", "a fault mapping such as {fault: perception.offset}")
        return None
    name = entry.get("fault")
    if not isinstance(name, str):
        err(path, "a fault without 'fault: TYPE'", "a 'fault:' key naming a fault type", "")
        return None
    ftype = NONE_TYPE if name == "none" else FAULT_TYPES.get(name)
    if ftype is None:
        err(path + ("fault",), f"unknown fault type {name!r}", "one of " + ", ".join(FAULT_TYPES),
            did_you_mean(name, FAULT_TYPES))
        return None
    ok = True
    for k in entry:
        if k not in COMMON_KEYS and k not in ftype.params:
            allowed = [*COMMON_KEYS, *ftype.params]
            err(path + (k,), f"unknown key {k!r} for fault {name}", "one of " + ", ".join(allowed),
                did_you_mean(str(k), allowed), True)
            ok = False
    trig = Trigger()
    at = entry.get("at", {"call": 1})
    if not isinstance(at, dict) or len(at) != 1:
        err(path + ("at",), _short(at), "one trigger: {call: N}, {probability: P} or {sim_time: T}")
        ok = False
    else:
        (k, v), = at.items()
        num = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
        if k not in TRIGGER_KEYS:
            err(path + ("at", k), f"unknown trigger {k!r}", "call, probability or sim_time",
                did_you_mean(str(k), TRIGGER_KEYS), True)
            ok = False
        elif k == "call" and (not isinstance(v, int) or isinstance(v, bool)
                              or not 1 <= v <= MAX_CALL):
            err(path + ("at", k), _short(v), f"a call number from 1 to {MAX_CALL}")
            ok = False
        elif k == "probability" and (not num or not 0 <= v <= 1):
            err(path + ("at", k), _short(v), "a probability between 0 and 1")
            ok = False
        elif k == "sim_time" and (not num or not 0 <= v <= MAX_SIM_TIME):
            err(path + ("at", k), _short(v), f"a sim time from 0 to {MAX_SIM_TIME:g} seconds")
            ok = False
        else:
            setattr(trig, k, v)
    if ftype.layer == "user" and trig.sim_time is None and ok:
        err(path + ("at",), f"{name} with trigger {trig.describe()}",
            "{sim_time: T}: user commands come at a sim time")
        ok = False
    times = entry.get("times", 1)
    if isinstance(times, bool) or not isinstance(times, int) or not 1 <= times <= MAX_TIMES:
        err(path + ("times",), _short(times), f"a whole number from 1 to {MAX_TIMES}")
        ok = False
    skills = entry.get("skill", ())
    if isinstance(skills, str):
        skills = (skills,)
    if not isinstance(skills, tuple | list) or not all(isinstance(s, str) for s in skills):
        err(path + ("skill",), repr(skills), "a skill name or a list of them")
        ok = False
    elif ftype.effect in ("raise", "hang") and not skills:
        err(path, f"{name} without 'skill:'", "the name of the skill that should misbehave")
        ok = False
    weight = entry.get("weight", 1.0)
    if isinstance(weight, bool) or not isinstance(weight, int | float) \
            or not 0 < weight <= MAX_PARAM:
        err(path + ("weight",), _short(weight), f"a positive number up to {MAX_PARAM:g}")
        ok = False
    params = {k: v for k, v in entry.items() if k in ftype.params}
    for k, v in params.items():
        default = ftype.params[k]
        if isinstance(default, list):
            good = isinstance(v, list) and len(v) == len(default) and all(
                _bounded_number(x) for x in v)
            want = f"a list of {len(default)} numbers"
        elif isinstance(default, int | float) and not isinstance(default, bool):
            good = _bounded_number(v)
            want = "a number"
        else:
            good = isinstance(v, str)
            want = "text"
        if good and want == "a number" and k not in SIGNED_PARAMS and (
                v < 0 or (isinstance(default, int) and not isinstance(v, int))):
            good, want = False, "a whole number >= 0" if isinstance(default, int) \
                else "a number >= 0"
        if not good:
            err(path + (k,), _short(v), f"{want} for {k}",
                f"finite, at most {MAX_PARAM:g} in size" if want != "text" else "")
            ok = False
    if not ok:
        return None
    return Fault(ftype, trig, times, params, tuple(skills), float(weight), where)


def _bounded_number(v: Any) -> bool:
    """A real number (not a bool) that is finite and at most ``MAX_PARAM`` in size."""
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) \
        and abs(v) <= MAX_PARAM


def _short(value: Any) -> str:
    """``repr`` for a message, cut to 40 characters (a 5 000-digit number stays one line)."""
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:30]}... ({len(text)} characters)"


def check_faults(doc: Doc, errors: SpecErrors) -> FaultPlan:
    """Validate a fault document (a list, or a mapping with ``faults:`` and ``pick:``)."""
    def err(path: PathKey, found: str, expected: str = "", hint: str = "",
            key: bool = False) -> None:
        errors.add(doc.error(path, found, expected, hint, key))

    base: tuple[str, ...]
    data, base, pick = doc.data, (), "all"
    if isinstance(data, dict):
        for k in data:
            if k not in ("faults", "pick", "description"):
                err((k,), f"unknown key {k!r}", "faults, pick or description",
                    did_you_mean(str(k), ("faults", "pick", "description")), True)
        pick = data.get("pick", "all")
        if pick not in ("all", "one"):
            err(("pick",), repr(pick), "all or one")
        data, base = data.get("faults"), ("faults",)
    if not isinstance(data, list):
        err(base, repr(type(data).__name__), "a list of faults")
        return FaultPlan([], "all", doc.file)
    plan = FaultPlan([], pick if pick in ("all", "one") else "all", doc.file)
    for i, entry in enumerate(data):
        m = doc.mark(base + (i,))
        f = _check(entry, err, base + (i,), f"{doc.file}:{m.line}")
        if f is not None:
            plan.faults.append(f)
    return plan


def load_faults(path: str | Path, roots: AllowedRoots | None = None) -> FaultPlan:
    """Load and validate a fault file (raises SpecErrors with file:line:col); it must lie
    under ``roots`` (default ``confine.current_roots``, which allow a file named directly)."""
    errors = SpecErrors()
    plan = check_faults(load_yaml(path, roots or current_roots([path])), errors)
    errors.raise_if_any()
    return plan


_TRIGGER_ALIASES = {"call": "call", "n": "call", "p": "probability", "probability": "probability",
                    "t": "sim_time", "sim_time": "sim_time", "time": "sim_time"}


def parse_fault_arg(text: str) -> Fault:
    """Parse ``TYPE[@TRIGGER] [key=value ...]`` (see the module docstring); SpecErrors on error,
    positioned at the column in the argument."""
    errors = SpecErrors()
    where = "--fault"

    def fail(col: int, found: str, expected: str = "", hint: str = "") -> SpecErrors:
        errors.add(SpecError(where, 1, col + 1, found, expected, hint))
        return errors

    tokens, col = [], 0
    for tok in text.split():
        col = text.index(tok, col)
        tokens.append((col, tok))
        col += len(tok)
    if not tokens:
        raise fail(0, "an empty fault", "TYPE[@TRIGGER] [key=value ...]")
    c0, head = tokens[0]
    name, _, trig = head.partition("@")
    entry: dict[str, Any] = {"fault": name}
    if name not in FAULT_TYPES and name != "none":
        raise fail(c0, f"unknown fault type {name!r}", "one of " + ", ".join(FAULT_TYPES),
                   did_you_mean(name, FAULT_TYPES))
    if trig:
        k, eq, v = trig.partition("=")
        key = _TRIGGER_ALIASES.get(k)
        if not eq or key is None:
            raise fail(c0 + len(name) + 1, f"trigger {trig!r}", "call=N, p=P or t=T")
        entry["at"] = {key: _scalar(v)}
    for c, tok in tokens[1:]:
        k, eq, v = tok.partition("=")
        if not eq:
            raise fail(c, f"{tok!r}", "key=value")
        entry[k] = _scalar(v)
    doc = Doc(where, entry)
    plan_errors = SpecErrors()

    def err(path: PathKey, found: str, expected: str = "", hint: str = "",
            key: bool = False) -> None:
        key_name = path[0] if path else ""
        pos = next((c for c, tok in tokens if tok.startswith(f"{key_name}=")), c0)
        plan_errors.add(SpecError(where, 1, pos + 1, f"{found} in {text!r}", expected, hint))

    fault = _check(entry, err, (), where)
    plan_errors.raise_if_any()
    assert fault is not None
    del doc
    return fault


def _scalar(text: str) -> Any:
    """A command-line value: numbers, ``a,b,c`` lists of numbers, or text."""
    if "," in text:
        return [_scalar(t) for t in text.split(",")]
    try:
        value = yaml.safe_load(text)
    except (yaml.YAMLError, ValueError, TypeError, AttributeError, RecursionError):
        return text   # not a YAML scalar (bad YAML, 2001-13-45, a 5 000-digit number): text
    return value if isinstance(value, int | float | str | bool) else text
