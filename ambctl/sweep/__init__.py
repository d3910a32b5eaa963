"""Sweeps: the pipeline over a grid of config values (``ambctl sweep``).

- ``grid.py``     the values of a swept key (lists, ``linspace``, ``logspace``; parsed,
                  never evaluated), the Cartesian ``--grid`` and element-wise ``--zip``,
                  the points in order;
- ``points.py``   the plan (each point's resolved config and id, the first point
                  validated, the stages that do not depend on the swept keys run once),
                  and one point's run (``run_point``: a plain, picklable record);
- ``figures.py``  the figures of a point (the CSV columns), read from its summary;
- ``execute.py``  the points in this process, on a process pool or on Dask;
- ``results.py``  ``sweep.csv``/``sweep.jsonl`` appended per point, resume, the final
                  files in the grid's order and the manifest;
- here: ``run_sweep`` (all of it, the library equivalent of ``ambctl sweep``) and the
  plot data (the Pareto front, each figure against each swept key).

This package imports neither python-control, cvxpy nor matplotlib until a sweep runs
(the config's ``sweep:`` section is checked with ``grid.py`` and ``figures.py``).
"""

from __future__ import annotations

import json
import math
import time
import typing
from dataclasses import dataclass
from pathlib import Path

from .figures import FIGURES, check_columns, default_columns, figures_of
from .grid import Grid, Point, build_grid, parse_values

__all__ = ["FIGURES", "Grid", "Point", "SweepResult", "build_grid", "check_columns",
           "default_columns", "figures_of", "parse_values", "pareto_front", "plot_data",
           "run_sweep"]


@dataclass(frozen=True)
class SweepResult:
    """What a sweep did.

    Parameters
    ----------
    out : Path
        The out dir.
    records : tuple of dict
        Every point's record, in the grid's order.
    ran : int
        The points run by this call (the others were finished before: resumed).
    columns : tuple of str
        The figures in the CSV.
    keys : tuple of str
        The swept keys.
    files : tuple of str
        The files written, the manifest last.
    shared : tuple of str
        The stages run once for the whole sweep.
    notes : tuple of str
        What could not be drawn, and why.
    wall_s : float
        Wall time of the call [s].
    """

    out: Path
    records: tuple
    ran: int
    columns: tuple
    keys: tuple
    files: tuple
    shared: tuple
    notes: tuple
    wall_s: float

    def count(self, status: str) -> int:
        """The number of points with this status (``ok``, ``failed``, ``invalid``).

        Parameters
        ----------
        status : str
            The status.

        Returns
        -------
        int
        """
        return sum(1 for r in self.records if r["status"] == status)

    @property
    def status(self) -> str:
        """``bad_input`` if a point's values made its config invalid, else ``failed``
        if a point failed (a design or a check), else ``ok``."""
        if self.count("invalid"):
            return "bad_input"
        return "failed" if self.count("failed") else "ok"


def pareto_front(x: typing.Sequence[float], y: typing.Sequence[float]) -> list[int]:
    """The points no other point beats in both figures (both minimised).

    Parameters
    ----------
    x, y : sequence of float
        The two figures of each point.

    Returns
    -------
    list of int
        Indices of the non-dominated points, by increasing x.
    """
    order = sorted(range(len(x)), key=lambda i: (x[i], y[i]))
    front, best = [], math.inf
    for i in order:
        if y[i] < best:
            front.append(i)
            best = y[i]
    return front


def _numbers(values) -> list[float] | None:
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            return None
        out.append(float(v))
    return out


def _log(values: typing.Sequence[float], ratio: float) -> bool:
    return bool(values) and min(values) > 0 and max(values) / min(values) > ratio


def plot_data(records: typing.Sequence[dict], keys: typing.Sequence[str],
              columns: typing.Sequence[str], pareto: typing.Sequence[str]) -> dict:
    """The data of the sweep's plots (``plots.sweep_plots`` draws them).

    Parameters
    ----------
    records : sequence of dict
        The points' records.
    keys : sequence of str
        The swept keys.
    columns : sequence of str
        The figures (those with numbers are drawn against each numeric swept key).
    pareto : sequence of str
        The two figures of the Pareto plot (both minimised).

    Returns
    -------
    dict
        ``pareto`` (or None) with the points and the front; ``per_key``: per swept key
        with numbers, its values and each figure's; ``notes``: what was not drawn.
    """
    ok = [r for r in records if r["status"] == "ok"]
    figs = [figures_of(r.get("summary") or {}, r, list(dict.fromkeys([*columns, *pareto])))
            for r in ok]
    notes = []
    px, py = pareto
    pairs = [(f[px], f[py], r["id"]) for f, r in zip(figs, ok)
             if _numbers([f[px], f[py]]) is not None]
    par = None
    if len(pairs) >= 2:
        xs, ys = [p[0] for p in pairs], [p[1] for p in pairs]
        front = pareto_front(xs, ys)
        par = {"x": xs, "y": ys, "front": front, "xlabel": _label(px),
               "ylabel": _label(py), "log_x": _log(xs, 100), "log_y": _log(ys, 100),
               "front_ids": [pairs[i][2] for i in front]}
    else:
        notes.append(f"pareto: fewer than two passed points with both {px} and {py}"
                     + (" (peak_force and peak_force_rate need --until simulate)"
                        if {px, py} & {"peak_force", "peak_force_rate"} else ""))
    per_key = []
    for key in keys:
        xs = _numbers([r["values"].get(key) for r in ok])
        if not xs:
            continue
        panels = []
        for c in columns:
            if c == "wall_s":
                continue
            pts = [(x, f[c]) for x, f in zip(xs, figs) if _numbers([f[c]]) is not None]
            if pts:
                ys = [p[1] for p in pts]
                panels.append({"figure": c, "label": _label(c), "x": [p[0] for p in pts],
                               "y": ys, "log_y": _log(ys, 1e3)})
        if panels:
            # a weight swept over a decade or more is read on a log axis (logspace)
            per_key.append({"key": key, "log_x": _log(xs, 10), "panels": panels})
    return {"pareto": par, "per_key": per_key, "notes": notes}


def _label(name: str) -> str:
    unit = FIGURES[name].unit
    return name if unit == "-" else f"{name} [{unit}]"


def plot_file(key: str) -> str:
    """The file name of the plot of the figures against one swept key.

    Parameters
    ----------
    key : str
        The swept key (``weights.S``).

    Returns
    -------
    str
        ``sweep_weights.S.png`` (characters other than letters, digits, ``._-`` as _).
    """
    import re

    return "sweep_" + re.sub(r"[^A-Za-z0-9._-]", "_", key) + ".png"


def run_sweep(config: str | Path, *, grid: typing.Sequence[str] = (),
              zipped: typing.Sequence[str] = (), overrides: typing.Sequence[str] = (),
              until: str = "design", workers: int | None = None,
              scheduler: str | None = None, out: str | Path | None = None,
              keep_points: bool = False, columns: typing.Sequence[str] | None = None,
              pareto: typing.Sequence[str] | None = None,
              on_record: typing.Callable[[dict, int, int], None] | None = None,
              command: str = "sweep", last_stage: str | None = None) -> SweepResult:
    """Run a sweep into its out dir, resuming the points a previous run finished.

    Parameters
    ----------
    config : str or Path
        The YAML config.
    grid : sequence of str
        ``key=VALUES`` (``--grid``); with ``zipped`` empty too, the config's ``sweep:``.
    zipped : sequence of str
        ``key=VALUES`` paired element by element (``--zip``).
    overrides : sequence of str
        ``--set`` items, applied to the config before the grid.
    until : str
        ``design`` (as ``ambctl design``) or ``simulate``.
    workers : int, optional
        Local worker processes (default: the CPU count; 1 runs in this process).
    scheduler : str, optional
        ``local:N`` or ``tcp://host:port``: run the points on Dask instead.
    out : str or Path, optional
        The out dir (default: ``output.dir`` of the config, else ``out/<config name>``,
        with ``-sweep`` appended).
    keep_points : bool
        Also write each point's outputs under ``points/<id>/``.
    columns : sequence of str, optional
        The figures of the CSV (default: ``sweep.columns``, else per controller type).
    pareto : sequence of str, optional
        The two figures of the Pareto plot (default: ``sweep.pareto``).
    on_record : callable, optional
        ``(record, done, total)``, called as each point finishes (progress).
    command : str
        The command named in the manifest.
    last_stage : str, optional
        Run the points to this pipeline stage instead of ``until``'s (``plan``).

    Returns
    -------
    SweepResult

    Raises
    ------
    ConfigError
        Bad input (the config, a ``--set``, the grid, the first point's config,
        ``--columns``, ``--scheduler``), before anything is run or written.
    OutDirError
        When the out dir cannot be used.
    """
    from .. import __version__
    from ..errors import ConfigError, Problem
    from ..outdir import check_usable
    from .execute import check_scheduler, default_workers, execute
    from .points import plan
    from .results import SweepDir

    t0 = time.perf_counter()
    if scheduler is not None:
        scheduler = check_scheduler(scheduler)
    p = plan(config, grid=grid, zipped=zipped, overrides=overrides, until=until,
             keep_points=keep_points, last_stage=last_stage)
    cfg = p.config
    try:
        cols = (check_columns(columns) if columns else
                cfg.sweep.columns if cfg.sweep is not None and cfg.sweep.columns else
                default_columns(set(p.kinds)))
        par = tuple(check_columns(pareto)) if pareto else (
            cfg.sweep.pareto if cfg.sweep is not None else ("J", "peak_force_rate"))
        if len(par) != 2:
            raise ValueError(f"expected two figures, got {len(par)}")
    except ValueError as exc:
        raise ConfigError("--columns", [Problem("--columns" if columns else "--pareto",
                                                str(exc))]) from None
    target = Path(out) if out is not None else _default_out(Path(config), cfg)
    check_usable(target)
    workers = default_workers() if workers is None else max(1, int(workers))
    keys = p.grid.keys
    with SweepDir(target, keys, cols, p.ids) as d:
        todo = [(pt, pid) for pt, pid in zip(p.points, p.ids)
                if not d.finished(pid, need_files=keep_points)]
        total, done = len(todo), 0

        def handle(record: dict) -> None:
            nonlocal done
            files = record.pop("files", None)
            if files is not None:
                from ..outdir import write_run

                write_run(target / "points" / record["id"], files, manifest={
                    "status": record["status"], "failures": record["failures"],
                    "command": f"{command} (point)", "config": str(config),
                    "values": record["values"], "ambctl_version": __version__})
            d.add(record)
            done += 1
            if on_record is not None:
                on_record(record, done, total)

        execute(p.context, todo, workers=workers, scheduler=scheduler, on_record=handle)
        records = tuple(d.records[pid] for pid in p.ids)
        data = plot_data(records, keys, cols, par)
        extra = {}
        if cfg.output.plots:
            from ..plots import sweep_plots

            extra.update(sweep_plots(data, {k["key"]: plot_file(k["key"])
                                            for k in data["per_key"]}))
        counts = {s: sum(1 for r in records if r["status"] == s)
                  for s in ("ok", "failed", "invalid")}
        status = ("bad_input" if counts["invalid"] else
                  "failed" if counts["failed"] else "ok")
        extra["sweep.json"] = (json.dumps({
            "status": status, "config": str(config), "until": until, "points": len(records),
            **counts, "ran": total, "resumed": len(records) - total,
            "keys": list(keys), "columns": {c: {"unit": FIGURES[c].unit,
                                                "what": FIGURES[c].what} for c in cols},
            "pareto": None if data["pareto"] is None else {
                "x": par[0], "y": par[1], "front_ids": data["pareto"]["front_ids"]},
            "shared_stages": list(p.shared), "notes": data["notes"],
            "ambctl_version": __version__}, indent=2, allow_nan=True) + "\n").encode()
        written = d.finish(extra, {
            "status": "ok" if status == "ok" else "failed", "command": command,
            "config": str(config), "points": len(records), **counts,
            "ambctl_version": __version__},
            point_dirs=[pid for pid in p.ids if keep_points and d.finished(
                pid, need_files=True)])
    return SweepResult(target, records, total, tuple(cols), tuple(keys), tuple(written),
                       tuple(p.shared), tuple(data["notes"]), time.perf_counter() - t0)


def _default_out(config: Path, cfg) -> Path:
    base = Path(cfg.output.dir) if cfg.output.dir else Path("out") / config.stem
    return base.with_name(base.name + "-sweep")
