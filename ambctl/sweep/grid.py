"""A sweep's grid: the values of each swept key, parsed (never evaluated), and its points.

A swept key's values are written as

- a list, ``[0.1, 1, 10]`` (read as YAML: numbers, strings, lists, ...);
- ``linspace(a, b, n)``: n numbers from a to b, evenly spaced (``numpy.linspace``);
- ``logspace(a, b, n)``: n numbers from 10**a to 10**b, evenly spaced in the exponent
  (``numpy.logspace``: a and b are exponents).

Anything else (a bare number, ``range(3)``, ``np.linspace(...)``, an expression) is
refused with the key's field path. ``--grid`` keys (``sweep.grid``) form a Cartesian
product, the first key varying slowest; ``--zip`` keys (``sweep.zip``) are paired element
by element (same lengths) and form one more factor of the product, after the grid keys.
"""

from __future__ import annotations

import itertools
import json
import math
import re
import typing
from dataclasses import dataclass

#: the most values of one swept key, and the most points of a sweep
MAX_VALUES = 100_000
MAX_POINTS = 1_000_000

_NUMBER = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_SPACE = re.compile(rf"^\s*(linspace|logspace)\s*\(\s*({_NUMBER})\s*,\s*({_NUMBER})\s*,"
                    rf"\s*(\d+)\s*\)\s*$")
_FORMS = ("a list ([0.1, 1, 10]), linspace(a, b, n) or logspace(a, b, n) (numpy's "
          "meaning: n values from 10**a to 10**b)")


def _short(value: typing.Any) -> str:
    from ..config.fields import short

    return short(value)


def parse_values(spec: typing.Any) -> tuple:
    """The values a swept key takes.

    Parameters
    ----------
    spec : str or list
        ``linspace(a, b, n)``, ``logspace(a, b, n)`` or a list written as YAML
        (``[0.1, 1, 10]``); or a list (from the config's ``sweep:`` section).

    Returns
    -------
    tuple
        The values, in order: floats for linspace/logspace, the list's items otherwise.

    Raises
    ------
    ValueError
        For anything else (the message says what is accepted); for n < 1, more than
        ``MAX_VALUES`` values, an empty list or a value that is not finite.
    """
    if isinstance(spec, (list, tuple)):
        values = tuple(spec)
    elif isinstance(spec, str):
        m = _SPACE.match(spec)
        if m:
            kind, a, b, n = m.group(1), float(m.group(2)), float(m.group(3)), int(m.group(4))
            if not (math.isfinite(a) and math.isfinite(b)):
                raise ValueError(f"{kind}: expected finite a and b, got {spec.strip()!r}")
            if not 1 <= n <= MAX_VALUES:
                raise ValueError(f"{kind}: expected n from 1 to {MAX_VALUES:,}, got {n}")
            if kind == "logspace" and max(abs(a), abs(b)) > 300:
                raise ValueError(f"logspace: the exponents must be within ±300 (10**a "
                                 f"must be a finite number), got {spec.strip()!r}")
            step = (b - a) / (n - 1) if n > 1 else 0.0
            points = [a + k * step for k in range(n)]
            if n > 1:
                points[-1] = b          # numpy.linspace's end point, exactly
            return tuple(10.0 ** x for x in points) if kind == "logspace" else tuple(points)
        text = spec.strip()
        if not text.startswith("["):
            raise ValueError(f"expected {_FORMS}, got {_short(spec)}")
        from ..config.reading import parse_yaml
        from ..errors import ConfigError

        try:
            parsed = parse_yaml(text, source="--grid")
        except ConfigError as exc:
            raise ValueError(f"cannot read the list {_short(spec)}: "
                             f"{exc.problems[0].message}") from None
        if not isinstance(parsed, list):
            raise ValueError(f"expected {_FORMS}, got {_short(spec)}")
        values = tuple(parsed)
    else:
        raise ValueError(f"expected {_FORMS}, got {_short(spec)}")
    if not values:
        raise ValueError("expected at least one value, got an empty list")
    if len(values) > MAX_VALUES:
        raise ValueError(f"expected at most {MAX_VALUES:,} values, got {len(values):,}")
    for v in values:
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"every value must be finite, got {v}")
        if isinstance(v, dict):
            raise ValueError(f"expected plain values (numbers, strings, lists), got the "
                             f"mapping {_short(v)}; sweep its keys one by one")
    return values


def check_key(key: str) -> str:
    """A swept key's path, checked (``weights.S``, ``rotor.bearings[0].bias.current``).

    Parameters
    ----------
    key : str
        The key path.

    Returns
    -------
    str
        The path, stripped.

    Raises
    ------
    ValueError
        For a path that cannot be read, or one under ``sweep`` or ``output`` (they do not
        change a point's results).
    """
    from ..config import parse_key_path

    key = key.strip()
    parts = parse_key_path(key)
    if parts[0] in ("sweep", "output"):
        raise ValueError(f"{parts[0]}: cannot be swept (it does not change a point's "
                         f"results)")
    return key


@dataclass(frozen=True)
class Axis:
    """One swept key.

    Parameters
    ----------
    key : str
        Its path in the config (``weights.S``).
    values : tuple
        The values it takes.
    flag : str
        ``--grid`` (a factor of the product) or ``--zip`` (paired with the other zipped
        keys), for messages.
    """

    key: str
    values: tuple
    flag: str = "--grid"


@dataclass(frozen=True)
class Point:
    """One point of a sweep: the values of the swept keys.

    Parameters
    ----------
    index : int
        Its place in the grid's order (0 first); the final CSV is in this order.
    values : tuple of (str, object)
        Each swept key and its value, in the grid's key order.
    overrides : tuple of str
        The same as ``key=value`` items, applied like ``--set``.
    flags : tuple of str
        ``--grid`` or ``--zip`` for each, for messages.
    """

    index: int
    values: tuple
    overrides: tuple[str, ...]
    flags: tuple[str, ...]


def yaml_value(value: typing.Any) -> str:
    """A value written so that YAML reads it back as the same value (the text of a
    ``key=value`` override).

    Parameters
    ----------
    value : object
        A number, string, bool, None or a list of them.

    Returns
    -------
    str
        E.g. ``0.001``, ``1.0e-05`` (YAML 1.1 needs the dot), ``"lqr"``, ``[1, 2]``.
    """
    if isinstance(value, bool) or value is None:
        return json.dumps(value)
    if isinstance(value, float):
        text = repr(value)
        mantissa, e, exponent = text.partition("e")
        if e and "." not in mantissa:
            text = f"{mantissa}.0e{exponent}"
        return text
    if isinstance(value, int):
        return str(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(yaml_value(v) for v in value) + "]"
    return json.dumps(str(value))


@dataclass(frozen=True)
class Grid:
    """A sweep's keys and their values.

    Parameters
    ----------
    axes : tuple of Axis
        The ``--grid`` keys: a Cartesian product, the first varying slowest.
    zipped : tuple of Axis
        The ``--zip`` keys: paired element by element, one more factor after the axes.
    """

    axes: tuple[Axis, ...] = ()
    zipped: tuple[Axis, ...] = ()

    @property
    def keys(self) -> tuple[str, ...]:
        """Every swept key, in the grid's order."""
        return tuple(a.key for a in self.axes + self.zipped)

    @property
    def size(self) -> int:
        """The number of points."""
        n = math.prod(len(a.values) for a in self.axes)
        return n * (len(self.zipped[0].values) if self.zipped else 1)

    def points(self) -> list[Point]:
        """Every point, in the grid's order.

        Returns
        -------
        list of Point
        """
        factors = [[((a.key, v, a.flag),) for v in a.values] for a in self.axes]
        if self.zipped:
            factors.append([tuple((a.key, a.values[i], a.flag) for a in self.zipped)
                            for i in range(len(self.zipped[0].values))])
        out = []
        for index, combo in enumerate(itertools.product(*factors)):
            items = [item for group in combo for item in group]
            out.append(Point(index, tuple((k, v) for k, v, _ in items),
                             tuple(f"{k}={yaml_value(v)}" for k, v, _ in items),
                             tuple(f for _, _, f in items)))
        return out


def _entry(item: str, flag: str) -> tuple[str, str]:
    key, sep, raw = item.partition("=")
    if not sep or not key.strip():
        raise _ItemError(item.strip() or item, f"expected {flag} key.path=VALUES, e.g. "
                                               f"{flag} weights.S=logspace(-3,2,11)")
    return key.strip(), raw


class _ItemError(ValueError):
    def __init__(self, path: str, message: str):
        super().__init__(message)
        self.path = path


def build_grid(grid: typing.Mapping[str, typing.Any] | typing.Sequence[str] = (),
               zipped: typing.Mapping[str, typing.Any] | typing.Sequence[str] = (), *,
               source: str = "--grid", prefix: str = "") -> Grid:
    """Read a sweep's keys and values, from the command line or the ``sweep:`` section.

    Parameters
    ----------
    grid : mapping of str to spec, or sequence of str
        The Cartesian keys: ``{key: spec}`` (the config) or ``key=spec`` items
        (``--grid``); a spec as ``parse_values`` takes.
    zipped : mapping of str to spec, or sequence of str
        The keys paired element by element (``--zip``), all of the same length.
    source : str
        Where they came from, for the error (``--grid``, or the config file).
    prefix : str
        Prefix of the field paths in messages (``sweep.`` for the config).

    Returns
    -------
    Grid

    Raises
    ------
    ConfigError
        With every problem: the key's path (``weights.S``, ``sweep.grid.weights.S``),
        what is expected and what was found.
    """
    from ..errors import ConfigError, Problem

    problems: list[Problem] = []
    built: dict[str, list[Axis]] = {"grid": [], "zip": []}
    seen: set[str] = set()
    for part, given, flag in (("grid", grid, "--grid"), ("zip", zipped, "--zip")):
        items = (list(given.items()) if isinstance(given, typing.Mapping) else
                 [(None, s) for s in given])
        for key, spec in items:
            where = f"{prefix}{part}." if prefix else ""
            try:
                if key is None:
                    key, spec = _entry(spec, flag)
                path = f"{where}{key}"
                key = check_key(str(key))
                if key in seen:
                    raise ValueError(f"swept twice (in {flag} and before); give each key "
                                     f"once")
                seen.add(key)
                built[part].append(Axis(key, parse_values(spec), flag))
            except _ItemError as exc:
                problems.append(Problem(f"{where}{exc.path}", str(exc)))
            except ValueError as exc:
                problems.append(Problem(path, str(exc)))
    z = built["zip"]
    if len({len(a.values) for a in z}) > 1:
        lengths = ", ".join(f"{a.key}: {len(a.values)}" for a in z)
        problems.append(Problem(f"{prefix}zip" if prefix else "--zip",
                                f"the zipped keys must have the same number of values, "
                                f"got {lengths}"))
    if not problems and not built["grid"] and not z:
        problems.append(Problem(f"{prefix}grid" if prefix else "--grid",
                                "nothing to sweep: give --grid key=VALUES (or --zip), or "
                                "sweep.grid in the config"))
    g = Grid(tuple(built["grid"]), tuple(z))
    if not problems and g.size > MAX_POINTS:
        problems.append(Problem(f"{prefix}grid" if prefix else "--grid",
                                f"the sweep has {g.size:,} points, more than the "
                                f"{MAX_POINTS:,} accepted"))
    if problems:
        raise ConfigError(source, problems)
    return g
