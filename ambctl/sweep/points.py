"""A sweep's plan and its points: the resolved configs, their ids, and one point's run.

``plan`` reads the config once, applies ``--set`` and then each point's values (like
``--set``), derives each point's id from its resolved config, validates the first point
(bad input stops the sweep before anything runs) and runs the stages that do not depend
on the swept keys once (``pipeline.prepare``). ``run_point`` is what a worker does for
one point: validate its config, run it through the pipeline on the prepared stages, and
return a plain, picklable, JSON-ready record.
"""

from __future__ import annotations

import copy
import hashlib
import json
import time
import typing
from dataclasses import dataclass, field
from pathlib import Path

from .grid import Grid, Point, build_grid

#: the commands' last stages: ``design`` runs what ``ambctl design`` runs
UNTIL = {"design": "analyse", "simulate": "simulate"}
#: the summary parts of the stages a sweep shares (the same for every point)
_SHARED_PARTS = {"model": "modes", "reduce": "reduction"}


@dataclass(frozen=True)
class Context:
    """What every point of a sweep shares (sent once to each worker).

    Parameters
    ----------
    data : dict
        The config as read, with ``--set`` applied and without ``sweep:``.
    source : str
        The config file, for messages and the summaries.
    base_dir : str
        The folder that matrix files are relative to.
    until : str
        ``design`` or ``simulate``.
    prepared : pipeline.Prepared or None
        The shared stages' results.
    keep_points : bool
        Return each point's output files too.
    last : str
        The last pipeline stage a point runs (``UNTIL[until]`` unless asked otherwise).
    """

    data: dict
    source: str
    base_dir: str
    until: str
    prepared: object = None
    keep_points: bool = False
    last: str = ""


@dataclass(frozen=True)
class Plan:
    """A sweep, ready to run.

    Parameters
    ----------
    context : Context
        What the points share.
    grid : Grid
        The swept keys and values.
    points : tuple of Point
        Every point, in the grid's order.
    ids : tuple of str
        Each point's id (``point_id`` of its resolved config).
    kinds : tuple of str
        Each point's ``controller.type``.
    shared : tuple of str
        The stages run once for the whole sweep.
    config : Config
        The validated config (with its ``sweep:`` section, if any).
    """

    context: Context
    grid: Grid
    points: tuple[Point, ...]
    ids: tuple[str, ...]
    kinds: tuple[str, ...]
    shared: tuple[str, ...]
    config: object = field(repr=False, default=None)


def _file_digests(data, base_dir: Path, out: dict) -> None:
    """The SHA-256 of every matrix file the config refers to ({file: ...})."""
    if isinstance(data, dict):
        name = data.get("file")
        if isinstance(name, str) and set(data) <= {"file", "key"}:
            path = Path(name) if Path(name).is_absolute() else base_dir / name
            try:
                out[name] = hashlib.sha256(path.read_bytes()).hexdigest()
            except OSError:
                out[name] = None
            return
        for v in data.values():
            _file_digests(v, base_dir, out)
    elif isinstance(data, list):
        for v in data:
            _file_digests(v, base_dir, out)


def point_id(resolved: dict, *, until: str, base_dir: str | Path = ".") -> str:
    """A point's id: a hash of its resolved config and of what it runs.

    Parameters
    ----------
    resolved : dict
        The point's config (as read, ``--set`` and its values applied), without
        ``sweep:``; ``output:`` is left out (it changes no result).
    until : str
        ``design`` or ``simulate``.
    base_dir : str or Path
        The folder of the matrix files it names: their contents are part of the id.

    Returns
    -------
    str
        16 hex digits of the SHA-256 of the canonical JSON of the config, the contents
        of its matrix files, ``until`` and the ambctl version.
    """
    from .. import __version__

    digests: dict = {}
    body = {k: v for k, v in resolved.items() if k not in ("output", "sweep")}
    _file_digests(body, Path(base_dir), digests)
    text = json.dumps({"config": body, "files": digests, "until": until,
                       "ambctl": __version__}, sort_keys=True, separators=(",", ":"),
                      default=repr, allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _sweep_overrides(data: dict, point: Point, keep_baseline: bool) -> tuple[str, ...]:
    """The point's overrides, with the Riccati baseline's child process switched off
    (``hinf.baseline: always`` -> ``never``) unless the sweep keeps it."""
    ctrl = data.get("controller") if isinstance(data.get("controller"), dict) else {}
    hinf = ctrl.get("hinf") if isinstance(ctrl.get("hinf"), dict) else {}
    if not keep_baseline and hinf.get("baseline") == "always":
        return point.overrides + ("controller.hinf.baseline=never",)
    return point.overrides


def _resolve(base: dict, overrides: typing.Sequence[str]) -> dict:
    from ..config import apply_overrides

    data = copy.deepcopy(base)
    apply_overrides(data, overrides)
    return data


def _flag_overrides(exc, point: Point, overrides: typing.Sequence[str]):
    """A point's config error, each problem from a swept key marked with its flag and
    value (``[from --grid weights.R=-1]``) instead of ``--set``."""
    from ..config import mark_overrides
    from ..errors import ConfigError, Problem

    flags = dict(zip(point.overrides, point.flags))
    marked = mark_overrides(exc, overrides)
    problems = []
    for p in marked.problems:
        msg = p.message
        for item, flag in flags.items():
            short = item if len(item) <= 80 else item[:77] + "..."
            msg = msg.replace(f"[from --set {short}]", f"[from {flag} {short}]")
        problems.append(Problem(p.path, msg))
    return ConfigError(exc.source, problems)


def load_point(ctx: Context, point: Point):
    """A point's validated config.

    Parameters
    ----------
    ctx : Context
        The sweep's shared context.
    point : Point
        The point.

    Returns
    -------
    Config

    Raises
    ------
    ConfigError
        With every problem, those of the swept keys marked ``[from --grid key=value]``.
    """
    from ..config import validate
    from ..errors import ConfigError

    overrides = point.overrides
    try:
        data = _resolve(ctx.data, overrides)
        cfg = validate(data, source=ctx.source, base_dir=ctx.base_dir)
    except ConfigError as exc:
        raise _flag_overrides(exc, point, overrides) from None
    cfg._overrides = overrides
    return cfg


def run_point(ctx: Context, point: Point, point_id_: str) -> dict:
    """Run one point: validate its config, run it to ``ctx.until`` on the prepared
    stages, and summarise it. Never raises for the point's own problems: a failed
    design or check is ``status: failed``, a config the point's values make invalid
    ``status: invalid``, each with the reasons.

    Parameters
    ----------
    ctx : Context
        The sweep's shared context.
    point : Point
        The point (its overrides: the swept values, and the sweep's own settings).
    point_id_ : str
        Its id.

    Returns
    -------
    dict
        ``id``, ``values`` (swept key -> value), ``status`` (``ok``, ``failed`` or
        ``invalid``), ``failures``, ``error`` (the failures in one line, or None),
        ``wall_s``, ``summary`` (the ``--json`` summary of the same single run, without
        the shared stages' parts), and ``files`` (name -> bytes, with ``keep_points``).
    """
    from ..errors import AmbctlError, ConfigError
    from .. import report
    from ..pipeline import run

    t0 = time.perf_counter()
    record = {"id": point_id_, "values": dict(point.values), "status": "ok",
              "failures": [], "error": None, "wall_s": None, "summary": {}}
    try:
        cfg = load_point(ctx, point)
        result = run(cfg, until=ctx.last or UNTIL[ctx.until], prepared=ctx.prepared)
        summary = report.stage_summaries(result, source=ctx.source)
        shared = ctx.prepared.stages if ctx.prepared is not None else ()
        for name in shared:
            summary.pop(_SHARED_PARTS.get(name, ""), None)
        record["summary"] = summary
        record["failures"] = list(result.failures)
        record["status"] = "ok" if result.passed else "failed"
        if ctx.keep_points:
            record["files"] = report.output_files(result, source=ctx.source,
                                                  plots=cfg.output.plots)
    except ConfigError as exc:
        record["status"] = "invalid"
        record["failures"] = [f"{p.path}: {p.message}" if p.path else p.message
                              for p in exc.problems]
    except AmbctlError as exc:
        record["status"] = "failed"
        record["failures"] = [f"{type(exc).__name__}: {exc}"]
    except Exception as exc:  # noqa: BLE001 - a point's crash is recorded, the sweep goes on
        record["status"] = "failed"
        record["failures"] = [f"internal error: {type(exc).__name__}: {exc}"]
    record["wall_s"] = time.perf_counter() - t0
    if record["failures"]:
        record["error"] = "; ".join(record["failures"])
    return record


def plan(config: str | Path, *, grid: typing.Sequence[str] = (),
         zipped: typing.Sequence[str] = (), overrides: typing.Sequence[str] = (),
         until: str = "design", keep_points: bool = False,
         last_stage: str | None = None) -> Plan:
    """Read a config and a grid into a sweep ready to run.

    Parameters
    ----------
    config : str or Path
        The YAML config.
    grid : sequence of str
        ``key=VALUES`` items (``--grid``); when neither this nor ``zipped`` is given,
        the config's ``sweep.grid`` and ``sweep.zip``.
    zipped : sequence of str
        ``key=VALUES`` items paired element by element (``--zip``).
    overrides : sequence of str
        ``--set`` items, applied before the grid.
    until : str
        ``design`` (what ``ambctl design`` runs) or ``simulate``.
    keep_points : bool
        The points return their output files (``DIR/points/<id>/``).
    last_stage : str, optional
        Run the points to this pipeline stage instead (e.g. ``design``: without the
        sign-off; library only, for benchmarks); it is part of the points' ids.

    Returns
    -------
    Plan

    Raises
    ------
    ConfigError
        Bad input: the config, a ``--set``, the grid, or the first point's config (every
        point has the same keys), with field paths; a missing ``simulate:`` section for
        ``until="simulate"``.
    """
    from ..config import mark_overrides, validate
    from ..config.reading import parse_yaml, read_text
    from ..errors import ConfigError, Problem
    from ..pipeline import prepare, shareable_stages

    if until not in UNTIL:
        raise ConfigError("--until", [Problem("--until", f"expected one of "
                                                        f"{', '.join(UNTIL)}, got {until!r}")])
    source = str(config)
    data = parse_yaml(read_text(config, source=source), source=source)
    if not isinstance(data, dict):
        raise ConfigError(source, [Problem("", "expected a mapping of sections at the top "
                                               "level")])
    from ..config import apply_overrides

    apply_overrides(data, overrides)
    base_dir = str(Path(config).parent)
    try:
        cfg = validate(copy.deepcopy(data), source=source, base_dir=base_dir)
    except ConfigError as exc:
        raise mark_overrides(exc, overrides) from None
    if grid or zipped:
        g = build_grid(grid, zipped, source="--grid")
    elif cfg.sweep is not None:
        g = build_grid(cfg.sweep.grid, cfg.sweep.zip, source=source, prefix="sweep.")
    else:
        g = build_grid((), (), source="--grid")
    missing = [s for s in ("controller",) + (("simulate",) if until == "simulate" else ())
               if getattr(cfg, s) is None]
    if missing:
        raise ConfigError(source, [Problem(s, f"required by 'ambctl sweep --until {until}'"
                                              f", but missing") for s in missing])
    base = {k: v for k, v in data.items() if k != "sweep"}
    keep_baseline = cfg.sweep is not None and cfg.sweep.baseline
    points = tuple(g.points())
    last = last_stage or UNTIL[until]
    ctx = Context(base, source, base_dir, until, None, keep_points, last)
    ids, kinds, all_overrides = [], [], []
    for p in points:
        try:
            resolved = _resolve(base, p.overrides)
        except ConfigError as exc:
            raise ConfigError("--grid" if grid or zipped else source,
                              list(exc.problems)) from None
        ov = _sweep_overrides(resolved, p, keep_baseline)
        if ov != p.overrides:
            resolved = _resolve(base, ov)
        all_overrides.append(ov)
        ids.append(point_id(resolved, until=until if last == UNTIL[until] else last,
                            base_dir=base_dir))
        ctrl = resolved.get("controller")
        kinds.append(str(ctrl.get("type")) if isinstance(ctrl, dict) else "")
    seen: dict[str, int] = {}
    for p, pid in zip(points, ids):
        if pid in seen:
            raise ConfigError("--grid" if grid or zipped else source, [Problem(
                ", ".join(g.keys), f"points {seen[pid]} and {p.index} have the same "
                f"config ({', '.join(p.overrides)}): give each value once")])
        seen[pid] = p.index
    points = tuple(Point(p.index, p.values, ov, p.flags)
                   for p, ov in zip(points, all_overrides))
    first = load_point(ctx, points[0])
    swept = {str(k.split(".")[0].split("[")[0]) for k in g.keys}
    from ..pipeline import stage

    shared = tuple(n for n in shareable_stages(swept) if stage(n).applies(first))
    # the shared stages' report-only figures (modes, reduction error) are in no point's
    # summary; only the kept points' own outputs (modes.json, reduction.json) need them
    prepared = (prepare(first, until=last, stages=shared, figures=keep_points)
                if shared else None)
    ctx = Context(base, source, base_dir, until, prepared, keep_points, last)
    return Plan(ctx, g, points, tuple(ids), tuple(kinds), shared, cfg)
