"""Field types of the config: numbers, vectors, matrices, weights, with clear messages.

Each validator raises ``ValueError`` with "expected ..., got ..." (with the unit where
there is one); the loader turns it into a ``Problem`` at the field's path. PyYAML reads
``1e-3`` as a string (YAML 1.1): such strings are accepted as numbers.
"""

from __future__ import annotations

import difflib
import math
from typing import Annotated, Any, Literal, Union

from pydantic import AfterValidator, BeforeValidator

#: controller types the design stage knows
CONTROLLER_TYPES = ("lqr", "lqr_rate")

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


def _as_weight(value: Any):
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
    raise ValueError("expected 'energy', a number (times I), a list (the diagonal) or a "
                     f"full matrix, got {short(value)}")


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
                             tuple[tuple[float, ...], ...]], BeforeValidator(_as_weight)]
Seconds = Annotated[float, BeforeValidator(_as_number), AfterValidator(_positive("s"))]
ControllerType = Annotated[Literal["lqr", "lqr_rate"],
                           BeforeValidator(_choice(CONTROLLER_TYPES))]
Names = tuple[str, ...]
