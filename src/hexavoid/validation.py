"""Validated value types shared by every file format hexavoid reads.

Scenario and campaign files are data: they are parsed with ``tomllib`` and checked here,
never evaluated. Every model forbids unknown keys, NaN and infinities, and is frozen. A
message quotes a user's value elided (:func:`hexavoid.errors.elide`): a huge input gives a
short line.
"""

from __future__ import annotations

import math
import re
import unicodedata
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, ValidationError

from hexavoid.errors import elide

__all__ = [
    "Model",
    "Vec3",
    "Vec9",
    "PositiveFloat",
    "NonNegFloat",
    "Name",
    "MAX_NAME_CHARS",
    "format_validation_error",
    "whole_steps",
]

MAX_NAME_CHARS = 100  # of a scenario's or a campaign's ``name``
# characters a name may not hold: controls (NUL included), line breaks, lone surrogates
_NOT_IN_NAMES = {"Cc", "Zl", "Zp", "Cs"}
# a model validator's message that names its field: "field.sub: what is wrong"
_NAMED = re.compile(r"([A-Za-z_][\w.]*): (.+)", re.DOTALL)


class Model(BaseModel):
    """Base of every configuration model: frozen, strict, unknown keys rejected."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


def _vector(n: int) -> Any:
    def check(value: object) -> tuple[float, ...]:
        if not isinstance(value, list | tuple):
            raise ValueError(f"expected a list of {n} numbers, got {elide(repr(value))}")
        if len(value) != n:
            raise ValueError(f"expected {n} numbers, got {len(value)}")
        out = []
        for item in value:
            if isinstance(item, bool) or not isinstance(item, int | float):
                raise ValueError(f"expected numbers, got {elide(repr(item))}")
            if not math.isfinite(item):
                raise ValueError(f"expected finite numbers, got {item!r}")
            out.append(float(item))
        return tuple(out)

    return BeforeValidator(check)


Vec3 = Annotated[tuple[float, float, float], _vector(3)]
Vec9 = Annotated[tuple[float, float, float, float, float, float, float, float, float], _vector(9)]
PositiveFloat = Annotated[float, Field(gt=0.0)]
NonNegFloat = Annotated[float, Field(ge=0.0)]


def _printable(name: str) -> str:
    bad = next((c for c in name if unicodedata.category(c) in _NOT_IN_NAMES), None)
    if bad is not None:
        raise ValueError(f"must hold no control character or line break, got {bad!r} at "
                         f"position {name.index(bad)}")  # fmt: skip
    return name


Name = Annotated[str, Field(min_length=1, max_length=MAX_NAME_CHARS), AfterValidator(_printable)]


def whole_steps(period_s: float, dt_s: float, period_name: str, dt_name: str) -> int:
    """``period_s / dt_s`` when it is a whole number >= 1; else ValueError naming both fields."""
    ratio = period_s / dt_s
    if not math.isfinite(ratio) or abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise ValueError(
            f"{period_name} ({period_s}) must be a whole multiple of {dt_name} ({dt_s})"
        )
    return round(ratio)


def format_validation_error(err: ValidationError, prefix: str = "") -> str:
    """One line naming the first bad field and what is wrong with it; a nested model's own
    check that names its field (``"duration_s: ..."`` in ``base``) is named in full
    (``base.duration_s``)."""
    first = err.errors(include_url=False)[0]
    loc = ".".join(elide(str(p)) for p in first["loc"] if p != "function-after")
    msg = str(first["msg"]).removeprefix("Value error, ")
    if first["type"] == "extra_forbidden":
        msg = "unknown key"
    elif first["type"] == "missing":
        msg = "required field is missing"
    elif first["type"] == "value_error":
        named = _NAMED.fullmatch(msg)
        if loc and named:
            loc, msg = f"{loc}.{named[1]}", named[2]
    elif "input" in first:
        msg = f"{msg} (got {elide(repr(first['input']))})"
    where = f"{prefix}{loc}" if loc else prefix.rstrip(": .") or "input"
    return f"{where}: {msg}"
