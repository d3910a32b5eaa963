"""Config stage: YAML -> ``Config``. Every input check lives here.

``load(path)`` reads the file with ``yaml.safe_load``, applies ``--set`` overrides,
validates the structure with pydantic models (unknown keys forbidden, each with a
"did you mean"), then checks what needs more than one field: matrix shapes against each
other, symmetry and definiteness of the weights, stabilisability of (A, B) and
detectability of (A, Q^½), on the augmented pair for ``lqr_rate``. All problems found
are reported together in one ``ConfigError``, each with its field path.

Values are SI. YAML 1.1 (PyYAML) reads ``1e-3`` as a string; numbers written that way
are accepted as numbers.
"""

from __future__ import annotations

import difflib
import math
import re
import types as _pytypes
import typing
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
import yaml
from pydantic import (AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field,
                      ValidationError, model_validator)

from .errors import ConfigError, Problem

#: controller types the design stage knows
CONTROLLER_TYPES = ("lqr", "lqr_rate")
#: the largest simulation the loader accepts, in samples
MAX_SAMPLES = 2_000_000


# ---------------------------------------------------------------------------- field types

def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _as_number(value: Any) -> float:
    if isinstance(value, bool) or value is None:
        raise ValueError(f"expected a number, got {_short(value)}")
    if isinstance(value, (int, float)):
        x = float(value)
    elif isinstance(value, str):
        try:
            x = float(value)
        except ValueError:
            raise ValueError(f"expected a number, got {_short(value)}") from None
    else:
        raise ValueError(f"expected a number, got {_short(value)}")
    if not math.isfinite(x):
        raise ValueError(f"expected a finite number, got {_short(value)}")
    return x


def _as_vector(value: Any) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or not value:
        raise ValueError(f"expected a non-empty list of numbers, got {_short(value)}")
    try:
        return tuple(_as_number(v) for v in value)
    except ValueError:
        raise ValueError(f"expected a list of numbers, got {_short(value)}") from None


def _as_matrix(value: Any) -> tuple[tuple[float, ...], ...]:
    expected = "a matrix (a list of equal-length rows of numbers)"
    if (not isinstance(value, (list, tuple)) or not value
            or not all(isinstance(r, (list, tuple)) for r in value)):
        raise ValueError(f"expected {expected}, got {_short(value)}")
    try:
        rows = tuple(_as_vector(r) for r in value)
    except ValueError:
        raise ValueError(f"expected {expected}, got {_short(value)}") from None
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
                     f"full matrix, got {_short(value)}")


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
                         f"got {_short(value)}{hint}")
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


# ------------------------------------------------------------------------------- sections

class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SecondOrderPlant(_Section):
    """M q'' + C q' + K q = F u."""

    M: Matrix = Field(description="mass matrix [kg], symmetric positive definite")
    K: Matrix = Field(description="stiffness matrix [N/m]")
    F: Matrix = Field(description="force input matrix, one column per input")
    C: Matrix | None = Field(None, description="damping matrix [N s/m]; zero if omitted")
    dofs: Names | None = Field(None, description="names of the degrees of freedom")


class StateSpacePlant(_Section):
    """x' = A x + B u."""

    A: Matrix = Field(description="state matrix [1/s]")
    B: Matrix = Field(description="input matrix, one column per input")
    states: Names | None = Field(None, description="names of the states")


class PlantSection(_Section):
    """The plant: exactly one of ``second_order`` and ``state_space``."""

    second_order: SecondOrderPlant | None = None
    state_space: StateSpacePlant | None = None
    inputs: Names | None = Field(None, description="names of the inputs (forces)")

    @model_validator(mode="after")
    def _one_form(self):
        if (self.second_order is None) == (self.state_space is None):
            raise ValueError("expected exactly one of second_order, state_space")
        return self


class WeightsSection(_Section):
    """Cost weights: 'energy' (Q only), a number (times I), a list (diagonal) or a matrix."""

    Q: WeightSpec = Field(description="state weight; 'energy' is blockdiag(K, M)")
    R: WeightSpec = Field(description="force weight, positive definite")
    S: WeightSpec | None = Field(None, description="force-rate weight (lqr_rate), "
                                                   "positive definite")


class ControllerSection(_Section):
    type: ControllerType = Field(description="the controller to design")
    compare: tuple[ControllerType, ...] = Field(
        (), description="also design these, evaluated on the same cost")


class InitialState(_Section):
    """Initial state: q and qdot for a second-order plant, x for a state-space one."""

    q: Vector | None = Field(None, description="initial displacements [m]")
    qdot: Vector | None = Field(None, description="initial velocities [m/s]")
    x: Vector | None = Field(None, description="initial state (state-space plant)")
    u: Vector | None = Field(None, description="initial force (lqr_rate); zero if omitted")


class SimulateSection(_Section):
    initial: InitialState
    t_end: Seconds = Field(description="horizon [s]")
    dt: Seconds = Field(description="output sample interval [s]")


class OutputSection(_Section):
    dir: str | None = Field(None, description="output folder; default out/<config file name>")
    plots: bool = Field(True, description="write PNG plots")


class Config(_Section):
    """A whole ambctl config."""

    name: str | None = Field(None, description="short name of the machine or case")
    description: str | None = None
    plant: PlantSection
    weights: WeightsSection
    controller: ControllerSection
    simulate: SimulateSection | None = None
    output: OutputSection = OutputSection()

    @property
    def kinds(self) -> tuple[str, ...]:
        """The controller types to design: the main one first, then those compared."""
        return (self.controller.type,) + tuple(
            k for k in dict.fromkeys(self.controller.compare) if k != self.controller.type)


def schema() -> dict:
    """JSON Schema of the config, for editors."""
    return Config.model_json_schema()


# ------------------------------------------------------------------------------- loading

def load(path: str | Path, overrides: typing.Sequence[str] = ()) -> Config:
    """Read, override and validate a config file.

    Parameters
    ----------
    path : str or Path
        The YAML file.
    overrides : sequence of str
        ``key.path=value`` items (``--set``); values are parsed as YAML scalars or lists.

    Returns
    -------
    Config
        The validated config.

    Raises
    ------
    ConfigError
        With every problem found, each naming its field path.
    """
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(source, [Problem("", f"cannot read the file: {exc.strerror}")])
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(source, [Problem("", f"not valid YAML{where}: {problem}")])
    if not isinstance(data, dict):
        raise ConfigError(source, [Problem("", f"expected a mapping of sections at the top "
                                               f"level, got {_short(data)}")])
    apply_overrides(data, overrides)
    return validate(data, source=source)


def validate(data: dict, *, source: str = "<config>") -> Config:
    """Validate a config mapping (as read from YAML).

    Parameters
    ----------
    data : dict
        The document.
    source : str
        Where it came from, for messages.

    Returns
    -------
    Config
    """
    try:
        cfg = Config.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(source, [_describe(e) for e in exc.errors()]) from None
    problems = check_physics(cfg)
    if problems:
        raise ConfigError(source, problems)
    return cfg


_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")


def parse_key_path(key: str) -> list[str | int]:
    """Split a field path into keys and list indices.

    Parameters
    ----------
    key : str
        A path such as ``rotor.bearings[1].gap``.

    Returns
    -------
    list of str or int
        E.g. ['rotor', 'bearings', 1, 'gap'].
    """
    parts: list[str | int] = []
    pos = 0
    while pos < len(key):
        if parts and key[pos] == "." and isinstance(parts[-1], (str, int)):
            pos += 1
        m = _TOKEN.match(key, pos)
        if not m:
            raise ValueError(f"cannot read the key path {key!r} at character {pos + 1}")
        parts.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
        pos = m.end()
    if not parts or not isinstance(parts[0], str):
        raise ValueError(f"cannot read the key path {key!r}")
    return parts


def apply_overrides(data: dict, overrides: typing.Sequence[str]) -> None:
    """Apply ``key.path=value`` overrides in place (values parsed by ``yaml.safe_load``).

    Parameters
    ----------
    data : dict
        The document as read from YAML; changed in place.
    overrides : sequence of str
        ``key.path=value`` items, e.g. ``weights.S=10`` or ``simulate.initial.q[1]=0``.

    Raises
    ------
    ConfigError
        For an override that cannot be read or applied.
    """
    problems = []
    for item in overrides:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            problems.append(Problem(item, "expected --set key.path=value"))
            continue
        try:
            parts = parse_key_path(key)
            value = yaml.safe_load(raw) if raw.strip() else None
        except (ValueError, yaml.YAMLError) as exc:
            problems.append(Problem(key, f"cannot read --set {item!r}: {exc}"))
            continue
        node: Any = data
        for i, part in enumerate(parts[:-1]):
            nxt = parts[i + 1]
            if isinstance(part, int):
                if not isinstance(node, list) or part >= len(node):
                    problems.append(Problem(key, f"no list item [{part}] to set"))
                    break
                node = node[part]
            else:
                if not isinstance(node, dict):
                    problems.append(Problem(key, f"{part!r} is not inside a mapping"))
                    break
                if node.get(part) is None:
                    node[part] = [] if isinstance(nxt, int) else {}
                node = node[part]
        else:
            last = parts[-1]
            if isinstance(last, int):
                if isinstance(node, list) and last < len(node):
                    node[last] = value
                else:
                    problems.append(Problem(key, f"no list item [{last}] to set"))
            elif isinstance(node, dict):
                node[last] = value
            else:
                problems.append(Problem(key, f"{last!r} is not inside a mapping"))
    if problems:
        raise ConfigError("--set", problems)


# -------------------------------------------------------------------------- messages

def format_path(loc: typing.Sequence[str | int]) -> str:
    """Format a location as a field path.

    Parameters
    ----------
    loc : sequence of str or int
        Keys and list indices, e.g. ('rotor', 'bearings', 1, 'gap').

    Returns
    -------
    str
        The path, e.g. ``rotor.bearings[1].gap``.
    """
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _unwrap(annotation):
    """The model class (or None) that a field annotation holds, through Optional/tuple."""
    while True:
        origin = typing.get_origin(annotation)
        if origin is Annotated:
            annotation = typing.get_args(annotation)[0]
        elif origin in (Union, _pytypes.UnionType):
            args = [a for a in typing.get_args(annotation) if a is not type(None)]
            models = [a for a in args if isinstance(a, type) and issubclass(a, BaseModel)]
            annotation = models[0] if models else args[0]
        elif origin in (list, tuple):
            annotation = typing.get_args(annotation)[0]
        else:
            return annotation if isinstance(annotation, type) and issubclass(
                annotation, BaseModel) else None


def _known_keys(loc) -> list[str]:
    model = Config
    for part in loc:
        if isinstance(part, int):
            continue
        field = model.model_fields.get(part)
        model = _unwrap(field.annotation) if field else None
        if model is None:
            return []
    return list(model.model_fields)


def _describe(err: dict) -> Problem:
    loc = tuple(p for p in err["loc"] if isinstance(p, (str, int)))
    kind, value = err["type"], err.get("input")
    path = format_path(loc)
    if kind == "extra_forbidden":
        close = difflib.get_close_matches(str(loc[-1]), _known_keys(loc[:-1]), n=1)
        hint = f" (did you mean {close[0]}?)" if close else ""
        known = ", ".join(_known_keys(loc[:-1]))
        return Problem(path, f"unknown key{hint}; expected one of: {known}")
    if kind == "missing":
        return Problem(path, "required, but missing")
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return Problem(path, f"expected a mapping of keys, got {_short(value)}")
    if kind == "value_error":
        return Problem(path, str(err["ctx"]["error"]))
    if kind in ("tuple_type", "list_type"):
        return Problem(path, f"expected a list, got {_short(value)}")
    if kind == "string_type":
        return Problem(path, f"expected a string, got {_short(value)}")
    if kind == "bool_parsing" or kind == "bool_type":
        return Problem(path, f"expected true or false, got {_short(value)}")
    return Problem(path, f"{err['msg']}, got {_short(value)}")


# ------------------------------------------------------------------------------ physics

def _shape_problem(path: str, arr: np.ndarray, shape: tuple[int, int], what: str):
    if arr.shape != shape:
        return Problem(path, f"expected a {shape[0]}x{shape[1]} matrix ({what}), got "
                             f"{arr.shape[0]}x{arr.shape[1]}")
    return None


def _definiteness_problem(path: str, W: np.ndarray, *, strict: bool, unit: str | None):
    unit = f" {unit}" if unit else ""
    asym = np.max(np.abs(W - W.T)) if W.size else 0.0
    scale = max(1.0, float(np.max(np.abs(W)))) if W.size else 1.0
    if asym > 1e-9 * scale:
        return Problem(path, f"expected a symmetric matrix{unit}, got one with "
                             f"|W - W'|max = {asym:.3g}")
    low = float(np.min(np.linalg.eigvalsh(0.5 * (W + W.T))))
    tol = 1e-12 * scale
    if strict and low <= tol:
        return Problem(path, f"expected a positive definite matrix{unit}, got smallest "
                             f"eigenvalue {low:.3g}")
    if not strict and low < -tol:
        return Problem(path, f"expected a positive semidefinite matrix{unit}, got "
                             f"smallest eigenvalue {low:.3g}")
    return None


def _uncontrollable_modes(A, B, tol=1e-9) -> list[complex]:
    """Eigenvalues with Re >= 0 at which rank [A - λI, B] < n (PBH test)."""
    n = A.shape[0]
    bad = []
    for lam in np.linalg.eigvals(A):
        if lam.real < -tol * max(1.0, abs(lam)):
            continue
        s = np.linalg.svd(np.hstack([A - lam * np.eye(n), B]), compute_uv=False)
        if s[-1] <= tol * max(1.0, s[0]):
            bad.append(complex(lam))
    return bad


def _fmt_modes(modes: list[complex]) -> str:
    return ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in modes[:4])


def check_physics(cfg: Config) -> list[Problem]:
    """Checks that need several fields: shapes, definiteness, stabilisability, detectability.

    Parameters
    ----------
    cfg : Config
        A structurally valid config.

    Returns
    -------
    list of Problem
        Empty when the config can be used.
    """
    from .design.lqr import augment
    from .design.weights import augmented_weight, resolve_weights
    from .model import build_plant

    problems: list[Problem] = []

    def add(p):
        if p is not None:
            problems.append(p)

    plant_cfg = cfg.plant
    if plant_cfg.second_order is not None:
        so = plant_cfg.second_order
        base = "plant.second_order"
        M, K, F = (np.array(x) for x in (so.M, so.K, so.F))
        d = M.shape[0]
        add(_shape_problem(f"{base}.M", M, (d, d), "square"))
        add(_shape_problem(f"{base}.K", K, (d, d), "same size as M"))
        if F.shape[0] != d:
            add(Problem(f"{base}.F", f"expected {d} rows (one per degree of freedom in M), "
                                     f"got {F.shape[0]}"))
        if so.C is not None:
            add(_shape_problem(f"{base}.C", np.array(so.C), (d, d), "same size as M"))
        if M.shape == (d, d):
            add(_definiteness_problem(f"{base}.M", M, strict=True, unit="[kg]"))
        if so.dofs is not None and len(so.dofs) != d:
            add(Problem(f"{base}.dofs", f"expected {d} names, got {len(so.dofs)}"))
        m = F.shape[1]
    else:
        ss = plant_cfg.state_space
        A, B = np.array(ss.A), np.array(ss.B)
        n = A.shape[0]
        add(_shape_problem("plant.state_space.A", A, (n, n), "square"))
        if B.shape[0] != n:
            add(Problem("plant.state_space.B", f"expected {n} rows (one per state), "
                                               f"got {B.shape[0]}"))
        if ss.states is not None and len(ss.states) != n:
            add(Problem("plant.state_space.states", f"expected {n} names, got "
                                                    f"{len(ss.states)}"))
        m = B.shape[1]
    if plant_cfg.inputs is not None and len(plant_cfg.inputs) != m:
        add(Problem("plant.inputs", f"expected {m} names (one per input), got "
                                    f"{len(plant_cfg.inputs)}"))
    if problems:
        return problems

    plant = build_plant(plant_cfg)
    n = plant.n_states
    if cfg.weights.Q == "energy" and plant.M is None:
        add(Problem("weights.Q", "'energy' needs a second-order plant (M and K); give Q as "
                                 "a number, a list or a matrix"))
    for key in ("R", "S"):
        if getattr(cfg.weights, key) == "energy":
            add(Problem(f"weights.{key}", "'energy' is a state weight; give a number, a "
                                          "list or a matrix"))
    if "lqr_rate" in cfg.kinds and cfg.weights.S is None:
        add(Problem("weights.S", "required by lqr_rate (the force-rate weight "
                                 "[1/(input unit/s)^2]), but missing"))
    if problems:
        return problems
    weights = resolve_weights(cfg.weights, plant)
    for key, W, size, strict, what in (("Q", weights.Q, n, False, "one row per state"),
                                       ("R", weights.R, m, True, "one row per input"),
                                       ("S", weights.S, m, True, "one row per input")):
        if W is None:
            continue
        spec = getattr(cfg.weights, key)
        if isinstance(spec, tuple) and not isinstance(spec[0], tuple):
            bad = None if len(spec) == size else Problem(
                f"weights.{key}", f"expected {size} diagonal values ({what}), got {len(spec)}")
        else:
            bad = _shape_problem(f"weights.{key}", W, (size, size), what)
        if bad is None and key == "Q" and cfg.weights.Q == "energy":
            bad = _definiteness_problem("weights.Q", W, strict=False,
                                        unit="(Q = energy = blockdiag(K, M), so K must be "
                                             "positive semidefinite; give Q explicitly)")
        elif bad is None:
            bad = _definiteness_problem(f"weights.{key}", W, strict=strict, unit=None)
        add(bad)
    if problems:
        return problems

    for kind in cfg.kinds:
        if kind == "lqr":
            A, B, Qw = plant.A, plant.B, weights.Q
            pair = "(A, B)"
        else:
            (A, B), Qw = augment(plant), augmented_weight(weights)
            pair = "the augmented pair (A_a, B_a) of lqr_rate"
        bad = _uncontrollable_modes(A, B)
        if bad:
            add(Problem("plant", f"{pair} is not stabilisable: the modes at "
                                 f"{_fmt_modes(bad)} rad/s cannot be moved by the inputs"))
        bad = _uncontrollable_modes(A.T, Qw)
        if bad:
            add(Problem("weights.Q", f"{kind}: (A, Q^1/2) is not detectable: the modes at "
                                     f"{_fmt_modes(bad)} rad/s are not weighted by Q; "
                                     f"weight the states they move"))
    if cfg.simulate is not None:
        problems += _check_simulate(cfg.simulate, plant)
    return problems


def _check_simulate(sim: SimulateSection, plant) -> list[Problem]:
    problems = []
    ini = sim.initial
    if plant.M is not None:
        d = plant.M.shape[0]
        if ini.x is not None:
            problems.append(Problem("simulate.initial.x", "a second-order plant takes q and "
                                                          "qdot, not x"))
        if ini.q is None and ini.qdot is None:
            problems.append(Problem("simulate.initial", "expected q [m] and/or qdot [m/s]"))
        for key in ("q", "qdot"):
            vec = getattr(ini, key)
            if vec is not None and len(vec) != d:
                problems.append(Problem(f"simulate.initial.{key}",
                                        f"expected {d} values (one per degree of freedom), "
                                        f"got {len(vec)}"))
    else:
        for key in ("q", "qdot"):
            if getattr(ini, key) is not None:
                problems.append(Problem(f"simulate.initial.{key}",
                                        "a state-space plant takes x, not q and qdot"))
        if ini.x is None:
            problems.append(Problem("simulate.initial.x", "required, but missing"))
        elif len(ini.x) != plant.n_states:
            problems.append(Problem("simulate.initial.x", f"expected {plant.n_states} values "
                                                          f"(one per state), got {len(ini.x)}"))
    if ini.u is not None and len(ini.u) != plant.n_inputs:
        problems.append(Problem("simulate.initial.u", f"expected {plant.n_inputs} values "
                                                      f"(one per input), got {len(ini.u)}"))
    if sim.dt >= sim.t_end:
        problems.append(Problem("simulate.dt", f"expected less than t_end = {sim.t_end:g} s, "
                                               f"got {sim.dt:g} s"))
    elif sim.t_end / sim.dt > MAX_SAMPLES:
        problems.append(Problem("simulate.dt", f"t_end/dt = {sim.t_end / sim.dt:.3g} samples, "
                                               f"more than {MAX_SAMPLES:,}; raise dt [s]"))
    return problems


def initial_state(cfg: Config, plant):
    """Initial plant state x0 and initial force u0 from a validated ``simulate:`` section.

    Parameters
    ----------
    cfg : Config
        A validated config.
    plant : Plant
        The plant built from it.

    Returns
    -------
    tuple of ndarray or None
        x0 (n,) and u0 (m,); (None, None) when the config has no ``simulate:`` section.
    """
    m = plant.n_inputs
    if cfg.simulate is None:
        return None, None
    ini = cfg.simulate.initial
    u0 = np.zeros(m) if ini.u is None else np.array(ini.u, dtype=float)
    if plant.M is not None:
        d = plant.M.shape[0]
        q = np.zeros(d) if ini.q is None else np.array(ini.q, dtype=float)
        qd = np.zeros(d) if ini.qdot is None else np.array(ini.qdot, dtype=float)
        return np.concatenate([q, qd]), u0
    return np.array(ini.x, dtype=float), u0
