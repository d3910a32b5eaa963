"""Results -> gains, costs and tables: the JSON summaries, CSV responses, .npz/.mat gains.

Everything here turns a ``RunResult`` into plain data or file contents (bytes); one
function, ``write_files``, puts them on disk, all or nothing.
"""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from .pipeline import RunResult
from .types import Evaluation, SimResult

J_DEFINITION = ("J = 1/2 ∫ x_a'Q_a x_a + v'S v dt (Houlston et al. eq. 7), x_a = [u; x], "
                "v = du/dt, exact by a Lyapunov equation")


def _matrix(a) -> list:
    return np.asarray(a, dtype=float).tolist()


def _poles(p) -> list[list[float]]:
    return [[float(z.real), float(z.imag)] for z in p]


def evaluation_summary(ev: Evaluation) -> dict:
    """Controller, closed loop, cost and checks of one design, as JSON-ready data."""
    ctrl = ev.controller
    poles = ctrl.closed_loop.poles
    cost = None
    if ev.cost is not None:
        cost = {"J": ev.cost.J, "integral_without_half": 2 * ev.cost.J,
                "definition": J_DEFINITION}
    return {
        "controller": {"type": ctrl.kind, "gain": _matrix(ctrl.gain),
                       "states": list(ctrl.states), "outputs": list(ctrl.outputs),
                       "riccati_residual": ctrl.riccati_residual},
        "closed_loop": {"poles": _poles(poles),
                        "stable": next(c.passed for c in ev.checks
                                       if c.name == "closed_loop_stable"),
                        "max_real_part": float(np.max(poles.real))},
        "cost": cost,
        "checks": [{"name": c.name, "passed": c.passed, "detail": c.detail}
                   for c in ev.checks],
    }


def design_summary(result: RunResult, *, source: str | None = None) -> dict:
    """The content of ``design.json``.

    The main controller's ``controller``, ``closed_loop``, ``cost`` and ``checks`` are at
    the top level; each compared controller has the same fields under ``compare.<type>``.
    """
    from . import __version__

    plant, w = result.plant, result.weights
    out = {"ambctl_version": __version__, "config": source, "name": result.config.name,
           "status": "ok" if result.passed else "failed", "failures": result.failures,
           "plant": {"states": list(plant.states), "inputs": list(plant.inputs),
                     "open_loop_poles": _poles(np.linalg.eigvals(plant.A))},
           "weights": {"Q": _matrix(w.Q), "R": _matrix(w.R),
                       "S": None if w.S is None else _matrix(w.S)}}
    out.update(evaluation_summary(result.main))
    out["compare"] = {k: evaluation_summary(ev) for k, ev in result.designs.items()
                      if k != result.config.controller.type}
    out["timings_s"] = dict(result.timings)
    return out


def simulation_summary(sim: SimResult, ev: Evaluation) -> dict:
    """Cost over the horizon against the exact cost, and peak force and force rate."""
    J = ev.cost.J
    return {"J": J, "J_sim": sim.J_sim, "J_tail": sim.J_tail,
            "J_sim_plus_tail": sim.J_sim + sim.J_tail,
            "horizon_fraction": sim.J_sim / J if J else 1.0,
            "integral_without_half": 2 * J, "integral_without_half_sim": 2 * sim.J_sim,
            "t_end": float(sim.t[-1]),
            "horizon_needed_s": sim.horizon_needed,
            "horizon_needed_tolerance": sim.tail_tolerance,
            "peak_force": np.max(np.abs(sim.u), axis=1).tolist(),
            "peak_force_rate": np.max(np.abs(sim.v), axis=1).tolist(),
            "checks": [{"name": c.name, "passed": c.passed, "detail": c.detail}
                       for c in sim.checks]}


def costs_summary(result: RunResult) -> dict:
    """The content of ``costs.json``: every controller on the same eq.-(7) cost."""
    main = result.config.controller.type
    rows = {k: simulation_summary(sim, result.designs[k])
            for k, sim in result.simulations.items()}
    J_main = result.designs[main].cost.J
    for k, row in rows.items():
        row["J_relative_to_" + main] = row["J"] / J_main if J_main else None
    return {"definition": J_DEFINITION, "status": "ok" if result.passed else "failed",
            "controllers": rows}


def response_csv(sim: SimResult, result: RunResult) -> bytes:
    """Time, states, force and force rate of one response as CSV."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    inputs = result.plant.inputs
    writer.writerow(["t"] + list(result.plant.states) + list(inputs)
                    + [f"d{u}/dt" for u in inputs])
    data = np.vstack([sim.t[None, :], sim.x, sim.u, sim.v]).T
    for row in data:
        writer.writerow([f"{x:.10g}" for x in row])
    return buf.getvalue().encode()


def gain_files(result: RunResult) -> dict[str, bytes]:
    """``gains.npz`` and ``gains.mat``: G_<type> and the state names of each design."""
    from scipy.io import savemat

    arrays = {}
    for kind, ev in result.designs.items():
        arrays[f"G_{kind}"] = np.asarray(ev.controller.gain)
        arrays[f"states_{kind}"] = np.array(ev.controller.states, dtype=object)
    npz, mat = io.BytesIO(), io.BytesIO()
    np.savez(npz, **{k: (v.astype(str) if v.dtype == object else v)
                     for k, v in arrays.items()})
    savemat(mat, arrays)
    return {"gains.npz": npz.getvalue(), "gains.mat": mat.getvalue()}


def _json(data) -> bytes:
    return (json.dumps(data, indent=2, allow_nan=True) + "\n").encode()


def output_files(result: RunResult, *, source: str | None = None,
                 plots: bool = True) -> dict[str, bytes]:
    """Every output file of a run, by file name.

    A run that failed a check gets its summaries (with ``status: failed`` and the
    reasons) but no gain files and no plots, so nothing usable is mistaken for a success.
    """
    files = {"design.json": _json(design_summary(result, source=source))}
    if result.simulations:
        files["costs.json"] = _json(costs_summary(result))
    if not result.passed:
        return files
    files.update(gain_files(result))
    for kind, sim in result.simulations.items():
        files[f"response_{kind}.csv"] = response_csv(sim, result)
    if plots and result.simulations:
        from .plots import response_plots
        files.update(response_plots(result))
    return files


def write_files(out_dir: str | Path, files: dict[str, bytes]) -> list[Path]:
    """Write all files into out_dir, or none: they are staged in a temporary folder first.

    Returns
    -------
    list of Path
        The files written.
    """
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    try:
        for name, content in files.items():
            (stage / name).write_bytes(content)
        out_dir.mkdir(exist_ok=True)
        written = []
        for name in files:
            os.replace(stage / name, out_dir / name)
            written.append(out_dir / name)
        return written
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def text_summary(result: RunResult) -> str:
    """A short table of the designs for the terminal."""
    lines = [f"{'controller':<10} {'stable':<7} {'max Re(pole) [1/s]':>19} {'J (eq. 7)':>13}"
             f" {'J_sim':>13} {'horizon needed [s]':>19}"]
    for kind, ev in result.designs.items():
        poles = ev.controller.closed_loop.poles
        stable = next(c.passed for c in ev.checks if c.name == "closed_loop_stable")
        J = f"{ev.cost.J:13.6g}" if ev.cost is not None else f"{'-':>13}"
        sim = result.simulations.get(kind)
        Js = f"{sim.J_sim:13.6g}" if sim else f"{'-':>13}"
        hz = f"{sim.horizon_needed:19.4g}" if sim else f"{'-':>19}"
        lines.append(f"{kind:<10} {'yes' if stable else 'NO':<7} "
                     f"{float(np.max(poles.real)):19.4g} {J} {Js} {hz}")
    return "\n".join(lines)
