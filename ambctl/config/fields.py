"""Field types of the config: numbers, vectors, matrices, weights, with clear messages.

Each validator raises ``ValueError`` with "expected ..., got ..." (with the unit where
there is one); the loader turns it into a ``Problem`` at the field's path. PyYAML reads
``1e-3`` as a string (YAML 1.1): such strings are accepted as numbers. Every entry of a
vector or matrix must be finite. A matrix (or a vector) can also be read from a file,
``{file: K.npy}`` or ``{file: model.mat, key: K}`` (see ``reading.load_array``); the
folder of relative names comes in the validation context (``base_dir``).
"""

from __future__ import annotations

import difflib
import math
import re
from typing import Annotated, Any, Literal, Union

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, WithJsonSchema

from ..design import registry as _registry

#: controller types the design stage knows (``ambctl.design.registry``)
CONTROLLER_TYPES = _registry.names()
#: controller types that are state feedback (the others are output feedback)
STATE_FEEDBACK = _registry.names(_registry.STATE_FEEDBACK)
#: controller types designed on a generalised plant (mixed-sensitivity weights W1-W3)
GENERALIZED = _registry.names(designed_on=_registry.GENERALIZED_PLANT)
#: controller types designed per bearing axis on a rotor's sensors (no weights)
BEARING_AXES = _registry.names(designed_on=_registry.BEARING_AXES)

def short(value: Any, limit: int = 60) -> str:
    """A repr of a value cut to ``limit`` characters, built lazily: a list of a billion
    items (an alias bomb) costs as much as a short one."""
    out, size = [], 0
    for piece in _pieces(value, limit):
        out.append(piece)
        size += len(piece)
        if size > limit:
            return "".join(out)[:limit - 3] + "..."
    return "".join(out)


def _pieces(value: Any, limit: int):
    if isinstance(value, (list, tuple)):
        opening, closing = ("[", "]") if isinstance(value, list) else ("(", ")")
        yield opening
        for i, item in enumerate(value):
            if i:
                yield ", "
            yield from _pieces(item, limit)
        yield ("," if isinstance(value, tuple) and len(value) == 1 else "") + closing
    elif isinstance(value, dict):
        yield "{"
        for i, (k, v) in enumerate(value.items()):
            if i:
                yield ", "
            yield from _pieces(k, limit)
            yield ": "
            yield from _pieces(v, limit)
        yield "}"
    elif isinstance(value, str) and len(value) > limit:
        yield repr(value[:limit + 1])
    elif (isinstance(value, int) and not isinstance(value, bool)
          and value.bit_length() > 4 * limit):
        yield f"<an integer of about {int(value.bit_length() * 0.30103)} digits>"
    else:
        yield repr(value)


def _float(value: Any) -> float | None:
    """The number a value stands for (nan and inf included), or None if it is none."""
    if type(value) is float:            # the common case first: big matrices
        return value
    if isinstance(value, bool) or value is None:
        return None
    if isinstance(value, (int, float)):
        try:
            return float(value)
        except OverflowError:           # an integer beyond 1.8e308
            return math.inf if value > 0 else -math.inf
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return None
    return None


def _as_number(value: Any) -> float:
    x = _float(value)
    if x is None:
        raise ValueError(f"expected a number, got {short(value)}")
    if not math.isfinite(x):
        raise ValueError(f"expected a finite number, got {short(value)}")
    return x


#: SI prefixes a unit written after a number may carry (for the hint only)
_PREFIXES = {"p": 1e-12, "n": 1e-9, "u": 1e-6, "µ": 1e-6, "μ": 1e-6, "m": 1e-3,
             "c": 1e-2, "k": 1e3, "M": 1e6, "G": 1e9}
_WITH_UNIT = re.compile(r"^\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*(\S.*?)\s*$")


def _unit_hint(value: Any, unit: str) -> str:
    """What a number written with unit text (``'0.4 mm'``) would be in ``unit``, or ''."""
    match = _WITH_UNIT.match(value) if isinstance(value, str) else None
    if match is None:
        return ""
    number, written = float(match.group(1)), match.group(2)
    if written == unit:
        factor = 1.0
    elif written[1:] == unit and written[0] in _PREFIXES:
        factor = _PREFIXES[written[0]]
    else:
        return f" (write the number in [{unit}] without a unit)"
    return (f" (write the number in [{unit}] without a unit: {value.strip()!r} is "
            f"{number * factor:g})")


def _as_number_in(unit: str):
    """Like ``_as_number``, naming the unit [unit] that the number is in."""
    def check(value: Any) -> float:
        if _float(value) is None:
            raise ValueError(f"expected a number [{unit}], got {short(value)}"
                             + _unit_hint(value, unit))
        return _as_number(value)
    return check


def _context_dir(info) -> Any:
    context = getattr(info, "context", None) or {}
    return context.get("base_dir")


def _not_finite(at: str, value: Any, count: int) -> ValueError:
    more = f" ({count:,} entries are not finite)" if count > 1 else ""
    return ValueError(f"every entry must be finite, got {short(value)} at {at}{more}")


def _as_vector(value: Any, info) -> tuple[float, ...]:
    if isinstance(value, dict) and "file" in value:
        from .reading import load_array

        return tuple(load_array(value, base_dir=_context_dir(info), ndim=1).tolist())
    if not isinstance(value, (list, tuple)) or not value:
        raise ValueError(f"expected a non-empty list of numbers, got {short(value)}")
    out = [_float(v) for v in value]
    if None in out:
        i = out.index(None)
        raise ValueError(f"expected a list of numbers, got {short(value[i])} at [{i}]")
    bad = [i for i, x in enumerate(out) if not math.isfinite(x)]
    if bad:
        raise _not_finite(f"[{bad[0]}]", value[bad[0]], len(bad))
    return tuple(out)


def _as_matrix(value: Any, info) -> tuple[tuple[float, ...], ...]:
    if isinstance(value, dict) and "file" in value:
        from .reading import load_array

        arr = load_array(value, base_dir=_context_dir(info), ndim=2)
        return tuple(map(tuple, arr.tolist()))
    expected = "a matrix (a list of equal-length rows of numbers)"
    if (not isinstance(value, (list, tuple)) or not value
            or not all(isinstance(r, (list, tuple)) for r in value)):
        raise ValueError(f"expected {expected}, or {{file: name.npy}}, got {short(value)}")
    rows, bad, first = [], 0, None
    for i, row in enumerate(value):
        out = [_float(v) for v in row]
        if None in out:
            j = out.index(None)
            raise ValueError(f"expected {expected}, got {short(row[j])} at [{i}][{j}]")
        if not row:
            raise ValueError(f"expected {expected}, got an empty row at [{i}]")
        if not all(map(math.isfinite, out)):
            cols = [j for j, x in enumerate(out) if not math.isfinite(x)]
            bad += len(cols)
            first = first or (i, cols[0])
        rows.append(tuple(out))
    if len({len(r) for r in rows}) != 1:
        lengths = [len(r) for r in rows]
        raise ValueError(f"expected {expected}, got rows of lengths "
                         f"{short(lengths)}")
    if bad:
        raise _not_finite(f"[{first[0]}][{first[1]}]", value[first[0]][first[1]], bad)
    return tuple(rows)


def _as_names(value: Any) -> tuple[str, ...]:
    if not isinstance(value, (list, tuple)):
        raise ValueError(f"expected a list of names, got {short(value)}")
    for i, v in enumerate(value):
        if not isinstance(v, str):
            raise ValueError(f"expected a list of names (strings), got {short(v)} at [{i}]")
    return tuple(value)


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


def _as_weight(value: Any, info, *, state: bool = True):
    if isinstance(value, dict) and "file" in value:
        return _as_matrix(value, info)
    forms = ("a number (times I), a list (the diagonal) or a full matrix ({file: name.npy} "
             "too)")
    if isinstance(value, dict):
        if not state:
            raise ValueError(f"expected {forms}; a scaled diagonal (diagonal, scale_at) "
                             f"is a state weight, got {short(value)}")
        return _as_scaled(value)
    if isinstance(value, str) and value.strip().lower() == "energy":
        if not state:
            raise ValueError("'energy' is a state weight; give a number, a list or a matrix")
        return "energy"
    if isinstance(value, (list, tuple)):
        if value and all(isinstance(r, (list, tuple)) for r in value):
            return _as_matrix(value, info)
        try:
            return _as_vector(value, info)
        except ValueError:
            if value and all(_float(v) is not None for v in value):
                raise                   # numbers, but not all finite
    else:
        try:
            return _as_number(value)
        except ValueError:
            if _float(value) is not None:
                raise                   # nan or inf
    if state:
        raise ValueError("expected 'energy', a number (times I), a list (the diagonal), a "
                         "full matrix ({file: name.npy} too) or {diagonal, scale_at: [{at, "
                         f"factor}}]}}, got {short(value)}")
    raise ValueError(f"expected {forms}, got {short(value)}")


def _as_input_weight(value: Any, info):
    return _as_weight(value, info, state=False)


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


# ------------------------------------------------------------------ the JSON Schema
# The schema says what the validators above accept (``ambctl schema``); the checks that
# need several fields (shapes against each other, definiteness, positions on nodes) are
# the loader's alone. Numbers may be written as strings (YAML 1.1 reads 1e-3 as one).

#: a number as a string, as ``float()`` reads it (finite: no nan, no inf)
NUMBER_PATTERN = (r"^\s*[+-]?(\d(_?\d)*(\.(\d(_?\d)*)?)?|\.\d(_?\d)*)"
                  r"([eE][+-]?\d(_?\d)*)?\s*$")


def _number_schema(**bounds: float) -> dict:
    return {"anyOf": [{"type": "number", **bounds},
                      {"type": "string", "pattern": NUMBER_PATTERN}]}


NUMBER_SCHEMA = _number_schema()
#: ``{file: K.npy}`` or ``{file: model.mat, key: K}``, relative to the config's folder
ARRAY_FILE_SCHEMA = {
    "type": "object",
    "description": "a matrix (or vector) in a .npy, .npz or .mat file, relative to the "
                   "config's folder; key: the array's name in a file that holds several",
    "properties": {"file": {"type": "string", "pattern": r"\.([nN][pP][yYzZ]|[mM][aA][tT])$"},
                   "key": {"type": ["string", "null"]}},
    "required": ["file"], "additionalProperties": False}
VECTOR_SCHEMA = {"anyOf": [{"type": "array", "minItems": 1, "items": NUMBER_SCHEMA},
                           ARRAY_FILE_SCHEMA]}
MATRIX_SCHEMA = {"anyOf": [{"type": "array", "minItems": 1,
                            "items": {"type": "array", "minItems": 1,
                                      "items": NUMBER_SCHEMA}},
                           ARRAY_FILE_SCHEMA]}
SCALED_SCHEMA = {
    "type": "object", "description": "a diagonal weight, scaled at the states at rotor "
                                     "positions at [m] by factor",
    "properties": {"diagonal": NUMBER_SCHEMA,
                   "scale_at": {"type": "array", "items": {
                       "type": "object", "properties": {"at": NUMBER_SCHEMA,
                                                        "factor": NUMBER_SCHEMA},
                       "required": ["at", "factor"], "additionalProperties": False}}},
    "additionalProperties": False}
_INPUT_WEIGHT_FORMS = [NUMBER_SCHEMA, VECTOR_SCHEMA["anyOf"][0], MATRIX_SCHEMA["anyOf"][0],
                       ARRAY_FILE_SCHEMA]
INPUT_WEIGHT_SCHEMA = {"anyOf": _INPUT_WEIGHT_FORMS}
STATE_WEIGHT_SCHEMA = {"anyOf": [{"type": "string",
                                  "pattern": r"^\s*[eE][nN][eE][rR][gG][yY]\s*$"},
                                 *_INPUT_WEIGHT_FORMS, SCALED_SCHEMA]}

Number = Annotated[float, BeforeValidator(_as_number), WithJsonSchema(NUMBER_SCHEMA)]
Vector = Annotated[tuple[float, ...], BeforeValidator(_as_vector),
                   WithJsonSchema(VECTOR_SCHEMA)]
Matrix = Annotated[tuple[tuple[float, ...], ...], BeforeValidator(_as_matrix),
                   WithJsonSchema(MATRIX_SCHEMA)]
WeightSpec = Annotated[Union[Literal["energy"], float, tuple[float, ...],
                             tuple[tuple[float, ...], ...], ScaledDiagonal],
                       BeforeValidator(_as_weight), WithJsonSchema(STATE_WEIGHT_SCHEMA)]
#: R and S: a number, a list or a matrix (not 'energy', not a scaled diagonal)
InputWeightSpec = Annotated[Union[float, tuple[float, ...], tuple[tuple[float, ...], ...]],
                            BeforeValidator(_as_input_weight),
                            WithJsonSchema(INPUT_WEIGHT_SCHEMA)]
Seconds = Annotated[float, BeforeValidator(_as_number_in("s")), AfterValidator(_positive("s")),
                    WithJsonSchema(_number_schema(exclusiveMinimum=0))]
ControllerType = Annotated[Literal[CONTROLLER_TYPES],
                           BeforeValidator(_choice(CONTROLLER_TYPES))]
Names = Annotated[tuple[str, ...], BeforeValidator(_as_names),
                  WithJsonSchema({"type": "array", "items": {"type": "string"}})]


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
    return Annotated[float, BeforeValidator(_as_number_in(unit)), AfterValidator(_positive(unit)),
                     WithJsonSchema(_number_schema(exclusiveMinimum=0))]


def non_negative(unit: str):
    """A number >= 0 in the given unit (for the message)."""
    return Annotated[float, BeforeValidator(_as_number_in(unit)), AfterValidator(_non_negative(unit)),
                     WithJsonSchema(_number_schema(minimum=0))]


def negative(unit: str):
    """A number < 0 in the given unit (for the message)."""
    return Annotated[float, BeforeValidator(_as_number_in(unit)), AfterValidator(_negative(unit)),
                     WithJsonSchema(_number_schema(exclusiveMaximum=0))]


def angle_deg():
    """An angle in degrees, -180 to 180 (for an axis's mounting angle)."""
    def check(x: float) -> float:
        if not -180 <= x <= 180:
            raise ValueError(f"expected an angle from -180 to 180 [deg], got {x:g}")
        return x
    return Annotated[float, BeforeValidator(_as_number), AfterValidator(check),
                     WithJsonSchema(_number_schema(minimum=-180, maximum=180))]


def choice(*options: str):
    """One of the given strings, with a "did you mean" when it is close to one."""
    return Annotated[Literal[options], BeforeValidator(_choice(options))]


Count = Annotated[int, BeforeValidator(_as_count),
                  WithJsonSchema({"type": "integer", "minimum": 1})]


def _as_whole(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"expected a whole number >= 0, got {short(value)}")
    return value


#: a whole number >= 0 (e.g. samples of delay)
Whole = Annotated[int, BeforeValidator(_as_whole),
                  WithJsonSchema({"type": "integer", "minimum": 0})]


def _as_auto_bool(value: Any):
    if isinstance(value, bool) or value == "auto":
        return value
    raise ValueError(f"expected true, false or auto, got {short(value)}")


#: true, false or "auto" (e.g. discretise.design_for_delay)
AutoBool = Annotated[Union[bool, Literal["auto"]], BeforeValidator(_as_auto_bool),
                     WithJsonSchema({"anyOf": [{"type": "boolean"}, {"const": "auto"}]})]


def _as_pade_order(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 4:
        raise ValueError(f"expected a whole number from 1 to 4, got {short(value)}")
    return value


#: the order of a Padé approximation of a delay, 1 to 4
PadeOrder = Annotated[int, BeforeValidator(_as_pade_order),
                      WithJsonSchema({"type": "integer", "minimum": 1, "maximum": 4})]


def _as_positive_or_list(unit: str):
    def check(value: Any) -> float | tuple[float, ...]:
        if isinstance(value, (list, tuple)):
            if not value:
                raise ValueError(f"expected a positive number [{unit}] or a non-empty list "
                                 f"of them, got []")
            out = []
            for i, v in enumerate(value):
                try:
                    x = _positive(unit)(_as_number(v))
                except ValueError as exc:
                    raise ValueError(f"{exc} at [{i}]") from None
                out.append(x)
            return tuple(out)
        return _positive(unit)(_as_number(value))
    return check


def positive_or_list(unit: str):
    """A number > 0 in the given unit, or a non-empty list of them (one per item)."""
    bound = _number_schema(exclusiveMinimum=0)
    return Annotated[Union[float, tuple[float, ...]],
                     BeforeValidator(_as_positive_or_list(unit)),
                     WithJsonSchema({"anyOf": [*bound["anyOf"],
                                               {"type": "array", "minItems": 1,
                                                "items": bound}]})]
