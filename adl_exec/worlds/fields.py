"""Building blocks of the world schema: strict sections, bounded and randomised numbers, vectors.

Every section forbids unknown keys, takes numbers only as numbers (``"0.8"`` and ``true`` are
not numbers), rejects NaN and infinities and refuses ``null`` values (the simulator's builders
would read ``None`` where they expect a number or a mapping).  Cross-field rules raise
``problems(...)``: one pydantic error carrying several positioned problems, which
``adl_exec.worlds.report`` turns into one SpecError each.
"""

from __future__ import annotations

import math
from functools import partial
from typing import Annotated, Any, NamedTuple, Union

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    model_validator,
)
from pydantic_core import PydanticCustomError

NUMBER_TAG = "<number>"          # discriminator tags: they appear in error locations and are
RANDOMISED_TAG = "<randomised>"  # dropped from them by the report (no YAML key looks like this)
PROBLEM = "world_problem"        # the custom error type carrying positioned problems
IDENT_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*$"
COORD_LIMIT = 100.0              # m: positions further out than this are typos, not worlds


class Problem(NamedTuple):
    """One rule a section breaks; ``at`` is the key path inside the section (() = itself).
    ``{for}`` in ``expected`` becomes the value's name (``for width in door``)."""

    at: tuple[Any, ...]
    found: str
    expected: str
    hint: str = ""


def problems(found: list[Problem]) -> PydanticCustomError:
    """A pydantic error carrying several problems (raise it from a validator)."""
    return PydanticCustomError(PROBLEM, "{summary}",
                               {"summary": "; ".join(p.found for p in found),
                                "problems": tuple(found)})


def short(value: Any, limit: int = 40) -> str:
    """A value as an error message shows it: never a huge dump."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10 ** 12:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


class Section(BaseModel):
    """A world section: strict types, no unknown keys, no NaN/inf, no null values."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _no_nulls(cls, data: Any) -> Any:
        if isinstance(data, dict):
            nulls = [Problem((k,), "nothing (null)", "a value{for}")
                     for k, v in data.items() if v is None and k in cls.model_fields]
            if nulls:
                raise problems(nulls)
        return data


class Randomised(Section):
    """A value drawn once per seed, uniformly in [nominal - range, nominal + range].

    Every kind draws it with ``draw`` below, so every bound of the number applies to the whole
    interval."""

    nominal: float
    range: float = Field(ge=0)


def draw(value: float | Randomised, rng: Any, scale: float = 1.0) -> float:
    """The one draw of every world kind: a number as it is, a randomised one uniformly in
    [nominal - range, nominal + range] (no draw when the range is 0, so a fixed value takes
    nothing from the seed's stream).  ``rng`` is a numpy Generator; ``scale`` e.g. deg -> rad."""
    if isinstance(value, Randomised):
        v = value.nominal if value.range <= 0 else float(
            rng.uniform(value.nominal - value.range, value.nominal + value.range))
    else:
        v = float(value)
    return v * scale


def draw_all(values: list[Any], rng: Any, scale: float = 1.0) -> list[float]:
    """``draw`` each item in order (a vector of possibly randomised numbers)."""
    return [draw(v, rng, scale) for v in values]


def low(value: float | Randomised) -> float:
    """The smallest value a (possibly randomised) number can take."""
    return value.nominal - value.range if isinstance(value, Randomised) else float(value)


def high(value: float | Randomised) -> float:
    """The largest value a (possibly randomised) number can take."""
    return value.nominal + value.range if isinstance(value, Randomised) else float(value)


def _kind(value: Any) -> str:
    return RANDOMISED_TAG if isinstance(value, dict | Randomised) else NUMBER_TAG


def describe_bounds(gt: float | None = None, ge: float | None = None, lt: float | None = None,
                    le: float | None = None) -> str:
    """``> 0 and <= 3`` for messages."""
    parts = [f"{op} {v:g}" for op, v in ((">", gt), (">=", ge), ("<", lt), ("<=", le))
             if v is not None]
    return " and ".join(parts)


def _within(bounds: dict[str, float | None], value: float | Randomised) -> float | Randomised:
    lo, hi = low(value), high(value)
    gt, ge, lt, le = (bounds[k] for k in ("gt", "ge", "lt", "le"))
    bad = ((gt is not None and not lo > gt) or (ge is not None and not lo >= ge)
           or (lt is not None and not hi < lt) or (le is not None and not hi <= le))
    if bad:
        rule = describe_bounds(gt, ge, lt, le)
        if isinstance(value, Randomised):
            found = (f"{{nominal: {value.nominal:g}, range: {value.range:g}}}, which draws "
                     f"from {lo:g} to {hi:g}")
            raise problems([Problem((), found, f"every draw {rule}{{for}}")])
        raise problems([Problem((), short(value), f"a number {rule}{{for}}")])
    return value


def drawn(*, gt: float | None = None, ge: float | None = None, lt: float | None = None,
          le: float | None = None) -> Any:
    """The type of a number that may be randomised: ``x`` or ``{nominal: x, range: r}``, with
    bounds that hold for every value it can draw."""
    union = Union[Annotated[float, Tag(NUMBER_TAG)],  # noqa: UP007 - Annotated members
                  Annotated[Randomised, Tag(RANDOMISED_TAG)]]
    bounds = {"gt": gt, "ge": ge, "lt": lt, "le": le}
    return Annotated[union, Discriminator(_kind), AfterValidator(partial(_within, bounds))]


def _length(n: int, value: list[float]) -> list[float]:
    if len(value) != n:
        raise problems([Problem((), f"a list of {len(value)} numbers",
                                 f"a list of {n} numbers{{for}}")])
    return value


def vector(n: int, *, gt: float | None = None, ge: float | None = -COORD_LIMIT,
           le: float | None = COORD_LIMIT) -> Any:
    """A list of exactly ``n`` numbers, each within the bounds."""
    item = Annotated[float, Field(gt=gt, ge=None if gt is not None else ge, le=le)]
    return Annotated[list[item], AfterValidator(partial(_length, n))]


def drawn_vector(n: int, *, ge: float | None = -COORD_LIMIT, le: float | None = COORD_LIMIT
                 ) -> Any:
    """A list of exactly ``n`` numbers, each ``x`` or ``{nominal: x, range: r}`` (drawn in
    order, first to last)."""
    return Annotated[list[drawn(ge=ge, le=le)], AfterValidator(partial(_length, n))]


def unit_direction(eye: list[float], target: list[float]) -> list[float] | None:
    """The unit vector from ``eye`` to ``target``, or None when they (nearly) coincide."""
    d = [t - e for e, t in zip(eye, target, strict=True)]
    n = math.sqrt(sum(v * v for v in d))
    return None if n < 1e-3 else [v / n for v in d]


Name = Annotated[str, Field(min_length=1, max_length=200)]
Ident = Annotated[str, Field(pattern=IDENT_PATTERN, max_length=100)]
# a skill_params key: a skill's name, or a skill's name and a part of it (isGraspPossible.spoon)
DOTTED_IDENT_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)?$"
DottedIdent = Annotated[str, Field(pattern=DOTTED_IDENT_PATTERN, max_length=100)]
