"""Results -> gains, costs and tables: the JSON summaries, CSV responses, .npz/.mat gains.

Everything here turns a ``RunResult`` into plain data or file contents (bytes);
``outdir.write_run`` puts them on disk, as a set.
"""

from __future__ import annotations

import csv
import io
import json

import numpy as np

from .pipeline import RunResult
from .signals import axis_label, rate_unit, ratio_unit, uniform
from .types import Evaluation, SimResult

J_DEFINITION = ("J = 1/2 ∫ x_a'Q_a x_a + v'S v dt (Houlston et al. eq. 7), x_a = [u; x], "
                "v = du/dt, exact by a Lyapunov equation")


def _matrix(a) -> list:
    return np.asarray(a, dtype=float).tolist()


def _poles(p) -> list[list[float]]:
    return [[float(z.real), float(z.imag)] for z in p]


def evaluation_summary(ev: Evaluation) -> dict:
    """Controller, closed loop, cost and checks of one design, as JSON-ready data.

    The ``controller`` block (and any family-specific blocks: ``hinf``, ``h2``, ``notes``,
    ...) come from the controller type's summary function (``design.registry``).
    """
    from .design.registry import get

    specific = get(ev.controller.kind).summary_function()(ev)
    poles = ev.poles
    full = ev.check("full_model_stable")
    cost = None
    if ev.cost is not None:
        cost = {"J": ev.cost.J, "integral_without_half": 2 * ev.cost.J,
                "definition": J_DEFINITION}
    return {
        "controller": specific.pop("controller"),
        **{k: specific.pop(k) for k in ("hinf", "h2") if k in specific},
        "closed_loop": {"poles": _poles(poles),
                        "stable": ev.check("closed_loop_stable").passed,
                        "max_real_part": float(np.max(poles.real))},
        "cost": cost,
        "checks": [{"name": c.name, "passed": c.passed, "detail": c.detail}
                   for c in ev.checks],
        "full_model": None if full is None else {"stable": full.passed,
                                                  "detail": full.detail},
        **specific,
        **_synthesis_summary(ev, specific.get("generalized_plant")),
    }


def _synthesis_summary(ev: Evaluation, channels: dict | None) -> dict:
    """What a design on a generalised plant was given (``design.scaling.ScaledDesign``):
    ``scaling``, ``weights``, ``design_speed_rpm``, and the matrices of the generalised
    plant the synthesis ran on, added to its ``generalized_plant`` channels (in place)."""
    from .design.scaling import ScaledDesign, generalized_record

    d = ev.design
    if not isinstance(d, ScaledDesign):
        return {}
    if channels is not None:
        scaled = d.scaling is not None and not d.scaling.identity
        channels.update(generalized_record(d.synthesis_plant))
        channels["given_to_synthesis"] = True
        channels["scaled"] = scaled
        channels["note"] = (
            "x' = A x + B1 w + B2 u, z = C1 x + D11 w + D12 u, y = C2 x + D21 w + D22 u: "
            "the plant the synthesis was given" + (
                ", scaled (see scaling): its u and y are u_s = u / Du and y_s = y / Do, "
                "and its controller K_s is stored as K = Du K_s Do^-1" if scaled else
                " (not scaled: the controller stored is its controller)"))
    return {"scaling": None if d.scaling is None else d.scaling.as_dict(),
            "weights": None if d.weights is None else d.weights.as_dict(),
            "design_speed_rpm": d.design_speed_rpm,
            "design_for_delay": None if d.delay is None else d.delay.as_dict()}


def _least_damped_hz(loop) -> float:
    """The apparent frequency |Im ln z| / (2π T) [Hz] of the least damped sampled pole
    (a mode above Nyquist appears at its alias)."""
    z = loop.least_damped
    return float(abs(np.angle(z)) / (2 * np.pi * loop.dt)) if z != 0 else 0.0


def discrete_summary(result: RunResult, kind: str) -> dict | None:
    """The ``discrete`` block of one design in ``design.json``: the algorithm at the
    rate, its notes, the sampled-data loop and the rate against the modes (None without
    ``discretise:``, or when the controller could not be realised: see its checks).

    Parameters
    ----------
    result : RunResult
        A run with ``discretise:``.
    kind : str
        The controller type.

    Returns
    -------
    dict or None
        Rate, method, delay, the algorithm's A, B, C, D, notes, the sampled loop and the
        Nyquist report.
    """
    Kd = result.discrete.get(kind)
    if Kd is None:
        return None
    loop, nyq = result.sampled[kind], result.nyquist
    return {
        "rate_hz": Kd.rate_hz, "dt": Kd.dt, "method": Kd.method,
        "prewarp_hz": Kd.prewarp_hz, "delay_samples": Kd.delay_samples,
        "order": Kd.order, "inputs": list(Kd.inputs), "outputs": list(Kd.outputs),
        "input_units": list(Kd.input_units), "output_units": list(Kd.output_units),
        "A": _matrix(Kd.A), "B": _matrix(Kd.B), "C": _matrix(Kd.C), "D": _matrix(Kd.D),
        "definition": "x[k+1] = A x[k] + B y[k], u[k] = C x[k] + D y[k]; u is applied "
                      "delay_samples samples after the y it was computed from",
        "notes": list(Kd.notes),
        "sampled_loop": {
            "on": result.sampled_on[kind], "stable": loop.stable,
            "max_modulus": loop.max_modulus, "min_damping": loop.min_damping,
            "least_damped_z": [float(loop.least_damped.real),
                               float(loop.least_damped.imag)],
            "least_damped_hz": _least_damped_hz(loop),
            "measurement_sign": loop.measurement_sign,
            "states": int(loop.A.shape[0]),
            "definition": "the plant sampled exactly (ZOH), closed through the discrete "
                          "controller and its delay; damping of s = ln(z)/T, frequency "
                          "|Im ln z|/(2 pi T) (an alias for a mode above Nyquist)"},
        "nyquist": None if nyq is None else {
            "nyquist_hz": nyq.nyquist_hz, "highest_mode_hz": nyq.highest_mode_hz,
            "margin": nyq.margin,
            "modes_above_nyquist_hz": nyq.modes_above_nyquist_hz.tolist(),
            "warning": nyq.warning},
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
           "plant": {"states": list(plant.states), "state_units": list(plant.state_units),
                     "inputs": list(plant.inputs), "input_units": list(plant.input_units),
                     "outputs": list(plant.outputs),
                     "output_units": list(plant.output_units),
                     "open_loop_poles": _poles(np.linalg.eigvals(plant.A))},
           "weights": None if w is None else {
               "Q": _matrix(w.Q), "R": _matrix(w.R),
               "S": None if w.S is None else _matrix(w.S)}}
    if result.config.rotor is not None:
        out["design_speed_rpm"] = result.config.rotor.speed_rpm
    main = result.config.controller.type
    if result.main is not None:
        top_weights = out["weights"]
        out.update(evaluation_summary(result.main))
        if top_weights is not None:             # the state feedback's Q, R, S too
            out["weights"] = {**(out.get("weights") or {}), **top_weights}
    else:
        out["controller"] = {"type": main}
        out["error"] = result.errors.get(main)
    out["compare"] = {k: evaluation_summary(ev) for k, ev in result.designs.items()
                      if k != main}
    out["compare"].update({k: {"controller": {"type": k}, "error": msg}
                           for k, msg in result.errors.items()
                           if k != main and k not in result.designs})
    for k, msg in result.errors.items():        # a simulation error of a designed one
        if k in out["compare"] and k in result.designs:
            out["compare"][k]["error"] = msg
        elif k == main and result.main is not None:
            out["error"] = msg
    if result.config.discretise is not None:
        if result.main is not None:
            out["discrete"] = discrete_summary(result, main)
        for k in result.designs:
            if k != main:
                out["compare"][k]["discrete"] = discrete_summary(result, k)
    if result.gates:
        out["gates"] = [g.as_dict() for g in result.gates]
    if result.analysis:
        if result.main is not None:
            out["analysis"] = analysis_summary(result, main)
        for k in result.designs:
            if k != main:
                out["compare"][k]["analysis"] = analysis_summary(result, k)
    if result.rotor is not None:
        out["full_model"] = {**(out.get("full_model") or {}),
            "checked": result.reduced is None or result.reduced.projection is not None,
            "states": result.full_plant.n_states,
            "note": "each design's check full_model_stable closes the loop on the full "
                    "(unreduced) model" if result.reduced is None or
                    result.reduced.projection is not None else
                    "balanced-truncation states are not measurable on the full model: "
                    "state feedback on them cannot be checked there"}
    out["timings_s"] = {**dict(result.timings), **{f"design.{k}": v for k, v in
                                                   out.get("timings_s", {}).items()}}
    return out


def simulation_summary(sim: SimResult, ev: Evaluation) -> dict:
    """Cost over the horizon against the exact cost, and the peak of each plant input
    and of its rate, with names and units (the controller's outputs: coil currents [A],
    forces [N])."""
    J = ev.cost.J
    K = ev.controller
    return {"J": J, "J_sim": sim.J_sim, "J_tail": sim.J_tail,
            "J_sim_plus_tail": sim.J_sim + sim.J_tail,
            "horizon_fraction": sim.J_sim / J if J else 1.0,
            "integral_without_half": 2 * J, "integral_without_half_sim": 2 * sim.J_sim,
            "t_end": float(sim.t[-1]),
            "horizon_needed_s": sim.horizon_needed,
            "horizon_needed_tolerance": sim.tail_tolerance,
            "inputs": list(K.outputs), "input_units": list(K.output_units),
            "peak_input": np.max(np.abs(sim.u), axis=1).tolist(),
            "input_rate_units": [rate_unit(u) for u in K.output_units],
            "peak_input_rate": np.max(np.abs(sim.v), axis=1).tolist(),
            "checks": [{"name": c.name, "passed": c.passed, "detail": c.detail}
                       for c in sim.checks]}


def costs_summary(result: RunResult) -> dict:
    """The content of ``costs.json``: every controller on the same eq.-(7) cost."""
    main = result.config.controller.type
    rows = {k: simulation_summary(sim, result.designs[k])
            for k, sim in result.simulations.items()}
    ev_main = result.designs.get(main)
    J_main = ev_main.cost.J if ev_main is not None and ev_main.cost is not None else None
    for k, row in rows.items():
        row["J_relative_to_" + main] = row["J"] / J_main if J_main else None
    return {"definition": J_DEFINITION, "status": "ok" if result.passed else "failed",
            "controllers": rows}


def _with_unit(name: str, unit: str) -> str:
    """``name [unit]``, or the bare name without a unit."""
    return f"{name} [{unit}]" if unit else name


def response_csv(sim: SimResult, result: RunResult) -> bytes:
    """Time, states, plant inputs and their rates of one response as CSV; each column
    is headed by its name and, where the plant gives one, its unit (``i_left [A]``)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    plant = result.plant
    units = plant.input_units
    writer.writerow([_with_unit("t", "s")]
                    + [_with_unit(x, u) for x, u in zip(plant.states, plant.state_units)]
                    + [_with_unit(x, u) for x, u in zip(plant.inputs, units)]
                    + [_with_unit(f"d{x}/dt", rate_unit(u))
                       for x, u in zip(plant.inputs, units)])
    from .report_scenarios import csv_numbers

    buf.write(csv_numbers(np.vstack([sim.t[None, :], sim.x, sim.u, sim.v]).T))
    return buf.getvalue().encode()


def _synthesis_arrays(kind: str, ev: Evaluation) -> dict:
    """<type>_P_A ... <type>_P_D22: the generalised plant the synthesis was given, and
    <type>_input_scales, <type>_output_scales (Du, Do; K = Du K_s Do^-1)."""
    from .design.scaling import ScaledDesign

    d = ev.design
    if not isinstance(d, ScaledDesign):
        return {}
    out = {f"{kind}_P_{k}": np.asarray(getattr(d.synthesis_plant, k), dtype=float)
           for k in ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")}
    if d.scaling is not None:
        out[f"{kind}_input_scales"] = np.asarray(d.scaling.input_scales, dtype=float)
        out[f"{kind}_output_scales"] = np.asarray(d.scaling.output_scales, dtype=float)
    return out


def gain_files(result: RunResult) -> dict[str, bytes]:
    """``gains.npz`` and ``gains.mat``: G_<type> of each state-feedback design with the
    names and units of its columns (states_<type>, state_units_<type>) and rows
    (outputs_<type>, output_units_<type>); <type>_A, _B, _C, _D of each output-feedback
    controller with <type>_inputs, _input_units, _outputs, _output_units; with
    ``discretise:``, <type>_Ad, _Bd, _Cd, _Dd and _dt of each discrete controller (the
    algorithm without its delay); for a design on a generalised plant, <type>_P_A,
    _P_B1, ..., _P_D22 (the plant given to the synthesis, scaled) and <type>_input_scales,
    _output_scales. A unit the plant does not give is an empty string."""
    from scipy.io import savemat

    from .design.registry import OUTPUT_FEEDBACK, get

    def strings(values):
        return np.array(list(values), dtype=object)

    arrays = {}
    for kind, ev in result.designs.items():
        K = ev.controller
        if get(K.kind).family == OUTPUT_FEEDBACK:
            for key in "ABCD":
                arrays[f"{kind}_{key}"] = np.asarray(getattr(K, key), dtype=float)
            for key in ("inputs", "input_units", "outputs", "output_units"):
                arrays[f"{kind}_{key}"] = strings(getattr(K, key))
            arrays.update(_synthesis_arrays(kind, ev))
            continue
        arrays[f"G_{kind}"] = np.asarray(ev.design.gain)
        for key in ("states", "state_units", "outputs", "output_units"):
            arrays[f"{key}_{kind}"] = strings(getattr(ev.design, key))
    for kind, Kd in result.discrete.items():
        for key in "ABCD":
            arrays[f"{kind}_{key}d"] = np.asarray(getattr(Kd, key), dtype=float)
        arrays[f"{kind}_dt"] = np.array(Kd.dt)
    npz, mat = io.BytesIO(), io.BytesIO()
    np.savez(npz, **{k: (v.astype(str) if v.dtype == object else v)
                     for k, v in arrays.items()})
    savemat(mat, arrays)
    return {"gains.npz": npz.getvalue(), "gains.mat": mat.getvalue()}


def modes_summary(result: RunResult) -> dict:
    """The content of ``modes.json``: the model, its modes and real roots at each speed."""
    from .model.modes import REAL_ROOT_DAMPING

    rotor = result.rotor
    speeds = []
    for ms in result.modes:
        speeds.append({
            "speed_rpm": _as_configured(ms.speed_rpm),
            "modes": [{"frequency_hz": m.frequency_hz,
                       "natural_frequency_hz": m.natural_frequency_hz,
                       "damping_ratio": m.damping_ratio, "whirl": m.whirl,
                       "whirl_index": m.whirl_index, "track": m.track,
                       "eigenvalue": [m.eigenvalue.real, m.eigenvalue.imag]}
                      for m in ms.modes],
            "real_roots": [{"value_per_s": r.value, "unstable": r.unstable,
                            "eigenvalue": [r.eigenvalue.real, r.eigenvalue.imag]}
                           for r in ms.real_roots],
            "unstable_real_eigenvalues": ms.unstable_real_eigenvalues,
            "unstable_eigenvalues": [[z.real, z.imag] for z in ms.unstable_eigenvalues]})
    return {
        "model": {"n_dofs": rotor.n_dofs, "n_nodes": int(rotor.nodes.size),
                  "nodes_m": rotor.nodes.tolist(), "planar": rotor.planar,
                  "inputs": list(rotor.inputs), "input_units": list(rotor.input_units),
                  "outputs": list(rotor.outputs),
                  "output_units": list(rotor.output_units),
                  "condensed_massless_dofs": len(rotor.condensed),
                  "bearings": {k: {"k_i": v[0], "k_s": v[1]}
                               for k, v in rotor.bearing_coefficients.items()},
                  "mass_kg": _rigid_mass(rotor)},
        "whirl_convention": "forward: the orbit turns with the spin (counter-clockwise seen "
                            "from +z for positive speed)",
        "track_rule": "track numbers a mode across the speeds: followed by its shape (the "
                      "mass-weighted MAC between consecutive speeds, paired by the "
                      "Hungarian assignment, the frequency as tie-breaker), not by its "
                      "place in frequency order",
        "real_root_rule": f"an eigenvalue with |Im| <= 1e-9 max|lambda| or |zeta| >= "
                          f"{REAL_ROOT_DAMPING} is a real (non-oscillating) root, listed in "
                          "real_roots (each member of a pair) and not among the modes; "
                          "unstable_eigenvalues lists every eigenvalue with Re > 1e-9 "
                          "max|lambda|, of either kind",
        "speeds": speeds}


def _as_configured(x: float) -> int | float:
    """A configured number as it was written: 30000, not 30000.0."""
    return int(x) if float(x).is_integer() and abs(x) < 2**53 else float(x)


def _rigid_mass(rotor) -> float:
    """Total mass [kg]: the x-direction mass of a unit rigid translation."""
    r = np.array([1.0 if d.endswith(".x") else 0.0 for d in rotor.dofs])
    return float(r @ (rotor.M @ r))


def reduction_summary(result: RunResult) -> dict:
    """The content of ``reduction.json``: what was kept and the reduction's error."""
    red = result.reduced
    return {"method": red.method, "kept_states": red.kept_states,
            "full_states": red.full.n_states,
            "states": list(red.plant.states),
            "frequencies": [{"reduced_hz": f.reduced_hz, "full_hz": f.full_hz,
                             "error_percent": f.error_percent} for f in red.frequencies],
            "response_error": red.response_error,
            "response_error_definition": "max over f <= f_max of sigma_max(G_full - G_red) / "
                                         "max sigma_max(G_full), inputs to sensors",
            "response_error_up_to_hz": red.response_error_up_to_hz,
            "frequencies_definition": "each retained |lambda|/2pi against a full-model one, "
                                      "one to one, nearest pairs first",
            "not_retained_hz": list(red.not_retained_hz),
            "not_retained_definition": "full-model natural frequencies up to the highest "
                                       "retained one that no retained one is matched to",
            "hankel_singular_values": red.hankel_sv.tolist(),
            "unstable_states_kept": red.n_unstable,
            **({"unstable_definition": f"Re lambda >= -{red.stability_tol:.6g} 1/s "
                                       "(1e-12 max |lambda|)"}
               if red.method == "balanced" else {}),
            "notes": list(red.notes),
            "full_model_check_possible": red.projection is not None}


def validation_summary(result: RunResult, *, source: str | None = None) -> dict:
    """What ``ambctl validate`` built: the model's size and the plant designed for.

    Parameters
    ----------
    result : RunResult
        A run up to the ``check`` stage.
    source : str, optional
        The config file.

    Returns
    -------
    dict
        ``status``, ``config``, ``controllers``, ``model`` (DOFs and states of the full
        model), ``plant`` (states, inputs and outputs of the plant the controllers are
        designed for) and, for a reduced rotor, ``reduction`` (method, full and kept
        states).
    """
    plant, cfg = result.plant, result.config
    full = result.full_plant if result.full_plant is not None else plant
    dofs = (result.rotor.n_dofs if result.rotor is not None
            else full.M.shape[0] if full.M is not None else None)
    out = {"status": "ok", "config": source,
           "controllers": list(cfg.kinds),
           "model": {"kind": "rotor" if result.rotor is not None else "matrices",
                     "n_dofs": dofs, "n_states": full.n_states},
           "plant": {"n_states": plant.n_states, "n_inputs": plant.n_inputs,
                     "n_outputs": len(plant.outputs) if plant.outputs else 0}}
    if result.reduced is not None:
        red = result.reduced
        out["reduction"] = {"method": red.method, "full_states": red.full.n_states,
                            "kept_states": red.kept_states}
    return out


def validation_text(result: RunResult, *, source: str | None = None) -> str:
    """``validation_summary`` as the one line ``ambctl validate`` prints.

    Parameters
    ----------
    result : RunResult
        A run up to the ``check`` stage.
    source : str, optional
        The config file.

    Returns
    -------
    str
        E.g. ``rig.yaml: ok (lqr_rate, lqr); rotor: 160 DOF, 320 states; guyan reduction
        to 20 states; plant 2 inputs, 4 outputs``.
    """
    s = validation_summary(result, source=source)
    model, plant = s["model"], s["plant"]
    size = (f"{model['n_dofs']} DOF, {model['n_states']} states" if model["n_dofs"]
            is not None else f"{model['n_states']} states")
    red = s.get("reduction")
    if red is not None:
        size += f"; {red['method']} reduction to {red['kept_states']} states"
    what = ", ".join(s["controllers"]) or "no controller"
    return (f"{source}: ok ({what}); {model['kind']}: {size}; plant {plant['n_inputs']} "
            f"inputs, {plant['n_outputs']} outputs")


def _json(data) -> bytes:
    return (json.dumps(data, indent=2, allow_nan=True) + "\n").encode()


def stage_summaries(result: RunResult, *, source: str | None = None) -> dict:
    """The ``--json`` summary's part of each stage that ran, by its summary key.

    Parameters
    ----------
    result : RunResult
        The run.
    source : str, optional
        The config file, named in the design part.

    Returns
    -------
    dict
        E.g. ``modes``, ``reduction``, ``design`` (``check`` for a saved design),
        ``costs``, for the stages that have something to say.
    """
    from .pipeline import stage

    out = {}
    for name in result.stages:
        s = stage(name)
        part = s.summary_of(result, source=source)
        if part is not None:
            key = s.summary_key
            if key == "design" and result.saved is not None:
                key = "check"                 # check.json's content (ambctl check)
            out[key] = part
    return out


def model_part(result: RunResult, *, source: str | None = None) -> dict | None:
    """The model stage's summary: the modes (None when none were computed)."""
    return modes_summary(result) if result.modes else None


def reduction_part(result: RunResult, *, source: str | None = None) -> dict | None:
    """The reduce stage's summary (None when the rotor was not reduced)."""
    return reduction_summary(result) if result.reduced is not None else None


def design_part(result: RunResult, *, source: str | None = None) -> dict | None:
    """The design stage's summary: design.json's content (check.json's for a saved
    design, ``ambctl check``; None without designs)."""
    if not result.designs and not result.errors:
        return None
    if result.saved is not None:
        return check_summary(result, source=source)
    return design_summary(result, source=source)


def _saved_controller_summary(result: RunResult, kind: str) -> dict:
    """One saved controller's part of check.json: the controller as read, its loops'
    checks, its discrete controller and sampled loop, its sign-off figures."""
    ev = result.designs[kind]
    K, poles = ev.controller, ev.poles
    full = ev.check("full_model_stable")
    out = {"controller": {"type": kind, "order": K.order, "inputs": list(K.inputs),
                          "input_units": list(K.input_units), "outputs": list(K.outputs),
                          "output_units": list(K.output_units), "A": _matrix(K.A),
                          "B": _matrix(K.B), "C": _matrix(K.C), "D": _matrix(K.D)},
           "closed_loop": {"on": "the config's design plant", "poles": _poles(poles),
                           "stable": ev.check("closed_loop_stable").passed,
                           "max_real_part": float(np.max(poles.real)) if poles.size
                           else None},
           "cost": None if ev.cost is None else {
               "J": ev.cost.J, "integral_without_half": 2 * ev.cost.J,
               "definition": J_DEFINITION},
           "checks": [{"name": c.name, "passed": c.passed, "detail": c.detail}
                      for c in ev.checks],
           "full_model": None if full is None else {"stable": full.passed,
                                                     "detail": full.detail}}
    if result.config.discretise is not None:
        block = discrete_summary(result, kind)
        if block is not None:
            saved = result.saved.controllers[kind].discrete is not None
            block["source"] = ("saved (as the DSP runs it)" if saved else
                               "discretised from the saved continuous controller at the "
                               "config's discretise:")
        out["discrete"] = block
    if result.analysis:
        out["analysis"] = analysis_summary(result, kind)
    return out


def check_summary(result: RunResult, *, source: str | None = None) -> dict:
    """The content of ``check.json``: the sign-off of a saved design on the config's
    model (``ambctl check``).

    Parameters
    ----------
    result : RunResult
        A run with the design source "saved" (``result.saved``).
    source : str, optional
        The config file.

    Returns
    -------
    dict
        ``status``, ``failures``, ``warnings``, ``saved_design`` (folder, files, their
        SHA-256, the config it was made from), the plant, the main controller's
        ``controller``, ``closed_loop``, ``checks``, ``full_model``, ``discrete`` and
        ``analysis`` at the top level (as in design.json), each compared one under
        ``compare.<type>``, and ``gates``.
    """
    from . import __version__

    saved, plant = result.saved, result.plant
    main = result.config.controller.type
    out = {"ambctl_version": __version__, "config": source, "name": result.config.name,
           "status": "ok" if result.passed else "failed", "failures": result.failures,
           "warnings": list(result.warnings),
           "saved_design": {"folder": saved.folder, "design_json": saved.design_file,
                            "gains": saved.gains_file, "sha256": dict(saved.sha256),
                            "config": saved.config, "name": saved.name,
                            "main": saved.main},
           "definition": "the saved controllers, unchanged, closed on this config's model "
                         "(no redesign): their loops, the sampled-data loop with the "
                         "saved discrete algorithm and delay, the sign-off figures and "
                         "the checks: gates",
           "plant": {"states": list(plant.states), "state_units": list(plant.state_units),
                     "inputs": list(plant.inputs), "input_units": list(plant.input_units),
                     "outputs": list(plant.outputs),
                     "output_units": list(plant.output_units),
                     "open_loop_poles": _poles(np.linalg.eigvals(plant.A))}}
    if main in result.designs:
        out.update(_saved_controller_summary(result, main))
    out["compare"] = {k: _saved_controller_summary(result, k) for k in result.designs
                      if k != main}
    if result.gates:
        out["gates"] = [g.as_dict() for g in result.gates]
    if result.rotor is not None:
        out["full_model"] = {**(out.get("full_model") or {}),
                             "states": result.full_plant.n_states}
    out["timings_s"] = dict(result.timings)
    return out


def simulation_part(result: RunResult, *, source: str | None = None) -> dict | None:
    """The simulate stage's summary: ``costs`` (the eq.-(7) simulations) and
    ``scenarios`` (``simulation.json``'s), each when there is one (None without
    either)."""
    from .report_scenarios import simulation_summary

    part = {}
    if result.simulations:
        part["costs"] = costs_summary(result)
    if result.scenario_inputs:
        part["scenarios"] = simulation_summary(result)["scenarios"]
    return part or None


def output_files(result: RunResult, *, source: str | None = None,
                 plots: bool = True, workers: int | None = None) -> dict[str, bytes]:
    """Every output file of a run, by file name: the files of each stage that ran, and
    ``summary.md`` (every design's key figures in one table) when there are designs,
    and ``summary.png`` (the sign-off image, ``report_summary``) when the analyse stage
    ran and the run passed (with plots on).

    A run that failed a check gets its summaries (with ``status: failed`` and the
    reasons) but no gain files and no plots, so nothing usable is mistaken for a success.

    With plots on, the stages' files (the analyse stage's part by part) are made in this
    process and one forked worker where two cores are usable (``ambctl.workers``); the
    files and their order are the same as made in turn.

    Parameters
    ----------
    result : RunResult
        The run.
    source : str, optional
        The config file, named in design.json.
    plots : bool
        Whether to draw the plots.
    workers : int, optional
        1: make the files in turn in this process; default ``workers.default_workers()``.

    Returns
    -------
    dict of str to bytes
    """
    from .pipeline import stage
    from .report_scenarios import summary_markdown
    from .report_summary import summary_files
    from .workers import run_jobs

    jobs, first = [], []
    for name in result.stages:
        if plots and stage(name).files == "ambctl.report:analysis_files":
            for p in result.analysis:           # the sign-off's plots, part by part
                first.append(len(jobs))
                jobs.append(lambda p=p: analysis_files(result, source=source, plots=plots,
                                                       parts=(p,)))
        else:
            if name == "simulate":
                first.append(len(jobs))
            jobs.append(lambda name=name: stage(name).files_of(result, source=source,
                                                                plots=plots))
    if result.designs:
        first.append(len(jobs))
        jobs.append(lambda: {"summary.md": summary_markdown(result).encode(),
                             **summary_files(result, plots=plots)})
    # the jobs with the most figures first: each process takes the next one when free
    order = first + [k for k in range(len(jobs)) if k not in first]
    files = {}
    for part in run_jobs(jobs, workers=workers if plots else 1, order=order):
        files.update(part)
    return files


def model_files(result: RunResult, *, source: str | None = None,
                plots: bool = True) -> dict[str, bytes]:
    """The model stage's files: ``modes.json`` and the model plots (modes, Campbell).

    Parameters
    ----------
    result : RunResult
        The run.
    source : str, optional
        The config file (unused: the model's files do not name it).
    plots : bool
        Whether to draw the plots.

    Returns
    -------
    dict of str to bytes
    """
    if not result.modes:
        return {}
    files = {"modes.json": _json(modes_summary(result))}
    if plots:
        from .plots import model_plots
        files.update(model_plots(result, model_plot_data(result, "modes")))
    return files


def reduction_files(result: RunResult, *, source: str | None = None,
                    plots: bool = True) -> dict[str, bytes]:
    """The reduce stage's files: ``reduction.json`` and the reduction plot, when the
    rotor was reduced (same parameters as ``model_files``)."""
    if result.reduced is None:
        return {}
    files = {"reduction.json": _json(reduction_summary(result))}
    if plots:
        from .plots import model_plots
        files.update(model_plots(result, model_plot_data(result, "reduction")))
    return files


def design_files(result: RunResult, *, source: str | None = None,
                 plots: bool = True) -> dict[str, bytes]:
    """The design (and discretise) stage's files: ``design.json`` always; for a run
    that passed every check also the gains, the main controller's ``controller.h`` and
    test vector (when discretised) and the design plots (same parameters as
    ``model_files``; ``source`` goes into design.json)."""
    if not result.designs and not result.errors:
        return {}
    if result.saved is not None:       # ambctl check: the saved gains stay where they are
        return {"check.json": _json(check_summary(result, source=source))}
    files = {"design.json": _json(design_summary(result, source=source))}
    if not result.passed:
        return files
    files.update(gain_files(result))
    main = result.config.controller.type
    if main in result.discrete:              # the main controller, for a DSP
        from .export import export_files
        files.update(export_files(result.discrete[main]))
    data = design_plot_data(result) if plots else {}
    if data:
        from .plots import design_plots
        files.update(design_plots(data))
    return files


def analysis_summary(result: RunResult, kind: str) -> dict | None:
    """design.json's ``analysis`` block of one controller: each sign-off part's summary
    (None when no part ran).

    Parameters
    ----------
    result : RunResult
        The run.
    kind : str
        The controller type.

    Returns
    -------
    dict or None
    """
    from .signoff import part

    out = {name: part(name).function("summary")(results[kind])
           for name, results in result.analysis.items() if kind in results}
    return out or None


def analysis_files(result: RunResult, *, source: str | None = None,
                   plots: bool = True, parts: tuple[str, ...] | None = None
                   ) -> dict[str, bytes]:
    """The analyse stage's plots (its figures are in design.json), for a run that passed
    (same parameters as ``model_files``; ``parts``: only these sign-off parts' plots,
    default all)."""
    from .signoff import AnalysisInput, part

    if not (plots and result.analysis and result.passed):
        return {}
    full = result.full_plant if result.full_plant is not None else result.plant
    inp = AnalysisInput(config=result.config, rotor=result.rotor, plant=result.plant,
                        full_plant=full, projection=None, designs=result.designs,
                        discrete=result.discrete, sampled=result.sampled)
    files = {}
    for name, results in result.analysis.items():
        p = part(name)
        if p.plot_data and p.plots and (parts is None or name in parts):
            files.update(p.function("plots")(p.function("plot_data")(results, inp)))
    return files


def simulation_files(result: RunResult, *, source: str | None = None,
                     plots: bool = True) -> dict[str, bytes]:
    """The simulate stage's files: ``costs.json`` and ``simulation.json`` (the
    scenarios); for a run that passed, the response CSVs and plots and each scenario
    run's CSV, ``.npz`` and plots (same parameters as ``model_files``)."""
    from .report_scenarios import scenario_files

    files = scenario_files(result, plots=plots)
    if not result.simulations:
        return files
    files["costs.json"] = _json(costs_summary(result))
    if not result.passed:
        return files
    for kind, sim in result.simulations.items():
        files[f"response_{kind}.csv"] = response_csv(sim, result)
    if plots:
        from .plots import response_plots
        files.update(response_plots(response_plot_data(result)))
    return files


#: axis labels of signals without a unit (explicit ``plant:`` matrices, modal and
#: balanced coordinates)
UNKNOWN_LABELS = {"state": "state [state unit]", "input": "input u [input unit]",
                  "rate": "input rate du/dt [input unit/s]",
                  "output": "output y [output unit]"}


def response_plot_data(result: RunResult) -> dict:
    """What the response plots draw, computed here (plots.py only draws).

    Parameters
    ----------
    result : RunResult
        A simulated run.

    Returns
    -------
    dict
        Empty without simulations; else ``responses`` (per controller: ``t`` [s],
        ``x`` the plotted states, ``u`` the plant inputs, ``v`` their rates, ``J`` the
        eq.-(7) cost), ``states``, ``inputs``, ``rates`` (the names of the rows of x, u
        and v) and the axis labels ``state_label``, ``input_label``, ``rate_label``,
        ``time_label`` with their units (``control current [A]``, ``force [N]``). The
        plotted states are the displacements q of a second-order plant, else every state.
    """
    if not result.simulations:
        return {}
    plant = result.plant
    n = plant.M.shape[0] if plant.M is not None else plant.n_states
    units = plant.input_units
    responses = {kind: {"t": sim.t, "x": sim.x[:n], "u": sim.u, "v": sim.v,
                        "J": result.designs[kind].cost.J}
                 for kind, sim in result.simulations.items()}
    return {"responses": responses, "states": tuple(plant.states[:n]),
            "inputs": tuple(plant.inputs),
            "rates": tuple(f"d{u}/dt" for u in plant.inputs),
            "time_label": "time [s]",
            "state_label": axis_label(plant.state_units[:n],
                                      unknown=UNKNOWN_LABELS["state"]),
            "input_label": axis_label(units, unknown=UNKNOWN_LABELS["input"]),
            "rate_label": axis_label([rate_unit(u) for u in units],
                                     unknown=UNKNOWN_LABELS["rate"])}


def mode_shape_plot_data(result: RunResult, *, count: int = 6) -> dict:
    """What the mode-shape plot draws: the lowest oscillating modes at standstill (else
    at the first analysis speed), x and y displacements along the shaft.

    Parameters
    ----------
    result : RunResult
        A rotor run with modes.
    count : int
        Modes drawn, lowest first.

    Returns
    -------
    dict
        Empty without modes; else ``speed_rpm``, ``modes`` (each ``title`` and
        ``lines``: per direction ``x``/``y`` the node positions [m] and the real part
        of the shape, divided by its largest displacement over both planes),
        ``rotor_config`` (for the bearing, sensor and disc marks) and the axis labels.
    """
    rotor = result.rotor
    if not result.modes or rotor is None:
        return {}
    ms = next((m for m in result.modes if m.speed == 0), result.modes[0])
    disp = [i for i, name in enumerate(rotor.dofs) if name.endswith((".x", ".y"))]
    planes = {d: [i for i, name in enumerate(rotor.dofs) if name.endswith(f".{d}")]
              for d in ("x", "y")}
    modes = []
    for m in ms.modes[:count]:
        scale = max(float(np.abs(m.shape[disp]).max()), 1e-300)
        modes.append({"title": f"{m.frequency_hz:.4g} Hz, ζ = {m.damping_ratio:.3g}, "
                               f"{m.whirl}",
                      "lines": {d: (rotor.dof_positions[idx], m.shape[idx].real / scale)
                                for d, idx in planes.items() if idx}})
    return {"speed_rpm": ms.speed_rpm, "modes": modes,
            "rotor_config": getattr(result.config, "rotor", None),
            "shape_label": "displacement / largest displacement [-]",
            "position_label": "position along the shaft [m]"}


def model_plot_data(result: RunResult, what: str = "modes") -> dict:
    """What the model-stage plots draw (the Campbell diagram draws ``result.modes``).

    Parameters
    ----------
    result : RunResult
        A rotor run.
    what : str
        ``modes`` (the model stage's plots) or ``reduction`` (the reduce stage's).

    Returns
    -------
    dict
        For ``modes``: ``campbell`` (True) and ``mode_shapes``
        (``mode_shape_plot_data``); for ``reduction``: ``reduction``
        (``reduction_plot_data``).
    """
    if what == "reduction":
        return {"reduction": reduction_plot_data(result)}
    return {"campbell": True, "mode_shapes": mode_shape_plot_data(result)}


def _gain_label(symbol: str, outputs, inputs, fallback: str) -> str:
    """``symbol [V/A]`` for a gain between signals of one unit each, else the fallback
    unit."""
    unit = ratio_unit(uniform(outputs), uniform(inputs))
    return f"{symbol} [{unit or fallback}]"


def reduction_plot_data(result: RunResult) -> dict:
    """What the reduction plot draws: σ̄ of the input-to-sensor response of the full and
    the reduced model on the response-error grid (``reduce.frequency_grid``).

    Parameters
    ----------
    result : RunResult
        A run with a reduction whose error was measured.

    Returns
    -------
    dict
        Empty without one; else ``f`` [Hz], ``full`` and ``reduced`` (each ``label`` and
        ``sigma``, σ̄(G) at f), ``error_percent`` (None when not measured),
        ``up_to_hz`` and the axis labels ``frequency_label`` and ``sigma_label``
        (``σ_max(G) [V/A]``).
    """
    from .reduce import frequency_grid, max_singular_values

    red = result.reduced
    if red is None or red.response_error is None:
        return {}
    if red.error_grid_hz is not None:          # kept from the reduce stage's error
        f, s_full, s_red = red.error_grid_hz, red.sigma_full, red.sigma_reduced
    else:
        f = frequency_grid(red.plant, red.full, red.response_error_up_to_hz)
        s_full, s_red = max_singular_values(red.full, f), max_singular_values(red.plant, f)
    err = red.response_error
    return {"f": f,
            "full": {"label": f"full ({red.full.n_states} states)", "sigma": s_full},
            "reduced": {"label": f"{red.method} ({red.kept_states} states)",
                        "sigma": s_red},
            "error_percent": None if err is None else 100 * err,
            "up_to_hz": red.response_error_up_to_hz,
            "frequency_label": "frequency [Hz]",
            "sigma_label": _gain_label("σ_max(G)", red.full.output_units,
                                       red.full.input_units, "output / input unit")}


def design_plot_data(result: RunResult) -> dict:
    """What the output-feedback plots draw, computed here (plots.py only draws).

    Parameters
    ----------
    result : RunResult
        A run with designs.

    Returns
    -------
    dict
        Empty without output-feedback designs; else ``bode`` (per design: ``f`` [Hz],
        ``K`` (N, m, p) complex frequency response, its ``magnitude`` and unwrapped
        ``phase_deg`` [deg], ``outputs``, ``inputs``), ``sigma`` (per design on a
        generalised plant: ``f`` [Hz], ``sigma`` σ̄(T_zw), ``bound`` γ), ``impulse`` (per
        design: a ``simulate.ImpulseResponse``, closed on the full model when there is
        one), ``generalized`` (the plant was given as ``plant.generalized``) and the axis
        labels ``bode_label`` (``|K| [A/V]``) and ``impulse_label`` (``sensor signal
        [V]``).
    """
    from .design.registry import GENERALIZED_PLANT, OUTPUT_FEEDBACK, get
    from .loop import lft
    from .simulate import impulse_response

    designs = {k: ev for k, ev in result.designs.items()
               if get(ev.controller.kind).family == OUTPUT_FEEDBACK}
    if not designs:
        return {}
    cfg_plant = result.config.plant
    generalized = cfg_plant is not None and cfg_plant.generalized is not None
    plant = result.full_plant if result.full_plant is not None else result.plant
    f_bode = np.logspace(0, 4, 500)
    w_sigma = 2 * np.pi * np.logspace(-2, 4, 600)
    bode, sigma, impulse = {}, {}, {}
    for kind, ev in designs.items():
        K = ev.controller
        G = np.array([K.C @ np.linalg.solve(2j * np.pi * fk * np.eye(K.order) - K.A, K.B)
                      + K.D for fk in f_bode])
        bode[kind] = {"f": f_bode, "K": G, "magnitude": np.abs(G),
                      "phase_deg": np.degrees(np.unwrap(np.angle(G), axis=0)),
                      "outputs": K.outputs, "inputs": K.inputs}
        impulse[kind] = impulse_response(ev, None if generalized else plant)
        if get(K.kind).designed_on != GENERALIZED_PLANT:
            continue                    # no T_zw (a PID has no generalised plant)
        cl = lft(ev.design.plant, K)
        resp = np.asarray(cl.frequency_response(w_sigma).complex)
        resp = resp.reshape(cl.noutputs, cl.ninputs, -1)
        sigma[kind] = {"f": w_sigma / (2 * np.pi), "bound": ev.design.gamma_bound,
                       "sigma": np.array([np.linalg.norm(resp[:, :, k], 2)
                                          for k in range(resp.shape[2])])}
    first = next(iter(designs.values())).controller
    measured = (next(iter(designs.values())).design.plant.y_units if generalized
                else plant.output_units)
    return {"bode": bode, "sigma": sigma, "impulse": impulse, "generalized": generalized,
            "bode_label": _gain_label("|K|", first.output_units, first.input_units,
                                      "output / input unit"),
            "impulse_label": axis_label(measured, unknown=UNKNOWN_LABELS["output"])}


def version_stamp() -> dict:
    """``ambctl_version`` for the manifest and the summaries."""
    from . import __version__

    return {"ambctl_version": __version__}


def failure_files(cfg, *, source: str | None, failure: str, design: bool,
                  file: str = "design.json") -> dict[str, bytes]:
    """The files of a run that stopped on an unexpected error after validation.

    Parameters
    ----------
    cfg : Config
        The validated config.
    source : str or None
        The config file, for the summary.
    failure : str
        What went wrong.
    design : bool
        Whether the command designs (then ``design.json`` says ``"status": "failed"``).
    file : str
        The summary's file name (``check.json`` for ``ambctl check``).

    Returns
    -------
    dict of str to bytes
        ``design.json`` (or nothing, for the model stage): no gains, no plots.
    """
    if not design or cfg.controller is None:
        return {}
    return {file: _json({**version_stamp(), "config": source, "name": cfg.name,
                                  "status": "failed", "failures": [failure],
                                  "controller": {"type": cfg.controller.type},
                                  "error": failure})}


def _model_line(result: RunResult) -> str:
    """The summary's model line: the lowest modes at the first analysis speed, and every
    unstable root at the design speed (at the first speed if it was not analysed)."""
    rotor = result.rotor
    first = result.modes[0]
    line = (f"model: {rotor.n_dofs} DOF; at {first.speed_rpm:g} rpm the lowest modes are "
            + ", ".join(f"{m.natural_frequency_hz:.4g} Hz ({m.whirl})" for m in first.modes[:6]))
    tol = 1e-9 * max(1.0, abs(rotor.speed))
    ms = next((m for m in result.modes if abs(m.speed - rotor.speed) <= tol), first)
    where = f"at {ms.speed_rpm:g} rpm (design speed) " if ms is not first else ""
    parts = []
    real = ms.unstable_real_eigenvalues
    if real:
        parts.append(f"unstable real roots {', '.join(f'{x:.4g}' for x in real)} 1/s")
    flutter = [z for z in ms.unstable_eigenvalues if z.imag > 0 and not any(
        z == r.eigenvalue for r in ms.real_roots)]
    if flutter:
        parts.append("unstable oscillating modes " + ", ".join(
            f"{z.imag / (2 * np.pi):.4g} Hz (Re λ = {z.real:.4g} 1/s)" for z in flutter))
    if parts:
        line += "; " + where + "; ".join(parts)
    return line


def text_summary(result: RunResult) -> str:
    """A short account for the terminal: modes, reduction and a table of the designs."""
    from .design.registry import get

    lines = []
    if result.saved is not None:
        lines.append(f"check: the saved design in {result.saved.folder}/ "
                     f"({', '.join(result.designs) or 'no controller'}), not redesigned, "
                     f"on this config's model")
        lines += [f"  warning: {w}" for w in result.warnings]
    if result.modes:
        lines.append(_model_line(result))
    if result.reduced is not None:
        red = result.reduced
        worst = max((abs(f.error_percent) for f in red.frequencies), default=0.0)
        err = red.response_error
        skipped = len(red.not_retained_hz)
        lines.append(f"reduce: {red.method}, {red.full.n_states} -> {red.kept_states} states"
                     + ((f" ({red.n_unstable} unstable, kept whole)" if red.n_unstable
                         else " (no unstable part)") if red.method == "balanced" else "")
                     + f"; {len(red.frequencies)} retained roots' |λ|/2π (real roots "
                     f"included) within {worst:.3g} % of full-model ones, one to one"
                     + (f", {skipped} full-model ones skipped" if skipped else "")
                     + "; response error "
                     + (f"{100 * err:.3g} % up to {red.response_error_up_to_hz:g} Hz"
                        if err is not None else "n/a (no sensors or inputs)"))
        lines += [f"  note: {n}" for n in red.notes]
    if not result.designs:
        lines += [f"{k}: {msg}" for k, msg in result.errors.items()]
        return "\n".join(lines)
    # "stable" is the loop on the design (reduced) model, "full" the same controller on
    # the full model (spillover); a row with a failed check says which
    header = (f"{'controller':<10} {'stable':<7} {'full':<5} {'max Re(pole) [1/s]':>19}")
    if any(_state_feedback(ev) for ev in result.designs.values()):
        header += f" {'J (eq. 7)':>13} {'J_sim':>13} {'horizon needed [s]':>19}"
    lines.append(header)
    for kind, ev in result.designs.items():
        stable = ev.check("closed_loop_stable").passed
        full = ev.check("full_model_stable")
        full_text = "-" if full is None else ("yes" if full.passed else "NO")
        head = (f"{kind:<10} {'yes' if stable else 'NO':<7} {full_text:<5} "
                f"{float(np.max(ev.poles.real)):19.4g}")
        failed = [c.name for c in ev.checks if not c.passed]
        sim = result.simulations.get(kind)
        failed += [c.name for c in (sim.checks if sim else ()) if not c.passed]
        tail = f"  FAILED: {', '.join(failed)}" if failed else ""
        costed = _state_feedback(ev) or (ev.cost is not None and "J (eq. 7)" in header)
        if costed:
            J = f"{ev.cost.J:13.6g}" if ev.cost is not None else f"{'-':>13}"
            Js = f"{sim.J_sim:13.6g}" if sim else f"{'-':>13}"
            hz = f"{sim.horizon_needed:19.4g}" if sim else f"{'-':>19}"
            head = f"{head} {J} {Js} {hz}"
        if result.saved is not None:
            head += f"  saved, order {ev.controller.order}"
        elif not _state_feedback(ev):
            text = get(ev.controller.kind).text_function() or _output_feedback_text
            head += "  " + text(ev)
        lines.append(head + tail)
        lines += [f"  {n}" for n in getattr(ev.design, "notes", ()) or ()
                  if isinstance(n, str) and n.startswith("warning: ")]
    lines += [f"{kind:<10} FAILED  {msg}" for kind, msg in result.errors.items()]
    lines += _sampled_lines(result)
    from .report_scenarios import scenario_lines
    from .signoff import headline_lines, part

    for name, results in result.analysis.items():
        fn = part(name).function("lines")
        if fn is not None:
            lines += fn(results)
    lines += scenario_lines(result)
    lines += headline_lines(result)
    for g in result.gates:
        verdict = ("passed" if g.passed else "FAILED") if g.evaluated else (
            "FAILED" if not g.passed else "not evaluated")
        lines.append(f"gate {g.name}: {verdict}: {g.detail}")
    return "\n".join(lines)


def _sampled_lines(result: RunResult) -> list[str]:
    """One line per design with its sampled-data loop, and the Nyquist warning."""
    d = result.config.discretise
    if d is None:
        return []
    lines = []
    for kind, ev in result.designs.items():
        loop = result.sampled.get(kind)
        if loop is None:
            failed = ev.check("discretise")
            lines.append(f"sampled {kind}: not realised: "
                         + (failed.detail if failed else "no controller"))
            continue
        lines.append(f"sampled {kind}: {d.rate_hz:g} Hz {d.method}, {d.delay_samples} "
                     f"sample{'s' if d.delay_samples != 1 else ''} of delay, on the "
                     f"{result.sampled_on[kind]}: "
                     f"{'stable' if loop.stable else 'UNSTABLE'}, "
                     f"largest |z| = {loop.max_modulus:.6f}, least damping "
                     f"{loop.min_damping:.4g} at {_least_damped_hz(loop):.4g} Hz")
    nyq = result.nyquist
    if nyq is not None and nyq.warning:
        f = nyq.modes_above_nyquist_hz
        lines.append(f"  warning: {nyq.warning}" if f.size <= 6 else
                     f"  warning: {f.size} modes above the Nyquist frequency "
                     f"{nyq.nyquist_hz:g} Hz, from {f[0]:.0f} to {f[-1]:.4g} Hz "
                     "(all in design.json); sampled, each appears at its alias")
    lines += [f"  note: {n}" for n in dict.fromkeys(
        n for Kd in result.discrete.values() for n in Kd.notes)]
    return lines


def _state_feedback(ev: Evaluation) -> bool:
    from .design.registry import STATE_FEEDBACK, get

    return get(ev.controller.kind).family == STATE_FEEDBACK


def _output_feedback_text(ev: Evaluation) -> str:
    """γ, H2 and order of an output-feedback design for the terminal table."""
    d, full = ev.design, ev.check("full_model_stable")
    stable = ev.check("closed_loop_stable").passed
    h2 = (f"{d.h2_norm:.5g}" if np.isfinite(d.h2_norm) or not stable
          else "inf (direct feedthrough)")
    how = (getattr(d, "gamma_search", None) or {}).get("method")
    search = ("Riccati" if d.method != "lmi" else "Hamiltonian" if how == "hamiltonian"
              else "LMI")
    optimum = (f"{search} γ search stopped at {d.gamma_optimal:.5g}, above the achieved γ: "
               f"only an upper bound" if d.gamma_optimal_is_bound else
               f"{search + ' optimum' if d.method == 'lmi' else 'optimum'} "
               f"{d.gamma_optimal:.5g}")
    return (f"γ = {d.gamma_achieved:.5g} (bound {d.gamma_bound:.5g}, {optimum}"
            + (f", Riccati {d.gamma_riccati:.5g}"
               if d.gamma_riccati and d.method == "lmi" else "")
            + f"), H2 = {h2}, order {ev.controller.order}"
            + (f"; full model {'stable' if full.passed else 'UNSTABLE'}" if full else "")
            + ("; requirements NOT met (γ > 1: see the notes)"
               if any(n.startswith("requirements not met") for n in d.notes) else ""))
