"""Validated value types shared by every file format hexavoid reads.

Scenario and campaign files are data: they are parsed with ``tomllib`` and checked here,
never evaluated. Every model forbids unknown keys, NaN and infinities, and is frozen.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError

__all__ = [
    "Model",
    "Vec3",
    "Vec9",
    "PositiveFloat",
    "NonNegFloat",
    "format_validation_error",
    "whole_steps",
]


class Model(BaseModel):
    """Base of every configuration model: frozen, strict, unknown keys rejected."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


def _vector(n: int) -> Any:
    def check(value: object) -> tuple[float, ...]:
        if not isinstance(value, list | tuple):
            raise ValueError(f"expected a list of {n} numbers, got {value!r}")
        if len(value) != n:
            raise ValueError(f"expected {n} numbers, got {len(value)}")
        out = []
        for item in value:
            if isinstance(item, bool) or not isinstance(item, int | float):
                raise ValueError(f"expected numbers, got {item!r}")
            if not math.isfinite(item):
                raise ValueError(f"expected finite numbers, got {item!r}")
            out.append(float(item))
        return tuple(out)

    return BeforeValidator(check)


Vec3 = Annotated[tuple[float, float, float], _vector(3)]
Vec9 = Annotated[tuple[float, float, float, float, float, float, float, float, float], _vector(9)]
PositiveFloat = Annotated[float, Field(gt=0.0)]
NonNegFloat = Annotated[float, Field(ge=0.0)]


def whole_steps(period_s: float, dt_s: float, period_name: str, dt_name: str) -> int:
    """``period_s / dt_s`` when it is a whole number >= 1; else ValueError naming both fields."""
    ratio = period_s / dt_s
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise ValueError(
            f"{period_name} ({period_s}) must be a whole multiple of {dt_name} ({dt_s})"
        )
    return round(ratio)


def format_validation_error(err: ValidationError, prefix: str = "") -> str:
    """One line naming the first bad field and what is wrong with it."""
    first = err.errors(include_url=False)[0]
    loc = ".".join(str(p) for p in first["loc"] if p != "function-after")
    msg = str(first["msg"]).removeprefix("Value error, ")
    if first["type"] == "extra_forbidden":
        msg = "unknown key"
    elif first["type"] == "missing":
        msg = "required field is missing"
    elif "input" in first and first["type"] not in {"value_error"}:
        msg = f"{msg} (got {first['input']!r})"
    where = f"{prefix}{loc}" if loc else prefix.rstrip(": .") or "input"
    return f"{where}: {msg}"
