"""Checks that need several fields: shapes, definiteness, stabilisability, detectability."""

from __future__ import annotations

import math

import numpy as np

from ..errors import Problem
from ..linalg import uncontrollable_modes
from .sections import Config, SimulateSection

#: the largest rotor mesh accepted [DOFs]: the dense full-model stages (reduction error,
#: full-model checks) took 130 s at 1600 DOFs on this project's 2-core machines
MAX_DOFS = 2000

#: the largest simulation the loader accepts, in samples
MAX_SAMPLES = 2_000_000
#: the highest rim speed accepted [m/s]: a thin ring at rim speed v carries the hoop
#: stress rho v^2, at 2 km/s 31 GPa in steel and 6 GPa in carbon fibre (1600 kg/m^3),
#: above the strength of any rotor material (steel rotors stay below a few hundred m/s)
MAX_RIM_SPEED = 2000.0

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


def _uncontrollable_modes(A, B) -> list[complex]:
    """Uncontrollable modes of (A, B) that are not asymptotically stable [rad/s].

    ``ambctl.linalg.uncontrollable_modes``: a staircase per eigenvalue cluster of the
    Schur form, on a diagonally balanced A with B scaled to A's norm, so that states of
    very different units (displacements and velocities of a stiff rotor) do not hide or
    fake a rank loss; defective (Jordan) modes on the axis are found too. For
    detectability of (C, A) pass ``A.T`` and ``C.T``.
    """
    return [complex(z) for z in uncontrollable_modes(A, B).unstable]


def _fmt_modes(modes: list[complex]) -> str:
    return ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in modes[:4])


def check_physics(cfg: Config) -> list[Problem]:
    """Checks that need several fields: shapes, definiteness, stabilisability, detectability.

    For a rotor, the geometry is checked here; the weights and the stabilisability are
    checked by ``check_design`` on the (reduced) model, which the pipeline builds first.

    Parameters
    ----------
    cfg : Config
        A structurally valid config.

    Returns
    -------
    list of Problem
        Empty when the config can be used.
    """
    from ..model import build_plant

    problems: list[Problem] = []
    if cfg.simulate is not None:
        problems += _simulate_presence(cfg)
    if cfg.checks is not None:
        problems += _gate_problems(cfg)
    if cfg.controller is not None:
        problems += _weights_presence(cfg) + pid_problems(cfg) + _delay_problems(cfg)
    if cfg.weights is not None and cfg.controller is None:
        problems.append(Problem("controller", "required with weights, but missing"))
    weights = _weight_problems(cfg) + requirement_problems(cfg)
    if cfg.rotor is not None:
        return problems + check_rotor(cfg) + weights
    if cfg.reduce is not None:
        problems.append(Problem("reduce", "reduction works on a rotor model (rotor:), not on "
                                          "explicit matrices"))
    if cfg.analysis is not None and cfg.analysis.unbalance is not None:
        problems.append(Problem("analysis.unbalance", "the unbalance response runs the "
                                                      "rotor model: it needs rotor: "
                                                      "(geometry), not plant: (matrices)"))
    problems += _check_matrices(cfg.plant)
    if problems:
        return problems + weights
    paths = {p.path for p in weights}
    return weights + [p for p in check_design(cfg, build_plant(cfg.plant))
                      if p.path not in paths]


def _delay_problems(cfg: Config) -> list[Problem]:
    """``discretise.design_for_delay: true`` needs a design it applies to: hinf or
    h2hinf on mixed-sensitivity weights (not ``plant.generalized``)."""
    from ..design.registry import GENERALIZED_PLANT, names

    d = cfg.discretise
    if d is None or d.design_for_delay is not True:
        return []
    generalized = cfg.plant is not None and cfg.plant.generalized is not None
    kinds = [k for k in cfg.kinds if k in names(designed_on=GENERALIZED_PLANT)]
    if kinds and not generalized:
        return []
    why = ("plant.generalized has no plant input to put the delay at" if generalized else
           f"none of the designs ({', '.join(cfg.kinds)}) is designed on mixed-sensitivity "
           f"weights")
    return [Problem("discretise.design_for_delay",
                    f"true applies to hinf and h2hinf on mixed-sensitivity weights; {why} "
                    f"(give false or auto)")]


def _weight_problems(cfg: Config) -> list[Problem]:
    """What the state-feedback weights Q, R, S get wrong without the model: a number, a
    diagonal or a square matrix that is not symmetric, or not definite (R, S) or
    semidefinite (Q). Found with the other problems of the file, before the model (a
    rotor's) is built; their size against the plant is ``check_design``'s."""
    from .fields import STATE_FEEDBACK

    w = cfg.weights
    generalized = cfg.plant is not None and cfg.plant.generalized is not None
    if w is None or generalized or not any(k in STATE_FEEDBACK for k in cfg.kinds):
        return []
    problems = []
    for key in ("Q", "R", "S"):
        spec = getattr(w, key)
        if spec is None or isinstance(spec, str) or hasattr(spec, "scale_at"):
            continue                # 'energy' and scaled diagonals need the model
        W = np.array(spec, dtype=float)
        if W.ndim == 0:
            W = W.reshape(1, 1)
        elif W.ndim == 1:
            W = np.diag(W)
        if W.shape[0] != W.shape[1]:
            continue                # its shape is checked against the plant
        bad = _definiteness_problem(f"weights.{key}", W, strict=key != "Q", unit=None)
        if bad is not None:
            problems.append(bad)
    return problems


#: the keys of weights: that state W1 and W2 as requirements (``design.weights``)
REQUIREMENT_KEYS = ("bandwidth_hz", "sensitivity_peak", "steady_state_error",
                    "max_current_a", "roll_off_hz")


def requirement_problems(cfg: Config) -> list[Problem]:
    """The mixed-sensitivity requirements and ``scaling:`` against each other and the
    machine, without the model.

    W1 (a filter) and the W1 requirements (``bandwidth_hz``, ``sensitivity_peak``,
    ``steady_state_error``) state the same weight, as do W2 and ``max_current_a``,
    ``roll_off_hz``: one form each. The requirements need ``bandwidth_hz`` and a weight on
    KS (``max_current_a`` or W2), M > 1, A < 1, ``roll_off_hz`` above ``bandwidth_hz``;
    ``max_current_a`` states a current, so not for force actuators. ``scaling:`` is for
    hinf and h2hinf on a rotor; its names are the rotor's signals, and a signal the
    machine gives no scale for must be given one (``design.scaling.scaling_problems``).

    Parameters
    ----------
    cfg : Config
        A structurally valid config.

    Returns
    -------
    list of Problem
    """
    from .fields import GENERALIZED

    problems: list[Problem] = []
    w = cfg.weights
    if w is not None:
        given = [k for k in REQUIREMENT_KEYS if getattr(w, k) is not None]
        for weight, keys, on in (("W1", REQUIREMENT_KEYS[:3], "S"),
                                 ("W2", REQUIREMENT_KEYS[3:], "KS")):
            both = [k for k in given if k in keys]
            if getattr(w, weight) is not None and both:
                problems.append(Problem(f"weights.{both[0]}",
                                        f"{weight} and {', '.join(both)} both state the "
                                        f"weight on {on}: give the filter {weight} or the "
                                        f"requirements, not both"))
        me = getattr(w, "model_error", None)
        if me is not None and w.W3 is not None:
            problems.append(Problem("weights.model_error",
                                    "W3 and model_error both state the weight on T: give "
                                    "the filter W3 or the model error, not both"))
        if me is not None and not me.relative < me.high_frequency:
            problems.append(Problem("weights.model_error.relative",
                                    f"expected a relative error [-] below high_frequency = "
                                    f"{me.high_frequency:g} (the error grows above from_hz), "
                                    f"got {me.relative:g}"))
        if given:
            if w.bandwidth_hz is None and w.W1 is None:
                problems.append(Problem("weights.bandwidth_hz",
                                        f"required with {', '.join(given)} (the "
                                        f"weight on S), in Hz; or give W1"))
            if w.max_current_a is None and w.W2 is None:
                problems.append(Problem("weights.max_current_a",
                                        f"required with {', '.join(given)} (the weight on "
                                        f"KS), in A; or give W2"))
            if w.sensitivity_peak is not None and not w.sensitivity_peak > 1:
                problems.append(Problem("weights.sensitivity_peak",
                                        f"expected a number > 1 [-] (the allowed peak of "
                                        f"|S|; 2 is typical), got {w.sensitivity_peak:g}"))
            if w.steady_state_error is not None and not w.steady_state_error < 1:
                problems.append(Problem("weights.steady_state_error",
                                        f"expected a number < 1 [-] (|S(0)|), got "
                                        f"{w.steady_state_error:g}"))
            if (w.roll_off_hz is not None and w.bandwidth_hz is not None
                    and not w.roll_off_hz > w.bandwidth_hz):
                problems.append(Problem("weights.roll_off_hz",
                                        f"expected a frequency above bandwidth_hz = "
                                        f"{w.bandwidth_hz:g} Hz [Hz], got "
                                        f"{w.roll_off_hz:g}"))
            if w.max_current_a is not None and cfg.rotor is not None and cfg.rotor.actuators:
                problems.append(Problem("weights.max_current_a",
                                        "states a coil current, but rotor.actuators are "
                                        "force inputs [N]: give W2 instead"))
    if cfg.scaling is None:
        if (cfg.rotor is not None and w is not None and any(k in GENERALIZED
                                                            for k in cfg.kinds)):
            from ..design.scaling import scaling_mode, scaling_problems

            if scaling_mode(cfg) == "machine":
                problems += [Problem(path, msg) for path, msg in scaling_problems(cfg)]
        return problems
    generalized = cfg.plant is not None and cfg.plant.generalized is not None
    if generalized:
        return problems + [Problem("scaling", "not used with plant.generalized, whose "
                                              "matrices are what the synthesis gets; "
                                              "remove it")]
    if not any(k in GENERALIZED for k in cfg.kinds):
        return problems + [Problem("scaling", "used only by mixed-sensitivity designs "
                                              f"({', '.join(GENERALIZED)}); remove it")]
    if cfg.scaling.mode == "none":
        problems += [Problem(f"scaling.{key}", "not used with mode: none; remove it, or "
                                               "drop mode: none to use these scales")
                     for key in ("inputs", "outputs") if getattr(cfg.scaling, key)]
    if cfg.rotor is None:
        if cfg.scaling.mode != "none":
            problems.append(Problem("scaling", "the machine scaling needs a rotor (rotor:); "
                                               "an explicit plant has no sensors to scale"))
        return problems
    from ..design.scaling import scaling_problems

    return problems + [Problem(path, msg) for path, msg in scaling_problems(cfg)]


def _weights_presence(cfg: Config) -> list[Problem]:
    """Whether ``weights:`` is there when the controller types need it, and unused
    weights on a generalised plant.

    State feedback (lqr, lqr_rate) needs Q and R (and S); H∞ and mixed H2/H∞ on a plant
    or a rotor need the mixed-sensitivity filters W1, W2 (W3); a generalised plant
    (``plant.generalized``) already contains its weights, so it needs none.
    """
    from .fields import GENERALIZED, STATE_FEEDBACK

    generalized = cfg.plant is not None and cfg.plant.generalized is not None
    state_fb = [k for k in cfg.kinds if k in STATE_FEEDBACK]
    output_fb = [k for k in cfg.kinds if k in GENERALIZED]
    if generalized:
        if cfg.weights is None or state_fb:     # state feedback: check_design says why
            return []
        return [Problem(f"weights.{key}", "not used with plant.generalized, whose "
                                          "matrices already contain the weights; remove "
                                          "it (weights: is not needed there)")
                for key in ("Q", "R", "S", "W1", "W2", "W3", *REQUIREMENT_KEYS,
                            "model_error")
                if getattr(cfg.weights, key) is not None]
    if cfg.weights is not None or not (state_fb or output_fb):
        return []
    needs = []
    if state_fb:
        needs.append(f"{', '.join(state_fb)} (state feedback): the state weight Q and the "
                     f"input weight R" + (", and for lqr_rate the force-rate weight S"
                                          if "lqr_rate" in state_fb else ""))
    if output_fb:
        needs.append(f"{', '.join(output_fb)} on a {'rotor' if cfg.rotor else 'plant'}: the "
                     f"mixed-sensitivity weights W1 (on S), W2 (on KS), optionally W3 (on "
                     f"T); or give the whole plant as plant.generalized")
    return [Problem("weights", "required by controller, but missing; " + "; ".join(needs))]


def _kind_path(cfg: Config, kind: str) -> str:
    """``controller.type``, or ``controller.compare[i]`` where ``kind`` is listed."""
    c = cfg.controller
    if c.type == kind:
        return "controller.type"
    return f"controller.compare[{c.compare.index(kind)}]"


def pid_problems(cfg: Config) -> list[Problem]:
    """What a per-bearing-axis design (``pid``) needs from the config, without the model.

    A rotor with bearings or actuators and sensors (an explicit or generalised plant has
    no bearing axes: an error at ``controller.type`` or ``controller.compare[i]``); the
    names under ``controller.pid.bearings`` (bearings and force actuators) and
    ``controller.pid.axes`` (the plant inputs, ``<bearing>_x``, ``<bearing>_y``; planar:
    ``<bearing>``), each with a "did you mean"; roll-offs below the Nyquist frequency
    rate_hz/2 when discretised; and no ``controller.pid`` without a pid design.

    Parameters
    ----------
    cfg : Config
        A structurally valid config with a controller.

    Returns
    -------
    list of Problem
        Empty when the design can be attempted.
    """
    import difflib

    from .fields import BEARING_AXES

    c = cfg.controller
    kinds = [k for k in cfg.kinds if k in BEARING_AXES]
    if not kinds:
        if c.pid is not None:
            return [Problem("controller.pid", f"not used: {' or '.join(BEARING_AXES)} is "
                                              f"neither controller.type nor in "
                                              f"controller.compare")]
        return []
    problems = []
    r = cfg.rotor
    for kind in kinds:
        path = _kind_path(cfg, kind)
        if r is None:
            problems.append(Problem(path, f"{kind} designs one controller per bearing axis "
                                          f"on the rotor's bearings and sensors: it needs "
                                          f"a rotor (rotor.bearings, rotor.sensors); an "
                                          f"explicit plant (plant:) has neither"))
        elif not r.sensors:
            problems.append(Problem(path, f"{kind} needs sensors: give rotor.sensors (one "
                                          f"at each bearing)"))
        elif not (r.bearings or r.actuators):
            problems.append(Problem(path, f"{kind} needs bearings (rotor.bearings) to "
                                          f"control"))
    if r is None or c.pid is None:
        return problems
    from ..signals import actuator_input, bearing_input, device_axes

    devices = [b.name for b in r.bearings] + [a.name for a in r.actuators]
    directions = (None,) if r.planar else ("x", "y")
    axes = ([bearing_input(b.name, d) for b in r.bearings
             for d in device_axes(b.axis_angle_deg, r.planar)]
            + [actuator_input(a.name, d) for a in r.actuators for d in directions])

    def names(section: str, given, known, what: str):
        for name in given:
            if name in known:
                continue
            close = difflib.get_close_matches(name, known, n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            problems.append(Problem(f"controller.pid.{section}.{name}",
                                    f"unknown {what}{hint}; known: "
                                    f"{', '.join(known) or 'none'}"))

    names("bearings", c.pid.bearings, devices, "bearing or actuator")
    names("axes", c.pid.axes, axes, "axis (a plant input)")
    if cfg.discretise is not None:
        nyquist = cfg.discretise.rate_hz / 2
        blocks = [("controller.pid", c.pid)] + \
            [(f"controller.pid.bearings.{k}", v) for k, v in c.pid.bearings.items()] + \
            [(f"controller.pid.axes.{k}", v) for k, v in c.pid.axes.items()]
        for where, g in blocks:
            for key in ("roll_off_hz", "lowpass_hz"):
                f = getattr(g, key)
                if f is not None and not f < nyquist:
                    problems.append(Problem(f"{where}.{key}", (
                        f"expected a frequency below the Nyquist frequency "
                        f"discretise.rate_hz/2 = {nyquist:g} Hz, got {f:g} Hz")))
    return problems


def _check_matrices(plant_cfg) -> list[Problem]:
    problems: list[Problem] = []

    def add(p):
        if p is not None:
            problems.append(p)

    if plant_cfg.generalized is not None:
        return _check_generalized(plant_cfg.generalized)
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
    return problems


def check_design(cfg: Config, plant) -> list[Problem]:
    """Weights against the plant, stabilisability and detectability, the initial state.

    Parameters
    ----------
    cfg : Config
        A structurally valid config.
    plant : Plant
        The plant the controllers are designed for (reduced, for a rotor).

    Returns
    -------
    list of Problem
        Empty when the design can be attempted.
    """
    from ..design.lqr import augment
    from ..design.weights import augmented_weight, resolve_weights

    problems: list[Problem] = []

    def add(p):
        if p is not None:
            problems.append(p)

    if cfg.simulate is not None:
        problems += _check_simulate(cfg.simulate, plant)
    if cfg.controller is None:
        return problems
    from .fields import GENERALIZED, STATE_FEEDBACK

    state_fb = [k for k in cfg.kinds if k in STATE_FEEDBACK]
    output_fb = [k for k in cfg.kinds if k in GENERALIZED]
    generalized = cfg.plant is not None and cfg.plant.generalized is not None
    if output_fb and not generalized:
        if plant.Cy is None or not plant.outputs:
            problems.append(Problem("rotor.sensors" if cfg.rotor else "plant",
                                    f"{output_fb[0]} needs sensors: give rotor.sensors, or "
                                    f"the plant as plant.generalized"))
        if cfg.weights is not None and not any(getattr(cfg.weights, k) is not None
                                               for k in ("W1", "W2", "W3",
                                                         *REQUIREMENT_KEYS)):
            problems.append(Problem("weights.W1", f"{output_fb[0]} on a plant needs the "
                                                  f"mixed-sensitivity weights W1, W2 (W3), "
                                                  f"or weights.bandwidth_hz and "
                                                  f"max_current_a"))
    if not state_fb:
        return problems
    if generalized:
        return problems + [Problem("controller.type", f"{state_fb[0]} is state feedback: it "
                                                      f"needs plant.second_order, "
                                                      f"state_space or a rotor")]
    for key in ("Q", "R"):
        if getattr(cfg.weights, key) is None:
            problems.append(Problem(f"weights.{key}", f"required by {state_fb[0]}, but "
                                                      f"missing"))
    if problems:
        return problems
    m = plant.n_inputs
    if m == 0:
        return problems + [Problem("rotor.bearings" if cfg.rotor else "plant",
                                   "the plant has no inputs to control")]
    n = plant.n_states
    if cfg.weights.Q == "energy" and plant.M is None:
        add(Problem("weights.Q", "'energy' needs a second-order plant (M and K); give Q as "
                                 "a number, a list or a matrix"))
    if "lqr_rate" in cfg.kinds and cfg.weights.S is None:
        add(Problem("weights.S", "required by lqr_rate (the force-rate weight "
                                 "[1/(input unit/s)^2]), but missing"))
    if problems:
        return problems
    try:
        weights = resolve_weights(cfg.weights, plant)
    except ValueError as exc:
        return problems + [Problem("weights.Q", str(exc))]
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

    for kind in state_fb:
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
    return problems


def _check_simulate(sim: SimulateSection, plant) -> list[Problem]:
    problems = []
    ini = sim.initial
    if ini is None:             # scenarios only: checked by check_rotor, check_scenarios
        return problems
    if ini.velocity is not None:
        if plant.state_positions is None:
            problems.append(Problem("simulate.initial.velocity", "a uniform velocity needs "
                                                                 "a rotor model"))
        given = [k for k in ("q", "qdot", "x") if getattr(ini, k) is not None]
        if given:
            problems.append(Problem(f"simulate.initial.{given[0]}", "give either velocity "
                                                                    "or the state, not both"))
    elif plant.M is not None:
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


def _positions_problem(path: str, at: float, nodes: np.ndarray) -> Problem | None:
    from ..model.rotor import NODE_TOLERANCE

    length = float(nodes[-1])
    if at > length + NODE_TOLERANCE:
        return Problem(path, f"expected a position on the shaft, 0 to {length:g} m, got "
                             f"{at:g} m")
    i = int(np.argmin(np.abs(nodes - at)))
    if abs(nodes[i] - at) <= NODE_TOLERANCE:
        return None
    lo = nodes[nodes < at].max() if np.any(nodes < at) else nodes[0]
    hi = nodes[nodes > at].min() if np.any(nodes > at) else nodes[-1]
    return Problem(path, f"expected a position on an element node, got {at:g} m; the "
                         f"nearest nodes are at {lo:.6g} m and {hi:.6g} m (change the "
                         f"position or the shaft's elements)")


def _axis_angle_problems(rotor) -> list[Problem]:
    """A rotated bearing or sensor (``axis_angle_deg`` ≠ 0) needs two axes (not planar)."""
    problems = []
    for group in ("bearings", "sensors"):
        for i, item in enumerate(getattr(rotor, group)):
            if item.axis_angle_deg != 0 and rotor.planar:
                problems.append(Problem(f"rotor.{group}[{i}].axis_angle_deg", (
                    f"expected 0 [deg] on a planar rotor (one plane, one axis), got "
                    f"{item.axis_angle_deg:g}: a rotated axis needs the 4-DOF rotor "
                    f"(planar: false)")))
    return problems


def check_rotor(cfg: Config) -> list[Problem]:
    """Geometry of a ``rotor:`` section: materials, positions on nodes, supports, names.

    Parameters
    ----------
    cfg : Config
        A structurally valid config with a rotor.

    Returns
    -------
    list of Problem
        Empty when the rotor can be built.
    """
    import difflib

    from ..model.rotor import materials, mesh

    rotor = cfg.rotor
    problems: list[Problem] = []
    known = materials(rotor)

    def material(path, name):
        if name is not None and name not in known:
            close = difflib.get_close_matches(name, list(known), n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            problems.append(Problem(path, f"unknown material {name!r}{hint}; known: "
                                          f"{', '.join(known)}"))

    for i, sec in enumerate(rotor.shaft):
        material(f"rotor.shaft[{i}].material", sec.material)
    n_elements = sum(sec.elements for sec in rotor.shaft)
    dofs = (n_elements + 1) * (2 if rotor.planar else 4)
    if dofs > MAX_DOFS:
        problems.append(Problem("rotor.shaft", (
            f"expected a mesh of at most {MAX_DOFS:,} DOFs, got {n_elements:,} elements "
            f"({dofs:,} DOFs): the reduction's error and the full-model checks work on "
            f"dense matrices of the full model, whose cost grows as n³ (measured: 5 s at "
            f"480 DOFs, 32 s at 800, 130 s at 1600); give fewer elements")))
    for i, disc in enumerate(rotor.discs):
        material(f"rotor.discs[{i}].material", disc.material)
    problems += _speed_problems(cfg)
    nodes = mesh(rotor)
    node_of = {}
    for group in ("discs", "masses", "supports", "bearings", "actuators", "sensors"):
        for i, item in enumerate(getattr(rotor, group)):
            p = _positions_problem(f"rotor.{group}[{i}].at", item.at, nodes)
            if p:
                problems.append(p)
            else:
                node_of[(group, i)] = int(np.argmin(np.abs(nodes - item.at)))
    seen: dict[int, int] = {}
    for i, _ in enumerate(rotor.supports):
        n = node_of.get(("supports", i))
        if n is None:
            continue
        if n in seen:
            problems.append(Problem(f"rotor.supports[{i}].at", f"two supports at one node "
                                    f"({nodes[n]:g} m, also rotor.supports[{seen[n]}])"))
        seen[n] = i
    rigid = {node_of[("supports", i)] for i, s in enumerate(rotor.supports)
             if s.type != "spring" and ("supports", i) in node_of}
    for group in ("bearings", "actuators", "sensors"):
        for i, _ in enumerate(getattr(rotor, group)):
            n = node_of.get((group, i))
            if n is not None and n in rigid:
                problems.append(Problem(f"rotor.{group}[{i}].at", f"at a rigid support "
                                        f"({nodes[n]:g} m), whose displacements are held"))
    names: dict[str, str] = {}
    for group in ("bearings", "actuators"):
        for i, item in enumerate(getattr(rotor, group)):
            if item.name in names:
                problems.append(Problem(f"rotor.{group}[{i}].name", f"name {item.name!r} "
                                        f"is used twice (also {names[item.name]})"))
            names[item.name] = f"rotor.{group}[{i}]"
    problems += _axis_angle_problems(rotor)
    sensor_names: dict[str, int] = {}
    for i, sen in enumerate(rotor.sensors):
        if sen.name in sensor_names:
            problems.append(Problem(f"rotor.sensors[{i}].name", f"name {sen.name!r} is used "
                                    f"twice (also rotor.sensors[{sensor_names[sen.name]}])"))
        sensor_names[sen.name] = i
    problems += _bearing_limit_problems(rotor)
    problems += _scenario_problems(cfg, nodes, rigid)
    problems += _unbalance_analysis_problems(cfg, nodes, rigid)
    if cfg.reduce is not None:
        for i, master in enumerate(cfg.reduce.masters):
            p = _positions_problem(f"reduce.masters[{i}].at", master.at, nodes)
            if p:
                problems.append(p)
            elif rotor.planar and set(master.dofs) - {"x", "tx"}:
                if "dofs" in master.model_fields_set:
                    problems.append(Problem(f"reduce.masters[{i}].dofs",
                                            "a planar rotor has only x and tx"))
    return problems


def _speed_problems(cfg: Config) -> list[Problem]:
    """Speeds against ``MAX_RIM_SPEED`` at the rotor's largest diameter."""
    rotor = cfg.rotor
    diameter = max([sec.diameter for sec in rotor.shaft]
                   + [d.diameter for d in rotor.discs if d.diameter is not None])
    limit = MAX_RIM_SPEED * 60.0 / (np.pi * diameter)          # [rpm]
    speeds = [("rotor.speed_rpm", rotor.speed_rpm)]
    if cfg.analysis is not None:
        speeds += [(f"analysis.speeds_rpm[{i}]", n)
                   for i, n in enumerate(cfg.analysis.speeds_rpm)]
        if cfg.analysis.speed_range is not None:
            speeds.append(("analysis.speed_range.max_rpm",
                           cfg.analysis.speed_range.max_rpm))
        if cfg.analysis.unbalance is not None and cfg.analysis.unbalance.max_rpm:
            speeds.append(("analysis.unbalance.max_rpm", cfg.analysis.unbalance.max_rpm))
    if cfg.simulate is not None:
        speeds += [(f"simulate.scenarios[{i}].speed_rpm", sc.speed_rpm)
                   for i, sc in enumerate(cfg.simulate.scenarios) if sc.speed_rpm is not None]
    return [Problem(path, f"expected at most {limit:,.0f} rpm, got {n:.4g} rpm: a rim speed "
                          f"of {np.pi * diameter * n / 60.0:.3g} m/s at the largest "
                          f"diameter ({diameter * 1e3:g} mm), above the {MAX_RIM_SPEED:g} "
                          f"m/s at which any rotor bursts (hoop stress rho v^2)")
            for path, n in speeds if n > limit]


def _gate_problems(cfg: Config) -> list[Problem]:
    """Each gate under ``checks:`` against the sections that compute its figure."""
    c = cfg.checks
    problems = []
    if cfg.controller is None:
        problems.append(Problem("checks", "gates judge the main controller: they need "
                                          "controller:, but it is missing"))
    if c.sampled_stable is not None and cfg.discretise is None:
        problems.append(Problem("checks.sampled_stable", "needs discretise: (the sampled-"
                                                         "data loop), but it is missing"))
    if c.max_unbalance_amplitude_um is not None and (
            cfg.analysis is None or cfg.analysis.unbalance is None):
        problems.append(Problem("checks.max_unbalance_amplitude_um",
                                "needs analysis.unbalance (the unbalance response), but "
                                "it is missing"))
    for name in ("iso_zone", "speed_range_stable"):
        if getattr(c, name) is not None and cfg.rotor is None:
            problems.append(Problem(f"checks.{name}", "a sign-off figure of a rotor: needs "
                                                      "rotor:, not plant: matrices"))
    scenarios = cfg.simulate.scenarios if cfg.simulate is not None else ()
    for name in ("max_current_a", "max_force_rate"):
        if getattr(c, name) is not None and not scenarios:
            problems.append(Problem(f"checks.{name}", "a peak over the simulation "
                                                      "scenarios: needs simulate.scenarios, "
                                                      "but there are none"))
    return problems


def _simulate_presence(cfg: Config) -> list[Problem]:
    """``simulate:`` holds the eq.-(7) simulation (initial, t_end, dt: all three), or
    scenarios, or both; scenarios need a rotor."""
    sim = cfg.simulate
    keys = ("initial", "t_end", "dt")
    given = [k for k in keys if getattr(sim, k) is not None]
    problems = []
    if given:
        problems += [Problem(f"simulate.{k}", f"required with simulate.{given[0]} (the "
                                              f"eq.-(7) cost simulation takes initial, "
                                              f"t_end [s] and dt [s]), but missing")
                     for k in keys if k not in given]
    elif not sim.scenarios:
        problems.append(Problem("simulate", "expected initial, t_end [s] and dt [s] (the "
                                            "eq.-(7) cost simulation), or scenarios, or "
                                            "both; got none of them"))
    if sim.scenarios and cfg.rotor is None:
        problems.append(Problem("simulate.scenarios", "scenarios run the full rotor model: "
                                                      "they need rotor: (geometry), not "
                                                      "plant: (matrices)"))
    return problems


def _diameter_at(rotor, x: float) -> float:
    """The largest outer diameter [m] of the shaft sections that reach position x [m]
    (both at a step), 0 off the shaft."""
    start, d = 0.0, 0.0
    for sec in rotor.shaft:
        end = start + sec.length
        if start - 1e-12 <= x <= end + 1e-12:
            d = max(d, sec.diameter)
        start = end
    return d


def _bearing_limit_problems(rotor) -> list[Problem]:
    """Each bearing's air gap against the shaft's radius there (a gap in mm taken for
    metres), its backup clearance against its air gap, and its amplifier: the bias
    current, i_max above it, and a bus voltage that can drive i_max through R."""
    problems = []
    for j, brg in enumerate(rotor.bearings):
        path = f"rotor.bearings[{j}]"
        radius = 0.5 * _diameter_at(rotor, brg.at)
        if brg.bias is not None and radius > 0 and not brg.bias.gap < radius:
            problems.append(Problem(f"{path}.bias.gap", (
                f"expected an air gap [m] smaller than the shaft's radius there "
                f"({radius * 1e3:g} mm at {brg.at:g} m), got {brg.bias.gap:g} m = "
                f"{brg.bias.gap * 1e3:g} mm: lengths are in metres (a 0.4 mm gap is "
                f"0.0004)")))
        c = brg.backup_clearance
        if c is not None and brg.bias is not None and not c < brg.bias.gap:
            problems.append(Problem(f"{path}.backup_clearance", (
                f"expected less than the air gap bias.gap = {brg.bias.gap * 1e3:g} mm, got "
                f"{c * 1e3:g} mm: the rotor would touch the magnets before the backup "
                f"bearing")))
        for key in ("backup_stiffness", "backup_damping"):
            if c is None and getattr(brg, key) is not None:
                problems.append(Problem(f"{path}.{key}", (
                    "given without backup_clearance [m]: the backup bearing's contact "
                    "acts beyond its clearance")))
        if c is not None and brg.backup_stiffness is not None:
            from ..model.rotor import bearing_coefficients

            k_s = bearing_coefficients(brg)[1]
            if not brg.backup_stiffness > abs(k_s):
                problems.append(Problem(f"{path}.backup_stiffness", (
                    f"expected more than the bearing's negative stiffness |k_s| = "
                    f"{abs(k_s):.4g} N/m, got {brg.backup_stiffness:g} N/m: the magnets "
                    f"would pull the rotor through the backup bearing")))
        amp = brg.amplifier
        if amp is None:
            continue
        bias = amp.bias if amp.bias is not None else (
            brg.bias.current if brg.bias is not None else None)
        if bias is None:
            problems.append(Problem(f"{path}.amplifier.bias", (
                "required, but missing: the bearing is given by k_i and k_s, with no bias: "
                "to take the bias current i0 [A] from")))
        elif amp.bias is not None and brg.bias is not None and not math.isclose(
                amp.bias, brg.bias.current, rel_tol=1e-9):
            problems.append(Problem(f"{path}.amplifier.bias", (
                f"expected the bearing's bias current bias.current = {brg.bias.current:g} A "
                f"(where its k_i and k_s are linearised), got {amp.bias:g} A; omit it to "
                f"use bias.current")))
        if bias is not None and not amp.i_max > bias:
            problems.append(Problem(f"{path}.amplifier.i_max", (
                f"expected more than the bias current i0 = {bias:g} A, got {amp.i_max:g} A: "
                f"the coils could not carry i0 ± ic")))
        reach = amp.resistance * amp.i_max
        if not amp.voltage > reach:
            problems.append(Problem(f"{path}.amplifier.voltage", (
                f"expected more than R i_max = {amp.resistance:g} Ω × {amp.i_max:g} A = "
                f"{reach:g} V, got {amp.voltage:g} V: the current limit i_max is "
                f"unreachable (the coil current cannot rise above V/R = "
                f"{amp.voltage / amp.resistance:g} A)")))
    return problems


def _scenario_problems(cfg: Config, nodes: np.ndarray, rigid: set) -> list[Problem]:
    """The scenarios against the rotor: names, positions on nodes (not at rigid
    supports), directions, discs, sensors, backup bearings, and the sample count."""
    sim = cfg.simulate
    if sim is None or not sim.scenarios:
        return []
    base = "simulate.scenarios"
    problems = []
    if cfg.discretise is None:
        problems.append(Problem(base, "scenarios are sampled-data runs of the discrete "
                                      "controllers: they need discretise: (rate_hz [Hz])"))
    names: dict[str, int] = {}
    for i, sc in enumerate(sim.scenarios):
        path = f"{base}[{i}]"
        if sc.name in names:
            problems.append(Problem(f"{path}.name", f"name {sc.name!r} is used twice (also "
                                                    f"{base}[{names[sc.name]}])"))
        names.setdefault(sc.name, i)
        if cfg.discretise is not None:
            samples = sc.t_end * cfg.discretise.rate_hz
            if samples > MAX_SAMPLES:
                problems.append(Problem(f"{path}.t_end", (
                    f"t_end × discretise.rate_hz = {samples:.3g} samples, more than "
                    f"{MAX_SAMPLES:,}; shorten t_end [s]")))
        problems += _SCENARIO_CHECKS[sc.type](cfg.rotor, sc, path, nodes, rigid)
    return problems


def _unbalance_analysis_problems(cfg: Config, nodes: np.ndarray, rigid: set
                                 ) -> list[Problem]:
    """``analysis.unbalance`` against the rotor: each unbalance on a node (not at a rigid
    support) or on a disc, and a highest speed above the lowest (max_rpm against the
    rim-speed limit is in ``_speed_problems``)."""
    ub = cfg.analysis.unbalance if cfg.analysis is not None else None
    if ub is None:
        return []
    base = "analysis.unbalance"
    problems = []
    for i, entry in enumerate(ub.unbalances):
        problems += _unbalance_problems(cfg.rotor, entry, f"{base}.unbalances[{i}]", nodes,
                                        rigid)
    top = (ub.max_rpm if ub.max_rpm is not None
           else max(max(cfg.analysis.speeds_rpm), cfg.rotor.speed_rpm))
    if ub.max_rpm is None and not top > ub.min_rpm:
        problems.append(Problem(f"{base}.max_rpm", (
            f"required: the largest of analysis.speeds_rpm and rotor.speed_rpm is "
            f"{top:g} rpm, not above min_rpm = {ub.min_rpm:g} rpm; give the highest speed "
            f"[rpm]")))
    return problems


def _node_problem(path: str, at: float, nodes: np.ndarray, rigid: set) -> Problem | None:
    p = _positions_problem(path, at, nodes)
    if p is not None:
        return p
    n = int(np.argmin(np.abs(nodes - at)))
    if n in rigid:
        return Problem(path, f"at a rigid support ({nodes[n]:g} m), whose displacements are "
                             f"held")
    return None


def _held_by(rotor) -> str | None:
    """The first rigid or clamped support, as a field path, or None."""
    return next((f"rotor.supports[{k}] ({s.type}, at {s.at:g} m)"
                 for k, s in enumerate(rotor.supports) if s.type != "spring"), None)


def _initial_problems(rotor, sc, path, nodes, rigid) -> list[Problem]:
    problems = []
    rigid_body = sc.velocity is not None or sc.displacement is not None
    full = sc.q is not None or sc.qdot is not None
    if rigid_body and full:
        given = "velocity" if sc.velocity is not None else "displacement"
        problems.append(Problem(f"{path}.{given}", "give either velocity and/or displacement "
                                                   "(the rigid rotor), or q and/or qdot "
                                                   "(the full model's DOFs), not both"))
    if not rigid_body and not full:
        problems.append(Problem(path, "expected velocity [m/s], displacement (a rigid-body "
                                      "position) [m], or q [m, rad] and/or qdot [m/s, "
                                      "rad/s] (the full model's DOFs)"))
    if rotor.planar and sc.velocity is not None and sc.velocity.y:
        problems.append(Problem(f"{path}.velocity.y", "a planar rotor has only x"))
    if sc.displacement is not None:
        held = _held_by(rotor)
        if held:
            problems.append(Problem(f"{path}.displacement", (
                f"a rigid-body displacement needs a rotor without rigid or clamped "
                f"supports, and {held} holds it; give q (the full model's DOFs)")))
        at = []
        for k, pt in enumerate(sc.displacement):
            p = _positions_problem(f"{path}.displacement[{k}].at", pt.at, nodes)
            if p is not None:
                problems.append(p)
            if rotor.planar and pt.y:
                problems.append(Problem(f"{path}.displacement[{k}].y", "a planar rotor has "
                                                                       "only x"))
            at.append(pt.at)
        if len(at) == 2 and abs(at[0] - at[1]) <= _node_tolerance():
            problems.append(Problem(f"{path}.displacement[1].at", (
                f"expected another position than displacement[0].at = {at[0]:g} m: a "
                f"straight line needs two points")))
    return problems


def _node_tolerance() -> float:
    from ..model.rotor import NODE_TOLERANCE

    return NODE_TOLERANCE


def _impulse_problems(rotor, sc, path, nodes, rigid) -> list[Problem]:
    problems = []
    p = _node_problem(f"{path}.at", sc.at, nodes, rigid)
    if p is not None:
        problems.append(p)
    if rotor.planar and sc.direction != "x":
        problems.append(Problem(f"{path}.direction", "a planar rotor has only x"))
    return problems


def _lift_off_problems(rotor, sc, path, nodes, rigid) -> list[Problem]:
    problems = []
    if not sc.gravity:
        problems.append(Problem(f"{path}.gravity", "a lift_off starts with the rotor resting "
                                                   "on its backup bearings under its weight: "
                                                   "gravity must be on (true)"))
    if not rotor.bearings:
        return problems + [Problem(path, "a lift_off needs rotor.bearings with a "
                                         "backup_clearance [m]; the rotor has none")]
    missing = [j for j, b in enumerate(rotor.bearings) if b.backup_clearance is None]
    if missing:
        problems.append(Problem(path, (
            f"a lift_off starts with the rotor on every backup bearing: "
            f"rotor.bearings[{missing[0]}].backup_clearance [m] is missing")))
    held = _held_by(rotor)
    if held:
        problems.append(Problem(path, (
            f"a lift_off needs a rotor carried by its bearings alone, and {held} holds it "
            f"at the centre (spring supports are fine)")))
    if missing:
        return problems
    z = np.array([b.at for b in rotor.bearings])
    c = np.array([b.backup_clearance for b in rotor.bearings])
    scale = float(c.max())
    if np.ptp(z) <= _node_tolerance():
        off = float(np.ptp(c))
    else:                       # the touchdown points (z, -c) on one straight line?
        A = np.column_stack([np.ones_like(z), z - z.mean()])
        fit, *_ = np.linalg.lstsq(A, c, rcond=None)
        off = float(np.max(np.abs(A @ fit - c)))
    if off > 1e-9 * scale:
        problems.append(Problem(path, (
            f"the backup bearings' touchdown points (at, -backup_clearance) are not on one "
            f"straight line (off by {off * 1e6:.3g} µm): a straight rotor cannot rest on "
            f"all of them")))
    return problems


def _unbalance_problems(rotor, sc, path, nodes, rigid) -> list[Problem]:
    if sc.at is not None:
        p = _node_problem(f"{path}.at", sc.at, nodes, rigid)
        return [p] if p is not None else []
    n = len(rotor.discs)
    if sc.disc >= n:
        expected = (f"an index into rotor.discs, 0 to {n - 1}" if n
                    else "an index into rotor.discs, and the rotor has no discs (give at "
                         "[m])")
        return [Problem(f"{path}.disc", f"expected {expected}, got {sc.disc}")]
    p = _node_problem(f"{path}.disc", rotor.discs[sc.disc].at, nodes, rigid)
    return [p] if p is not None else []


def _noise_problems(rotor, sc, path, nodes, rigid) -> list[Problem]:
    n = len(rotor.sensors)
    if not n:
        return [Problem(path, "noise is added to the sensor signals, and the rotor has no "
                              "sensors (rotor.sensors)")]
    if isinstance(sc.rms, tuple) and len(sc.rms) != n:
        return [Problem(f"{path}.rms", f"expected one number for all sensors, or {n} values "
                                       f"(one per entry of rotor.sensors), got "
                                       f"{len(sc.rms)}")]
    return []


_SCENARIO_CHECKS = {"initial": _initial_problems, "impulse": _impulse_problems,
                    "lift_off": _lift_off_problems, "unbalance": _unbalance_problems,
                    "noise": _noise_problems}


def check_scenarios(cfg: Config, model) -> list[Problem]:
    """What ``simulate.scenarios`` needs of the built rotor model.

    The loader has checked each scenario against the rotor's geometry (nodes, supports,
    discs, sensors, backup bearings); this checks it against the model: the length of
    an initial q and qdot (the model's DOFs, after supports and condensation), and that
    a force (an impulse, an unbalance) acts on a DOF that has mass, not one condensed
    out statically.

    Parameters
    ----------
    cfg : Config
        A validated config with a rotor.
    model : RotorModel
        Its finite-element model (``ambctl.model.rotor.build_rotor``).

    Returns
    -------
    list of Problem
        Empty when every scenario can be built.
    """
    if cfg.simulate is None:
        return []
    problems = []
    dofs = set(model.dofs)
    for i, sc in enumerate(cfg.simulate.scenarios):
        path = f"simulate.scenarios[{i}]"
        if sc.type == "initial":
            for key in ("q", "qdot"):
                vec = getattr(sc, key)
                if vec is not None and len(vec) != model.n_dofs:
                    problems.append(Problem(f"{path}.{key}", (
                        f"expected {model.n_dofs} values (one per DOF of the full model, "
                        f"{', '.join(model.dofs[:3])}, ...), got {len(vec)}")))
        elif sc.type in ("impulse", "unbalance"):
            at = sc.at if sc.at is not None else cfg.rotor.discs[sc.disc].at
            key = "at" if sc.at is not None else "disc"
            node = int(np.argmin(np.abs(model.nodes - at)))
            axes = [sc.direction] if sc.type == "impulse" else (
                ["x"] if model.planar else ["x", "y"])
            lost = [f"n{node}.{d}" for d in axes if f"n{node}.{d}" not in dofs]
            if lost:
                problems.append(Problem(f"{path}.{key}", (
                    f"at a node without mass ({model.nodes[node]:g} m: {lost[0]} is "
                    f"condensed out statically): the force needs a mass to act on; move it "
                    f"to a node with a mass or a disc")))
    return problems


def _check_generalized(g) -> list[Problem]:
    """Shapes of plant.generalized against A, B1, B2, C1, C2."""
    base = "plant.generalized"
    A = np.array(g.A)
    n = A.shape[0]
    problems = []
    if A.shape != (n, n):
        problems.append(Problem(f"{base}.A", f"expected a square matrix, got "
                                             f"{A.shape[0]}x{A.shape[1]}"))
    dims = {}
    for key, rows in (("B1", n), ("B2", n)):
        M = np.array(getattr(g, key))
        dims[key] = M.shape[1]
        if M.shape[0] != rows:
            problems.append(Problem(f"{base}.{key}", f"expected {rows} rows (one per state), "
                                                     f"got {M.shape[0]}"))
    for key in ("C1", "C2"):
        M = np.array(getattr(g, key))
        dims[key] = M.shape[0]
        if M.shape[1] != n:
            problems.append(Problem(f"{base}.{key}", f"expected {n} columns (one per "
                                                     f"state), got {M.shape[1]}"))
    for key, (r, c) in (("D11", ("C1", "B1")), ("D12", ("C1", "B2")), ("D21", ("C2", "B1")),
                        ("D22", ("C2", "B2"))):
        M = getattr(g, key)
        if M is not None and np.array(M).shape != (dims[r], dims[c]):
            problems.append(Problem(f"{base}.{key}", f"expected a {dims[r]}x{dims[c]} matrix "
                                                     f"(rows of {r}, columns of {c}), got "
                                                     f"{np.array(M).shape[0]}x"
                                                     f"{np.array(M).shape[1]}"))
    return problems
