"""The figures a sweep reports per point: each one read from the point's summary (the
``--json`` summary of ``ambctl design`` or ``ambctl simulate`` with the same
``--set``), so a column is exactly what a single run reports.

``FIGURES`` lists them (name, unit, what it is, how it is read); ``default_columns``
gives the defaults per controller type; ``--columns`` (``sweep.columns``) chooses.
A figure a point did not compute (``peak_force_rate`` without ``--until simulate``, the
sensitivity of a plant without sensors) is an empty cell.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass


@dataclass(frozen=True)
class Figure:
    """One figure of a point.

    Parameters
    ----------
    name : str
        The column name.
    unit : str
        Its unit (``-`` for a ratio or a flag; ``input`` for the plant's input unit: N
        for a force, A for a coil current, the plant's own for explicit matrices).
    what : str
        What it is.
    read : callable
        ``(summary: dict, record: dict) -> value or None``: from the point's summary (the
        main controller's figures are at the top level of ``summary["design"]``) and its
        record (``wall_s``).
    """

    name: str
    unit: str
    what: str
    read: typing.Callable


def _get(data, *path):
    for key in path:
        if not isinstance(data, dict) or key not in data:
            return None
        data = data[key]
    return data


def _design(*path):
    return lambda summary, record: _get(summary, "design", *path)


def _peak(key: str):
    """The largest over the plant inputs of the eq.-(7) simulation's peaks."""
    def read(summary, record):
        main = _get(summary, "design", "controller", "type")
        values = _get(summary, "simulation", "costs", "controllers", main, key)
        values = [v for v in values or () if v is not None]
        return max(values) if values else None
    return read


def _scenario_peak(key: str, unit: str | None = None):
    """The largest over the simulate.scenarios of the main controller's peaks (the
    bearings' currents only, for ``unit="A"``), as the ``checks:`` gates read them."""
    def read(summary, record):
        main = _get(summary, "design", "controller", "type")
        units = _get(summary, "design", "plant", "input_units") or []
        out = []
        for sc in (_get(summary, "simulation", "scenarios") or {}).values():
            peaks = _get(sc, "controllers", main, "figures", key)
            if peaks is None:
                continue
            if unit is not None and len(units) == len(peaks):
                peaks = [v for v, u in zip(peaks, units) if u == unit]
            out += [v for v in peaks if v is not None]
        return max(out) if out else None
    return read


def _min_damping(summary, record):
    """The sampled loop's least damping ratio, else the continuous loop's."""
    sampled = _get(summary, "design", "discrete", "sampled_loop", "min_damping")
    if sampled is not None:
        return sampled
    poles = _get(summary, "design", "closed_loop", "poles")
    if not poles:
        return None
    ratios = [-re / math.hypot(re, im) for re, im in poles if math.hypot(re, im) > 0]
    return min(ratios) if ratios else None


def _stable(summary, record):
    """The closed loop is stable: on the design plant, on the full model (a rotor) and
    as a sampled-data loop (with ``discretise:``), each where it was checked."""
    flags = [_get(summary, "design", "closed_loop", "stable"),
             _get(summary, "design", "full_model", "stable"),
             _get(summary, "design", "discrete", "sampled_loop", "stable")]
    flags = [f for f in flags if f is not None]
    return all(flags) if flags else None


FIGURES: dict[str, Figure] = {f.name: f for f in (
    Figure("J", "-", "the eq.-(7) cost (Houlston et al.), exact", _design("cost", "J")),
    Figure("peak_force", "input", "peak controller output (force or coil current) over "
           "the eq.-(7) simulation, largest over the inputs", _peak("peak_input")),
    Figure("peak_force_rate", "input/s", "peak rate of the controller output over the "
           "eq.-(7) simulation, largest over the inputs", _peak("peak_input_rate")),
    Figure("gamma", "-", "achieved H∞ norm of the closed loop, recomputed",
           _design("hinf", "gamma")),
    Figure("h2_norm", "-", "H2 norm of the closed loop's H2 channel",
           _design("h2", "norm")),
    Figure("stable", "-", "closed loop stable (design plant, full model, sampled loop, "
           "where checked)", _stable),
    Figure("min_damping", "-", "least damping ratio of the closed loop (the sampled "
           "loop's when discretised)", _min_damping),
    Figure("sensitivity_peak", "-", "peak |S| of the worst axis (ISO 14839-3)",
           _design("analysis", "sensitivity", "peak")),
    Figure("iso_zone", "-", "ISO 14839-3 zone of the sensitivity peak (A best)",
           _design("analysis", "sensitivity", "iso_zone")),
    Figure("least_damping", "-", "least damping ratio over the analysis speed range",
           _design("analysis", "speed_range", "least_damping", "ratio")),
    Figure("unbalance_um", "µm", "peak steady-state unbalance amplitude over speed",
           _design("analysis", "unbalance", "max_amplitude_um")),
    Figure("scenario_peak_current_a", "A", "peak bearing current over simulate.scenarios",
           _scenario_peak("peak_current_a", "A")),
    Figure("scenario_peak_force_rate", "N/s", "peak bearing force rate over "
           "simulate.scenarios", _scenario_peak("peak_force_rate_n_per_s")),
    Figure("wall_s", "s", "wall time of the point (validation, design, analysis, "
           "simulation)", lambda summary, record: record.get("wall_s")),
)}

_COMMON_TAIL = ("stable", "min_damping", "sensitivity_peak", "iso_zone", "least_damping",
                "unbalance_um")
#: the default columns of each controller type (``--columns`` replaces them)
DEFAULTS: dict[str, tuple[str, ...]] = {
    "lqr": ("J", "peak_force", "peak_force_rate") + _COMMON_TAIL,
    "lqr_rate": ("J", "peak_force", "peak_force_rate") + _COMMON_TAIL,
    "hinf": ("gamma", "h2_norm") + _COMMON_TAIL + ("scenario_peak_current_a",
                                                    "scenario_peak_force_rate"),
    "h2hinf": ("gamma", "h2_norm") + _COMMON_TAIL + ("scenario_peak_current_a",
                                                      "scenario_peak_force_rate"),
    "pid": _COMMON_TAIL + ("J", "scenario_peak_current_a", "scenario_peak_force_rate"),
}


def check_columns(columns: typing.Sequence[str]) -> tuple[str, ...]:
    """Check figure names.

    Parameters
    ----------
    columns : sequence of str
        Figure names (``FIGURES``).

    Returns
    -------
    tuple of str
        The names, in order, each once.

    Raises
    ------
    ValueError
        For an unknown name (with a "did you mean" and the list of figures).
    """
    import difflib

    out = []
    for name in columns:
        name = str(name).strip()
        if name not in FIGURES:
            close = difflib.get_close_matches(name, list(FIGURES), n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise ValueError(f"unknown figure {name!r}{hint}; expected one of: "
                             f"{', '.join(FIGURES)}")
        if name not in out:
            out.append(name)
    if not out:
        raise ValueError(f"expected at least one figure of: {', '.join(FIGURES)}")
    return tuple(out)


def default_columns(kinds: typing.Iterable[str]) -> tuple[str, ...]:
    """The default columns for the main controller types of a sweep's points.

    Parameters
    ----------
    kinds : iterable of str
        The ``controller.type`` of the points (a sweep may sweep it).

    Returns
    -------
    tuple of str
        The union of their defaults, in ``FIGURES`` order, ``wall_s`` last.
    """
    wanted = {n for k in kinds for n in DEFAULTS.get(k, _COMMON_TAIL)}
    return tuple(n for n in FIGURES if n in wanted) + ("wall_s",)


def figures_of(summary: dict, record: dict, columns: typing.Sequence[str]) -> dict:
    """The figures of one point.

    Parameters
    ----------
    summary : dict
        The point's summary (``report.stage_summaries`` of its run; empty for a point
        that did not run).
    record : dict
        The point's record (for ``wall_s``).
    columns : sequence of str
        The figures wanted.

    Returns
    -------
    dict
        Figure name -> value (None: not computed).
    """
    return {name: FIGURES[name].read(summary or {}, record) for name in columns}
