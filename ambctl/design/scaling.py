"""Scaling of the plant's inputs and outputs before a synthesis on a generalised plant.

The mixed-sensitivity weights (``generalized.mixed_sensitivity``) compare signals of
different units with numbers near 1: on a rig with currents in amperes and sensors of
1e4 V/m they mean nothing until the signals are scaled. With the diagonal scalings

    u = Du u_s   (Du = the largest control current of each coil pair [A]),
    y = Do y_s   (Do = the air gap times the sensor gain of each sensor [V]),

the scaled plant is G_s = Do⁻¹ G Du (its inputs and outputs are fractions of what the
machine can do), the weights are applied to it, the controller K_s is synthesised for it,
and the controller stored is

    K = Du K_s Do⁻¹   (A, B, C, D) -> (A, B Do⁻¹, Du C, Du D Do⁻¹),

whose closed loop with the physical plant G is exactly that of K_s with G_s (the same
states: x_K is the same, u = Du u_s, e = Do e_s). The generalised plant given to the
synthesis (``ScaledDesign.synthesis_plant``) is the scaled one; the design record's
``plant`` is the same plant with its u and y channels in physical units,

    B2 Du⁻¹, D12 Du⁻¹, Do C2, Do D21, Do D22 Du⁻¹   (w and z unchanged),

so that ``lft(record.plant, K) = lft(synthesis_plant, K_s)``: the same T_zw and γ.

The machine's scales (``machine_scales``; ``scaling: machine``):

- a bearing's control current: i_c,max = min(i_max − i0, i0) with an amplifier (each coil
  stays within [0, i_max] at i0 ± i_c, ``types.Amplifier``), else the bias current
  i0 (``bias.current``);
- a sensor's signal: h0·g, the air gap ``bias.gap`` of the bearing of the same name (else
  of the nearest bearing with a bias) times the sensor's gain [V/m];
- a force actuator's force has no machine scale: ``scaling.inputs`` gives it [N].

``scaling: none`` designs on the plant as it is (what the shipped Sivrioglu configs do:
the paper's weights are written for the plant's own units). The default is ``machine``
for weights stated as requirements (``weights.bandwidth_hz``, ...), ``none`` for the
explicit filters W1, W2, W3, and for an explicit (``plant:``) plant.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..signals import actuator_input, bearing_input, device_axes, sensor_output
from ..types import _freeze
from .hinf import HinfDesign

#: what each scale is, in design.json
DEFINITION = ("u = Du u_s, y = Do y_s (Du, Do diagonal: the input and output scales); the "
              "synthesis ran on G_s = Do^-1 G Du with the weights applied to it; the "
              "controller stored is K = Du K_s Do^-1 (physical units), whose loop with G "
              "equals that of K_s with G_s")


@dataclass(frozen=True)
class Scaling:
    """Diagonal scales of a plant's inputs and outputs.

    Parameters
    ----------
    mode : str
        ``none`` (every scale 1), ``machine`` (from the machine, some maybe given in
        ``scaling:``).
    inputs, outputs : tuple of str
        The plant's input and output names.
    input_scales : (m,) ndarray
        Du [unit of each input: A, or N].
    output_scales : (p,) ndarray
        Do [unit of each output: V].
    input_units, output_units : tuple of str
        The units of the scales.
    input_sources, output_sources : tuple of str
        Where each scale comes from (e.g. ``scaling.inputs``, ``bias.current of bearing
        left``).
    """

    mode: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    input_scales: np.ndarray
    output_scales: np.ndarray
    input_units: tuple[str, ...] = ()
    output_units: tuple[str, ...] = ()
    input_sources: tuple[str, ...] = ()
    output_sources: tuple[str, ...] = ()

    def __post_init__(self):
        _freeze(self)
        if self.input_scales.shape != (len(self.inputs),) or \
                self.output_scales.shape != (len(self.outputs),):
            raise ValueError("one scale per input and per output expected")
        if np.any(~(self.input_scales > 0)) or np.any(~(self.output_scales > 0)):
            raise ValueError("scales must be positive and finite")

    @property
    def identity(self) -> bool:
        """True when every scale is 1 (nothing is transformed)."""
        return bool(np.all(self.input_scales == 1.0) and np.all(self.output_scales == 1.0))

    def as_dict(self) -> dict:
        """The scaling as JSON-ready data (design.json's ``scaling``)."""
        def rows(names, scales, units, sources):
            return [{"name": n, "scale": float(s), "unit": u, "source": src}
                    for n, s, u, src in zip(names, scales, units, sources)]

        return {"mode": self.mode, "definition": DEFINITION,
                "inputs": rows(self.inputs, self.input_scales, self.input_units,
                               self.input_sources),
                "outputs": rows(self.outputs, self.output_scales, self.output_units,
                                self.output_sources)}


def no_scaling(plant) -> Scaling:
    """The identity scaling of a plant (``scaling: none``).

    Parameters
    ----------
    plant : Plant
        The plant, with sensors.

    Returns
    -------
    Scaling
    """
    m, p = len(plant.inputs), len(plant.outputs)
    return Scaling(mode="none", inputs=tuple(plant.inputs), outputs=tuple(plant.outputs),
                   input_scales=np.ones(m), output_scales=np.ones(p),
                   input_units=tuple(plant.input_units) or ("",) * m,
                   output_units=tuple(plant.output_units) or ("",) * p,
                   input_sources=("none",) * m, output_sources=("none",) * p)


def _bearing_current(b) -> tuple[float, str] | None:
    """The largest control current [A] of a bearing, and where it comes from."""
    i0 = b.bias.current if b.bias is not None else None
    amp = b.amplifier
    if amp is not None:
        i0 = amp.bias if amp.bias is not None else i0
        if i0 is not None:
            return (min(amp.i_max - i0, i0),
                    f"min(i_max - i0, i0) of bearing {b.name}'s amplifier")
        return amp.i_max, f"i_max of bearing {b.name}'s amplifier (no bias given)"
    if i0 is not None:
        return i0, f"bias.current of bearing {b.name}"
    return None


def _sensor_gap(rotor, sensor) -> tuple[float, str] | None:
    """The air gap [m] a sensor's displacement is measured against, and its bearing."""
    biased = [b for b in rotor.bearings if b.bias is not None]
    if not biased:
        return None
    same = [b for b in biased if b.name == sensor.name]
    b = same[0] if same else min(biased, key=lambda b: abs(b.at - sensor.at))
    return b.bias.gap, b.name


def machine_scales(rotor) -> tuple[dict, dict]:
    """The machine's scales of a rotor's inputs and outputs, by signal name.

    Parameters
    ----------
    rotor : ambctl.config.sections.RotorSection
        The rotor's config.

    Returns
    -------
    inputs, outputs : dict of str to (float, str, str) or None
        ``name -> (scale, unit, source)``; None where the machine gives no scale (a force
        actuator, a bearing given by k_i and k_s alone, a sensor without a biased
        bearing). Inputs: the largest control current [A]; outputs: gap times sensor
        gain [V].
    """
    axes = (None,) if rotor.planar else ("x", "y")
    inputs, outputs = {}, {}
    for b in rotor.bearings:
        got = _bearing_current(b)
        for ax in device_axes(b.axis_angle_deg, rotor.planar):
            inputs[bearing_input(b.name, ax)] = None if got is None else (got[0], "A", got[1])
    for a in rotor.actuators:
        for ax in axes:
            inputs[actuator_input(a.name, ax)] = None
    for s in rotor.sensors:
        got = _sensor_gap(rotor, s)
        for ax in device_axes(s.axis_angle_deg, rotor.planar):
            outputs[sensor_output(s.name, ax)] = None if got is None else (
                got[0] * s.gain, "V", f"bias.gap of bearing {got[1]} x gain of sensor "
                                      f"{s.name}")
    return inputs, outputs


def scaling_mode(cfg) -> str:
    """``none`` or ``machine``: what the config's ``scaling:`` (or its default) asks for.

    Parameters
    ----------
    cfg : Config
        A validated config.

    Returns
    -------
    str
        ``scaling.mode`` (``machine`` for a mapping), or when it is not given: ``machine``
        and the weights are stated as requirements on a rotor; else ``none``.
    """
    s = getattr(cfg, "scaling", None)
    if s is None:
        from .weights import has_requirements

        return "machine" if (cfg.rotor is not None and cfg.weights is not None
                             and has_requirements(cfg.weights)) else "none"
    return s.mode


def scaling_problems(cfg) -> list[tuple[str, str]]:
    """What is wrong with the scaling a config asks for, without the model.

    Parameters
    ----------
    cfg : Config
        A structurally valid config.

    Returns
    -------
    list of (str, str)
        ``(field path, message)``: unknown signal names in ``scaling.inputs`` /
        ``scaling.outputs`` (with a "did you mean"), and signals without a machine scale
        that the config does not give.
    """
    import difflib

    if scaling_mode(cfg) != "machine" or cfg.rotor is None:
        return []
    ins, outs = machine_scales(cfg.rotor)
    given = getattr(cfg, "scaling", None)
    problems = []
    for key, table, unit in (("inputs", ins, "A or N"), ("outputs", outs, "V")):
        explicit = getattr(given, key) if given is not None else {}
        for name in explicit:
            if name not in table:
                near = difflib.get_close_matches(name, list(table), n=1)
                hint = f" (did you mean {near[0]}?)" if near else \
                    f"; the {key} are {', '.join(table) or 'none'}"
                problems.append((f"scaling.{key}.{name}", f"unknown {key[:-1]}{hint}"))
        for name, got in table.items():
            if got is None and name not in explicit:
                what = ("a force actuator's force [N]" if name.startswith("F_") else
                        "a bearing given by k_i and k_s alone (no bias.current or "
                        "amplifier)" if key == "inputs" else
                        "a sensor with no bearing of known air gap (bias.gap)")
                problems.append((f"scaling.{key}.{name}",
                                 f"{what} has no machine scale: give it here, a positive "
                                 f"number [{'N' if name.startswith('F_') else unit}], or "
                                 f"set scaling: none"))
    return problems


def resolve_scaling(cfg, plant) -> Scaling:
    """The scaling of a design plant from a validated config.

    Parameters
    ----------
    cfg : Config
        The config (``scaling:``, ``rotor:``, ``weights:``).
    plant : Plant
        The (reduced) design plant, with sensors.

    Returns
    -------
    Scaling
        ``scaling_mode(cfg)``'s scales: ``scaling.inputs`` / ``scaling.outputs`` where
        given, else the machine's (``machine_scales``).

    Raises
    ------
    ValueError
        When a signal has no scale (``scaling_problems`` lists them first).
    """
    if scaling_mode(cfg) != "machine" or cfg.rotor is None:
        return no_scaling(plant)
    ins, outs = machine_scales(cfg.rotor)
    given = getattr(cfg, "scaling", None)

    def pick(names, table, key, units):
        scales, sources = [], []
        explicit = getattr(given, key) if given is not None else {}
        for name in names:
            if name in explicit:
                scales.append(float(explicit[name]))
                sources.append(f"scaling.{key}.{name}")
            elif table.get(name) is not None:
                scales.append(float(table[name][0]))
                sources.append(table[name][2])
            else:
                raise ValueError(f"scaling.{key}.{name}: no scale given, and the machine "
                                 f"gives none")
        return np.array(scales), tuple(sources)

    su, src_u = pick(plant.inputs, ins, "inputs", plant.input_units)
    so, src_y = pick(plant.outputs, outs, "outputs", plant.output_units)
    return Scaling(mode="machine", inputs=tuple(plant.inputs), outputs=tuple(plant.outputs),
                   input_scales=su, output_scales=so,
                   input_units=tuple(plant.input_units), output_units=tuple(plant.output_units),
                   input_sources=src_u, output_sources=src_y)


def scale_plant(plant, scaling: Scaling):
    """The scaled plant G_s = Do⁻¹ G Du (inputs u_s, outputs y_s, dimensionless).

    Parameters
    ----------
    plant : Plant
        The physical plant: inputs [A or N], sensor outputs [V] (``Cy``).
    scaling : Scaling
        Its scales.

    Returns
    -------
    Plant
        B Du, Do⁻¹ Cy (the second-order data dropped when scaled), the same names;
        units ``-`` for the scaled signals. The plant itself for the identity scaling.
    """
    if scaling.identity:
        return plant
    Du, Doi = scaling.input_scales, 1.0 / scaling.output_scales
    return replace(plant, B=plant.B * Du[None, :], Cy=Doi[:, None] * plant.Cy,
                   F=None if plant.F is None else plant.F * Du[None, :],
                   input_units=("-",) * len(plant.inputs),
                   output_units=("-",) * len(plant.outputs))


def physical_controller(K, scaling: Scaling, plant):
    """K = Du K_s Do⁻¹: the controller of the scaled plant in physical units.

    Parameters
    ----------
    K : Controller
        K_s, u_s = K_s e_s.
    scaling : Scaling
        The scaling it was designed with.
    plant : Plant
        The physical plant (the units of its inputs and outputs).

    Returns
    -------
    Controller
        (A, B Do⁻¹, Du C, Du D Do⁻¹), inputs in the sensors' unit, outputs in the inputs'.
    """
    Du, Doi = scaling.input_scales, 1.0 / scaling.output_scales
    return replace(K, B=np.asarray(K.B) * Doi[None, :], C=Du[:, None] * np.asarray(K.C),
                   D=Du[:, None] * np.asarray(K.D) * Doi[None, :],
                   input_units=tuple(plant.output_units) or K.input_units,
                   output_units=tuple(plant.input_units) or K.output_units)


def physical_generalized(P, scaling: Scaling, plant):
    """The scaled generalised plant with its u and y channels in physical units.

    Parameters
    ----------
    P : GeneralizedPlant
        The plant given to the synthesis (u_s, e_s).
    scaling : Scaling
        The scaling.
    plant : Plant
        The physical plant (units of u and y).

    Returns
    -------
    GeneralizedPlant
        B2 Du⁻¹, D12 Du⁻¹, Do C2, Do D21, Do D22 Du⁻¹; w and z as in P.
    """
    Dui, Do = 1.0 / scaling.input_scales, scaling.output_scales
    return replace(P, B2=P.B2 * Dui[None, :], D12=P.D12 * Dui[None, :],
                   C2=Do[:, None] * P.C2, D21=Do[:, None] * P.D21,
                   D22=Do[:, None] * P.D22 * Dui[None, :],
                   u_units=tuple(plant.input_units), y_units=tuple(plant.output_units))


@dataclass(frozen=True)
class ScaledDesign(HinfDesign):
    """An output-feedback design record with what the synthesis was given.

    Parameters
    ----------
    synthesis_plant : GeneralizedPlant or None
        The generalised plant the synthesis ran on (scaled); ``plant`` (of
        ``HinfDesign``) is the same with its u and y in physical units.
    scaling : Scaling or None
        The scaling applied.
    weights : ambctl.design.weights.ResolvedWeights or None
        The weights W1, W2, W3 applied to the scaled plant, and the requirements they
        came from.
    design_speed_rpm : float or None
        The rotor speed the design plant is linearised at [rpm].
    delay : ambctl.design.delay.DelayModel or None
        Whether the synthesis plant carried the DSP's delay
        (``discretise.design_for_delay``): its states then follow the plant's, before
        the weights'.
    """

    synthesis_plant: object = None
    scaling: Scaling | None = None
    weights: object = None
    design_speed_rpm: float | None = None
    delay: object = None


def requirements_missed(weights, gamma: float) -> str:
    """What a design with requirement weights and γ > 1 does not guarantee, or "".

    With ‖[W1 S; W2 KS; W3 T]‖∞ = γ, |S| ≤ γ/|W1| and |KS| ≤ γ/|W2| at every frequency:
    the requirements W1 and W2 were built from hold only to within the factor γ.

    Parameters
    ----------
    weights : ResolvedWeights or None
        The weights the design applied.
    gamma : float
        The achieved closed-loop H∞ norm.

    Returns
    -------
    str
        The note, empty when the weights are explicit filters or γ ≤ 1.
    """
    if weights is None or weights.form != "requirements" or not gamma > 1.0:
        return ""
    req = weights.requirements or {}
    return (f"requirements not met: γ = {gamma:.4g} > 1, so they hold only to within a "
            f"factor {gamma:.3g} (|S| may peak up to about {gamma:.3g} x the bound of "
            f"sensitivity_peak = {req.get('sensitivity_peak', float('nan')):g} near "
            f"bandwidth_hz = {req.get('bandwidth_hz', float('nan')):g}, |KS| up to "
            f"{gamma:.3g} x max_current_a above roll_off_hz); relax them: a lower "
            "bandwidth_hz, a larger sensitivity_peak, max_current_a or roll_off_hz")


def unscale(ev, scaling: Scaling, plant, *, weights=None, design_speed_rpm=None,
            delay=None):
    """A design on the scaled plant, with its controller and plant in physical units.

    Parameters
    ----------
    ev : Evaluation
        The design of the scaled generalised plant (``design`` a ``HinfDesign``).
    scaling : Scaling or None
        The scaling (None: a plant given as ``plant.generalized``, not scaled).
    plant : Plant
        The physical design plant.
    weights : ResolvedWeights, optional
        The weights, for the record.
    design_speed_rpm : float, optional
        The design speed, for the record.
    delay : DelayModel, optional
        Whether the synthesis plant carried the DSP's delay, for the record.

    Returns
    -------
    Evaluation
        The controller K = Du K_s Do⁻¹, its record a ``ScaledDesign`` (``plant`` in
        physical u and y, ``synthesis_plant`` the scaled one), the loop closed on the
        physical-channel plant (the same poles), the checks unchanged (they hold for the
        same closed loop).
    """
    from ..loop import close_generalized

    d = ev.design
    Ps = d.plant
    identity = scaling is None or scaling.identity
    if identity:
        Pp, K = Ps, ev.controller
    else:
        Pp = physical_generalized(Ps, scaling, plant)
        K = physical_controller(ev.controller, scaling, plant)
    base = {f: getattr(d, f) for f in HinfDesign.__dataclass_fields__}
    base["plant"] = Pp
    missed = requirements_missed(weights, d.gamma_achieved)
    if missed:
        base["notes"] = tuple(base["notes"]) + (missed,)
    record = ScaledDesign(**base, synthesis_plant=Ps, scaling=scaling, weights=weights,
                          design_speed_rpm=design_speed_rpm, delay=delay)
    K = replace(K, design=record)
    loop = ev.loop if identity else close_generalized(Pp, K)
    return replace(ev, controller=K, loop=loop)


def generalized_record(P) -> dict:
    """A generalised plant's matrices as JSON-ready data (design.json).

    Parameters
    ----------
    P : GeneralizedPlant
        The plant.

    Returns
    -------
    dict
        ``A``, ``B1``, ``B2``, ``C1``, ``C2``, ``D11``, ``D12``, ``D21``, ``D22`` as
        nested lists, and ``states``.
    """
    out = {k: np.asarray(getattr(P, k), dtype=float).tolist()
           for k in ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")}
    out["states"] = list(P.states)
    return out


