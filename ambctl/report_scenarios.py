"""The simulation scenarios' outputs: ``simulation.json``, one CSV and one ``.npz`` per
scenario and controller, the terminal lines and what the scenario plots draw.

Every signal is SI in the files (m, A, N, V, s), with its unit in the CSV header; the
summaries give displacements in µm as well, the figure an AMB engineer reads against the
air gap.
"""

from __future__ import annotations

import csv
import io
import json
import re
import textwrap

import numpy as np


def csv_numbers(data) -> str:
    """The rows of a 2-D array as CSV lines, each number with 10 significant digits
    (``%.10g``: ``nan``, ``inf``, ``-0`` as Python writes them), one ``\\n`` after each
    row: what ``csv.writer`` writes for the rows of ``f"{x:.10g}"`` strings (a number's
    text holds no comma or quote, so nothing is quoted), at about half its cost.

    Parameters
    ----------
    data : (rows, columns) array_like
        The numbers.

    Returns
    -------
    str
        The CSV lines, without a header.
    """
    data = np.asarray(data, dtype=float)
    if data.ndim != 2:
        raise ValueError(f"expected a 2-D array, got shape {data.shape}")
    line = ",".join(["%.10g"] * data.shape[1]) + "\n"
    return "".join(line % tuple(row) for row in data.tolist())


def _safe(name: str) -> str:
    """A scenario or controller name as a file-name part."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def file_stem(scenario: str, kind: str) -> str:
    """``scenario_<name>_<kind>``: the stem of a run's CSV and ``.npz``.

    Parameters
    ----------
    scenario : str
        The scenario's name.
    kind : str
        The controller type.

    Returns
    -------
    str
    """
    return f"scenario_{_safe(scenario)}_{_safe(kind)}"


def simulation_summary(result) -> dict:
    """``simulation.json``: each scenario, what it does, and each controller's figures
    and checks.

    Parameters
    ----------
    result : RunResult
        A run with ``simulate.scenarios``.

    Returns
    -------
    dict
        ``status`` (ok/failed: a contact or another failed check), ``sample_rate_hz``,
        ``scenarios`` (by name: ``type``, ``what``, ``speed_rpm``, ``t_end_s``,
        ``gravity``, ``controllers`` by type: ``passed``, ``checks``, ``figures``,
        ``notes``, ``files``).
    """
    from .model.rotor import RPM

    scenarios = {}
    for sc in result.scenario_inputs:
        runs = result.scenarios.get(sc.name, {})
        controllers = {}
        for kind, sr in runs.items():
            stem = file_stem(sc.name, kind)
            controllers[kind] = {
                "passed": sr.passed,
                "checks": [{"name": c.name, "passed": c.passed, "detail": c.detail}
                           for c in sr.checks],
                "figures": sr.figures, "notes": list(sr.notes),
                "propagation": sr.result.propagation,
                "files": [f"{stem}.csv", f"{stem}.npz"]}
        scenarios[sc.name] = {"type": sc.kind, "what": sc.summary,
                              "speed_rpm": sc.speed / RPM, "t_end_s": sc.t_end,
                              "gravity": sc.gravity, "controllers": controllers}
    failed = [f for f in result.failures if "scenario " in f]
    rate = result.config.discretise.rate_hz if result.config.discretise else None
    return {"status": "failed" if failed else "ok", "failures": failed,
            "sample_rate_hz": rate, "scenarios": scenarios}


#: the CSV's words for each output group
_COLUMN = {"sensor_displacement": "displacement at sensor",
           "bearing_displacement": "displacement at bearing",
           "bearing_force": "force of bearing"}


def scenario_csv(run, phys_names: dict, input_units) -> bytes:
    """One run's signals at the samples as CSV, each column ``name [unit]``.

    Parameters
    ----------
    run : ScenarioRun
        The run.
    phys_names : dict
        For each output group of the run (``sensor_displacement``,
        ``bearing_displacement``, ``bearing_force``): (names, unit).
    input_units : sequence of str
        Unit of each plant input (``A`` for a bearing's current, ``N`` for a force).

    Returns
    -------
    bytes
        Columns: ``t [s]``, the sensor and bearing displacements [m], the applied and
        commanded currents [A] (forces [N] on actuators), the bearing forces [N] and the
        voltage demand [V] of each axis with an amplifier.
    """
    res = run.result
    header, cols = ["t [s]"], [res.t]
    for group, (names, unit) in phys_names.items():
        if group in res.outputs:
            header += [f"{_COLUMN[group]} {n} [{unit}]" for n in names]
            cols += list(res.outputs[group])
    units = list(input_units)
    header += [f"{n} [{u}]" if u else n for n, u in zip(res.inputs, units)]
    cols += list(res.u_applied)
    header += [f"{n} command [{u}]" if u else f"{n} command"
               for n, u in zip(res.inputs, units)]
    cols += list(res.u_command)
    for i, n in enumerate(res.inputs):
        if not np.all(np.isnan(res.voltage[i])):
            header.append(f"{n} voltage [V]")
            cols.append(res.voltage[i])
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(header)
    buf.write(csv_numbers(np.vstack(cols).T))
    return buf.getvalue().encode()


def scenario_npz(run) -> bytes:
    """One run's arrays as ``.npz``: ``t``, ``u_applied``, ``u_command``, ``rate``,
    ``voltage``, ``current_limited``, ``slew_limited``, ``measurements``, ``y``, each
    output group, and the names.

    Parameters
    ----------
    run : ScenarioRun
        The run.

    Returns
    -------
    bytes
    """
    res = run.result
    arrays = {name: getattr(res, name) for name in (
        "t", "u_applied", "u_command", "rate", "voltage", "current_limited",
        "slew_limited", "measurements", "y")}
    arrays.update({f"output_{k.replace(':', '_')}": v for k, v in res.outputs.items()})
    arrays["inputs"] = np.array(res.inputs, dtype=str)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _json(data) -> bytes:
    return (json.dumps(data, indent=2, allow_nan=True) + "\n").encode()


def scenario_files(result, *, plots: bool = True) -> dict[str, bytes]:
    """``simulation.json`` always; for a run that passed also each run's CSV and
    ``.npz`` and the scenario plots.

    Parameters
    ----------
    result : RunResult
        A run with ``simulate.scenarios``.
    plots : bool
        Whether to draw the plots.

    Returns
    -------
    dict of str to bytes
    """
    if not result.scenario_inputs:
        return {}
    files = {"simulation.json": _json(simulation_summary(result))}
    if not result.passed:
        return files
    names = _output_names(result)
    for name, runs in result.scenarios.items():
        for kind, sr in runs.items():
            stem = file_stem(name, kind)
            files[f"{stem}.csv"] = scenario_csv(sr, names, result.full_plant.input_units)
            files[f"{stem}.npz"] = scenario_npz(sr)
    if plots:
        from .plots import scenario_plots
        files.update(scenario_plots(scenario_plot_data(result)))
    return files


def _output_names(result) -> dict:
    from .simulate import physical_outputs

    phys = physical_outputs(result.rotor, result.config.rotor)
    return {"sensor_displacement": (phys.sensor_displacement.names, "m"),
            "bearing_displacement": (phys.bearing_displacement.names, "m"),
            "bearing_force": (phys.bearing_force.names, "N")}


def scenario_plot_data(result) -> dict:
    """What the scenario plots draw (plots.py only draws).

    Parameters
    ----------
    result : RunResult
        A run with ``simulate.scenarios``.

    Returns
    -------
    dict
        By scenario name: ``title``, ``file_name`` (the name as a file-name part),
        ``runs`` (by controller: ``t`` [ms], ``sensors``
        [µm] (rows: ``sensor_names``), ``current`` [A], ``force_rate`` [N/s] (rows:
        ``bearing_names``), ``voltage`` [V] (rows with an amplifier), ``orbit`` (pairs of
        x, y sensor rows [µm] of a 4-DOF rotor, else empty)), ``clearance_um`` (the
        smallest backup clearance, drawn as a limit; None without one),
        ``current_limit_a`` and ``voltage_limit_v`` (the amplifiers', None without).
    """
    names = _output_names(result)
    sensor_names = names["sensor_displacement"][0]
    bearing_names = names["bearing_force"][0]
    planar = result.rotor.planar
    out = {}
    for sc in result.scenario_inputs:
        runs = {}
        for kind, sr in result.scenarios.get(sc.name, {}).items():
            res = sr.result
            sensors = 1e6 * res.outputs["sensor_displacement"]
            force = res.outputs["bearing_force"]
            rate = np.diff(force, axis=1, prepend=force[:, :1]) / res.dt
            amps = [i for i, a in enumerate(res.amplifiers or ()) if a is not None]
            orbit = [] if planar else [(sensors[k], sensors[k + 1], sensor_names[k][:-2])
                                       for k in range(0, sensors.shape[0] - 1, 2)]
            runs[kind] = {"t": 1e3 * res.t, "sensors": sensors, "current": res.u_applied,
                          "inputs": res.inputs, "force_rate": rate,
                          "voltage": res.voltage[amps] if amps else None,
                          "voltage_inputs": [res.inputs[i] for i in amps],
                          "orbit": orbit}
        amps = [a for a in _first_amplifiers(result) if a is not None]
        out[sc.name] = {
            "title": textwrap.fill(f"{sc.name}: {sc.summary}", 95), "runs": runs,
            "file_name": _safe(sc.name),
            "sensor_names": sensor_names, "bearing_names": bearing_names,
            "clearance_um": min((1e6 * b.clearance for b in sc.backup), default=None),
            "current_limit_a": min((a.control_limit for a in amps), default=None),
            "voltage_limit_v": min((a.voltage for a in amps), default=None)}
    return out


def _first_amplifiers(result):
    from .simulate import amplifiers

    return amplifiers(result.rotor, result.config.rotor)


def scenario_lines(result) -> list[str]:
    """The terminal's lines of the scenarios: per scenario and controller the peak
    displacement, current, force rate, limit times and the checks that failed.

    Parameters
    ----------
    result : RunResult
        The run.

    Returns
    -------
    list of str
    """
    lines = []
    for sc in result.scenario_inputs:
        for kind, sr in result.scenarios.get(sc.name, {}).items():
            f = sr.figures
            peak = max(f["peak_sensor_displacement_um"], default=0.0)
            cur = max(f["peak_current_a"], default=0.0)
            rate = max(f["peak_force_rate_n_per_s"], default=0.0)
            lim = max(f["current_limit_s"] + f["slew_limit_s"], default=0.0)
            failed = [c.name for c in sr.checks if not c.passed]
            lift = ""
            if "lifted" in f:       # a lift-off starts resting on the backup bearings
                lift = (f" (from rest on the backup bearings at t = 0; lifted off by "
                        f"{1e3 * f['lift_off_s']:.3g} ms)" if f["lifted"] else
                        " (from rest on the backup bearings at t = 0; never lifted off)")
            lines.append(f"scenario {sc.name} ({kind}): peak {peak:.4g} µm at the sensors"
                         f"{lift}, {cur:.4g} A, force rate {rate:.4g} N/s"
                         + (f", limits active {1e3 * lim:.3g} ms" if lim else "")
                         + (f"  FAILED: {', '.join(failed)}" if failed else ""))
    return lines


def summary_markdown(result) -> str:
    """``summary.md``: one table of the key figures of every design, for a CI log.

    Rows: the closed loop on the design plant and on the full model, the sampled loop,
    each sign-off part's headline figures (``ambctl.signoff.Part.headline``: one row
    per figure, ``<part>: <label>``, the main controller's cells with the verdict of
    the gate the figure answers), each scenario's peaks and verdict, and the gates (main
    controller).

    Parameters
    ----------
    result : RunResult
        The run.

    Returns
    -------
    str
        Markdown.
    """
    from .signoff import PARTS, gate_verdict, headlines

    kinds = list(result.designs)
    main = result.config.controller.type
    head = [f"{k} (main)" if k == main else k for k in kinds]
    rows: list[tuple[str, list[str]]] = []

    def verdict(check):
        return "-" if check is None else ("yes" if check.passed else "**NO**")

    rows.append(("stable (design plant)",
                 [verdict(result.designs[k].check("closed_loop_stable")) for k in kinds]))
    rows.append(("stable (full model)",
                 [verdict(result.designs[k].check("full_model_stable")) for k in kinds]))
    if result.sampled:
        d = result.config.discretise
        label = f"sampled loop ({d.rate_hz:g} Hz, {d.method}, {d.delay_samples} delay)"
        rows.append((label, [
            (f"max abs(z) {result.sampled[k].max_modulus:.6f}, least damping "
             f"{result.sampled[k].min_damping:.3g}" + ("" if result.sampled[k].stable
                                                      else " **UNSTABLE**"))
            if k in result.sampled else "-" for k in kinds]))
    heads = headlines(result)
    for p in PARTS:
        per_kind = {k: {h.label: h for h in heads[k][p.name]} for k in kinds
                    if p.name in heads.get(k, {})}
        labels = list(dict.fromkeys(lab for v in per_kind.values() for lab in v))
        for lab in labels:
            cells = []
            for k in kinds:
                h = per_kind.get(k, {}).get(lab)
                if h is None:
                    cells.append("-")
                    continue
                verdict = gate_verdict(h, result.gates) if k == main else ""
                if "FAILED" in verdict:
                    verdict = f"**{verdict}**"
                cells.append(h.text + (f" ({verdict})" if verdict else ""))
            rows.append((f"{p.name.replace('_', ' ')}: {lab}", cells))
    for sc in result.scenario_inputs:
        runs = result.scenarios.get(sc.name, {})
        cells = []
        for k in kinds:
            run = runs.get(k)
            if run is None:
                cells.append("-")
                continue
            f = run.figures
            cells.append(f"{max(f['peak_sensor_displacement_um'], default=0):.3g} µm, "
                         f"{max(f['peak_current_a'], default=0):.3g} A"
                         + ("" if run.passed else " **FAILED**"))
        rows.append((f"scenario {sc.name}", cells))
    lines = [f"# {result.config.name or 'ambctl run'}: "
             f"{'ok' if result.passed else 'FAILED'}", ""]
    saved = getattr(result, "saved", None)
    if saved is not None:                  # ambctl check: whose controllers these are
        lines += [f"Check of the saved design in `{saved.folder}` (not redesigned) on "
                  "this config's model.", ""]
        lines += [f"- warning: {w}" for w in result.warnings]
        lines += [""] if result.warnings else []
    lines += ["| | " + " | ".join(head) + " |", "|---" * (len(kinds) + 1) + "|"]
    lines += [f"| {label} | " + " | ".join(cells) + " |" for label, cells in rows]
    if result.gates:
        lines += ["", "| gate | verdict | value | limit |", "|---|---|---|---|"]
        for g in result.gates:
            v = ("passed" if g.passed else "**FAILED**") if g.evaluated else (
                "not evaluated" if g.passed else "**FAILED**")
            value = "-" if g.value is None else (f"{g.value:.4g}" if isinstance(
                g.value, float) else str(g.value))
            lines.append(f"| {g.name} | {v} | {value} | {g.limit} {g.unit} |")
    if result.failures:
        lines += ["", "Failures:", ""] + [f"- {f}" for f in result.failures]
    return "\n".join(lines) + "\n"
