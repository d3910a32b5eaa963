"""Field types of the config: numbers, vectors, matrices, weights, with clear messages.

Each validator raises ``ValueError`` with "expected ..., got ..." (with the unit where
there is one); the loader turns it into a ``Problem`` at the field's path. PyYAML reads
``1e-3`` as a string (YAML 1.1): such strings are accepted as numbers.
"""

from __future__ import annotations

import difflib
import math
from typing import Annotated, Any, Literal, Union

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict

#: controller types the design stage knows
CONTROLLER_TYPES = ("lqr", "lqr_rate", "hinf", "h2hinf")
#: controller types that are state feedback (the others are output feedback)
STATE_FEEDBACK = ("lqr", "lqr_rate")

def short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _as_number(value: Any) -> float:
    if isinstance(value, bool) or value is None:
        raise ValueError(f"expected a number, got {short(value)}")
    if isinstance(value, (int, float)):
        x = float(value)
    elif isinstance(value, str):
        try:
            x = float(value)
        except ValueError:
            raise ValueError(f"expected a number, got {short(value)}") from None
    else:
        raise ValueError(f"expected a number, got {short(value)}")
    if not math.isfinite(x):
        raise ValueError(f"expected a finite number, got {short(value)}")
    return x


def _as_vector(value: Any) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or not value:
        raise ValueError(f"expected a non-empty list of numbers, got {short(value)}")
    try:
        return tuple(_as_number(v) for v in value)
    except ValueError:
        raise ValueError(f"expected a list of numbers, got {short(value)}") from None


def _as_matrix(value: Any) -> tuple[tuple[float, ...], ...]:
    expected = "a matrix (a list of equal-length rows of numbers)"
    if (not isinstance(value, (list, tuple)) or not value
            or not all(isinstance(r, (list, tuple)) for r in value)):
        raise ValueError(f"expected {expected}, got {short(value)}")
    try:
        rows = tuple(_as_vector(r) for r in value)
    except ValueError:
        raise ValueError(f"expected {expected}, got {short(value)}") from None
    if len({len(r) for r in rows}) != 1:
        raise ValueError(f"expected {expected}, got rows of lengths "
                         f"{[len(r) for r in rows]}")
    return rows


class ScaledDiagonal(BaseModel):
    """A diagonal weight, scaled at the rotor nodes at given positions."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    diagonal: float = 1.0
    scale_at: tuple[tuple[float, float], ...] = ()   # (position [m], factor)


def _as_scaled(value: dict) -> ScaledDiagonal:
    unknown = set(value) - {"diagonal", "scale_at"}
    if unknown:
        raise ValueError(f"unknown key {sorted(unknown)[0]!r} in a scaled weight; expected "
                         "diagonal and scale_at")
    diagonal = _as_number(value.get("diagonal", 1.0))
    items = value.get("scale_at", [])
    if not isinstance(items, list):
        raise ValueError(f"scale_at: expected a list of {{at [m], factor}}, got {short(items)}")
    pairs = []
    for i, item in enumerate(items):
        if not isinstance(item, dict) or set(item) != {"at", "factor"}:
            raise ValueError(f"scale_at[{i}]: expected {{at: position [m], factor: number}}, "
                             f"got {short(item)}")
        pairs.append((_as_number(item["at"]), _as_number(item["factor"])))
    return ScaledDiagonal(diagonal=diagonal, scale_at=tuple(pairs))


def _as_weight(value: Any):
    if isinstance(value, dict):
        return _as_scaled(value)
    if isinstance(value, str) and value.strip().lower() == "energy":
        return "energy"
    if isinstance(value, (list, tuple)):
        if value and all(isinstance(r, (list, tuple)) for r in value):
            return _as_matrix(value)
        try:
            return _as_vector(value)
        except ValueError:
            pass
    else:
        try:
            return _as_number(value)
        except ValueError:
            pass
    raise ValueError("expected 'energy', a number (times I), a list (the diagonal), a "
                     "full matrix or {diagonal, scale_at: [{at, factor}]}, got "
                     f"{short(value)}")


def _positive(unit: str):
    def check(x: float) -> float:
        if not x > 0:
            raise ValueError(f"expected a positive number [{unit}], got {x:g}")
        return x
    return check


def _choice(options: tuple[str, ...]):
    def check(value: Any) -> str:
        if isinstance(value, str) and value in options:
            return value
        hint = ""
        if isinstance(value, str):
            close = difflib.get_close_matches(value, options, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"expected one of {', '.join(map(repr, options))}, "
                         f"got {short(value)}{hint}")
    return check


Number = Annotated[float, BeforeValidator(_as_number)]
Vector = Annotated[tuple[float, ...], BeforeValidator(_as_vector)]
Matrix = Annotated[tuple[tuple[float, ...], ...], BeforeValidator(_as_matrix)]
WeightSpec = Annotated[Union[Literal["energy"], float, tuple[float, ...],
                             tuple[tuple[float, ...], ...], ScaledDiagonal],
                       BeforeValidator(_as_weight)]
Seconds = Annotated[float, BeforeValidator(_as_number), AfterValidator(_positive("s"))]
ControllerType = Annotated[Literal["lqr", "lqr_rate", "hinf", "h2hinf"],
                           BeforeValidator(_choice(CONTROLLER_TYPES))]
Names = tuple[str, ...]


def _non_negative(unit: str):
    def check(x: float) -> float:
        if x < 0:
            raise ValueError(f"expected a number >= 0 [{unit}], got {x:g}")
        return x
    return check


def _negative(unit: str):
    def check(x: float) -> float:
        if not x < 0:
            raise ValueError(f"expected a negative number [{unit}], got {x:g}")
        return x
    return check


def _as_count(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"expected a whole number >= 1, got {short(value)}")
    return value


def positive(unit: str):
    """A number > 0 in the given unit (for the message)."""
    return Annotated[float, BeforeValidator(_as_number), AfterValidator(_positive(unit))]


def non_negative(unit: str):
    """A number >= 0 in the given unit (for the message)."""
    return Annotated[float, BeforeValidator(_as_number), AfterValidator(_non_negative(unit))]


def negative(unit: str):
    """A number < 0 in the given unit (for the message)."""
    return Annotated[float, BeforeValidator(_as_number), AfterValidator(_negative(unit))]


def choice(*options: str):
    """One of the given strings, with a "did you mean" when it is close to one."""
    return Annotated[Literal[options], BeforeValidator(_choice(options))]


Count = Annotated[int, BeforeValidator(_as_count)]
