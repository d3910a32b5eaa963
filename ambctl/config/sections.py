"""The config's sections as pydantic models: unknown keys forbidden, all frozen."""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import (AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field,
                      PrivateAttr,
                      ValidationInfo, WithJsonSchema, field_validator, model_validator)

from .fields import (AutoBool, ControllerType, Count, InputWeightSpec, Matrix, Names, Number,
                     PadeOrder, Seconds, Vector, WeightSpec, Whole,
                     angle_deg, choice, negative, non_negative, positive, positive_or_list)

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


class GeneralizedPlantSpec(_Section):
    """x' = A x + B1 w + B2 u, z = C1 x + D11 w + D12 u, y = C2 x + D21 w + D22 u."""

    A: Matrix
    B1: Matrix
    B2: Matrix
    C1: Matrix
    C2: Matrix
    D11: Matrix | None = None
    D12: Matrix | None = None
    D21: Matrix | None = None
    D22: Matrix | None = None


class PlantSection(_Section):
    """The plant: exactly one of ``second_order``, ``state_space`` and ``generalized``."""

    second_order: SecondOrderPlant | None = None
    state_space: StateSpacePlant | None = None
    generalized: GeneralizedPlantSpec | None = None
    inputs: Names | None = Field(None, description="names of the inputs (forces)")

    @model_validator(mode="after")
    def _one_form(self):
        given = [x for x in (self.second_order, self.state_space, self.generalized)
                 if x is not None]
        if len(given) != 1:
            raise ValueError("expected exactly one of second_order, state_space, generalized")
        return self


class WeightFilter(_Section):
    """A frequency weight on every channel: num/den in s, or dc_gain, hf_gain and
    crossover_hz (w(s) = (s/M + ω_B)/(s + ω_B A), 1/A = dc_gain, 1/M = hf_gain)."""

    num: Vector | None = Field(None, description="numerator coefficients, highest power first")
    den: Vector | None = Field(None, description="denominator coefficients")
    dc_gain: positive("-") | None = None
    hf_gain: non_negative("-") | None = Field(None, description="0: strictly proper")
    crossover_hz: positive("Hz") | None = None

    @model_validator(mode="after")
    def _form(self):
        tf = self.num is not None or self.den is not None
        shape = any(x is not None for x in (self.dc_gain, self.hf_gain, self.crossover_hz))
        if tf == shape:
            raise ValueError("expected either num and den, or dc_gain, hf_gain and "
                             "crossover_hz [Hz]")
        if tf and (self.num is None or self.den is None):
            raise ValueError("expected both num and den")
        if tf and len(self.num) > len(self.den):
            raise ValueError("expected a proper weight (num no longer than den)")
        if shape and None in (self.dc_gain, self.hf_gain, self.crossover_hz):
            raise ValueError("expected dc_gain, hf_gain and crossover_hz [Hz]")
        return self


class ModelErrorSpec(_Section):
    """A multiplicative model error |Δ(jω)| ≤ |W3(jω)| that grows above a frequency
    (``ambctl.design.weights.model_error_weight``): robust stability asks |T| < 1/|W3|."""

    relative: positive("-") = Field(description="relative model error at low frequency "
                                                "[-] (0.1 = 10 %)")
    from_hz: positive("Hz") = Field(description="frequency [Hz] above which the error "
                                                "grows, 20 dB/decade")
    high_frequency: positive("-") = Field(2.0, description="relative error at high "
                                                           "frequency [-] (default 2: "
                                                           "200 %)")


class WeightsSection(_Section):
    """Cost weights: LQR's Q, R, S ('energy' for Q, a number times I, a list (diagonal)
    or a matrix), and the mixed-sensitivity filters W1 (on S), W2 (on KS), W3 (on T)."""

    Q: WeightSpec | None = Field(None, description="state weight; 'energy' is "
                                                   "blockdiag(K, M)")
    R: InputWeightSpec | None = Field(None, description="force weight, positive definite")
    S: InputWeightSpec | None = Field(None, description="force-rate weight (lqr_rate), "
                                                   "positive definite")
    W1: WeightFilter | None = Field(None, description="weight on S (performance)")
    W2: WeightFilter | None = Field(None, description="weight on KS (control effort)")
    W3: WeightFilter | None = Field(None, description="weight on T")
    # the weights on S and KS stated as requirements (``ambctl.design.weights``), on the
    # scaled plant (``scaling:``), instead of W1 and W2
    bandwidth_hz: positive("Hz") | None = Field(
        None, description="closed-loop bandwidth [Hz]: W1 = (s/M + wB)/(s + wB A), "
                          "wB = 2 pi bandwidth_hz (instead of W1)")
    sensitivity_peak: positive("-") | None = Field(
        None, description="allowed peak M of |S| [-], > 1 (default 2)")
    steady_state_error: positive("-") | None = Field(
        None, description="A = |S(0)| [-], < 1 (default 1e-3)")
    max_current_a: positive("A") | None = Field(
        None, description="high-frequency control current [A] per unit of scaled "
                          "reference (one air gap with machine scaling): W2's level "
                          "(instead of W2)")
    roll_off_hz: positive("Hz") | None = Field(
        None, description="frequency [Hz] above which |KS| is held to max_current_a "
                          "(default 10 bandwidth_hz)")
    # the weight on T stated as a requirement (instead of W3)
    model_error: ModelErrorSpec | None = Field(
        None, description="multiplicative model error {relative, from_hz, high_frequency}: "
                          "W3 = (tau s + r0)/((tau/r_inf) s + 1), tau = r0/(2 pi from_hz), "
                          "on T (instead of W3)")


class ScalingSection(_Section):
    """Scales of the plant's inputs and outputs for a mixed-sensitivity design
    (``ambctl.design.scaling``): ``none``, ``machine`` (control currents by the
    largest control current of the amplifier or the bias current, sensor signals by the
    air gap times the sensor gain), or a mapping that gives some scales and takes the
    machine's for the others."""

    mode: choice("machine", "none") = Field("machine", description="machine: the "
                                            "machine's scales where not given; none")
    inputs: dict[str, positive("A, or N for a force actuator")] = Field(
        default_factory=dict, description="scale of each plant input, by name "
                                          "(i_<bearing>[_x|_y] [A], F_<actuator> [N])")
    outputs: dict[str, positive("V")] = Field(
        default_factory=dict, description="scale of each sensor signal, by name "
                                          "(y_<sensor>[_x|_y] [V])")


def _as_scaling(value):
    """``none`` and ``machine`` as the mapping they stand for."""
    import difflib

    if isinstance(value, str):
        if value in ("none", "machine"):
            return {"mode": value}
        near = difflib.get_close_matches(value, ["none", "machine"], n=1)
        hint = f" (did you mean {near[0]}?)" if near else ""
        raise ValueError(f"expected none, machine, or a mapping {{inputs: {{name: scale}}, "
                         f"outputs: {{name: scale [V]}}}}, got {value!r}{hint}")
    return value


ScalingSpec = Annotated[ScalingSection, BeforeValidator(_as_scaling),
                        WithJsonSchema({"anyOf": [{"enum": ["none", "machine"]},
                                                  ScalingSection.model_json_schema()]})]


class Channel(_Section):
    """A channel of the generalised plant: indices (from 0) into w and z."""

    w: tuple[int, ...] | None = None
    z: tuple[int, ...] | None = None


class PIDGains(_Section):
    """Decentralised PID gains (displacement gains: the sensor gain is divided out); on a
    force actuator's axis the output is a force [N], and the gains are per N."""

    kp: positive("A/m") | None = Field(None, description="proportional gain [A/m]")
    ki: non_negative("A/(m s)") | None = Field(None, description="integral gain "
                                                                  "[A/(m s)]; 0: PD")
    kd: non_negative("A s/m") | None = Field(None, description="derivative gain [A s/m]")
    roll_off_hz: positive("Hz") | None = Field(None, description="roll-off of the "
                                                                  "derivative [Hz]")
    lowpass_hz: positive("Hz") | None = Field(None, description="first-order low-pass on "
                                                                "the whole PID [Hz]; none "
                                                                "if omitted")


class PIDTuning(_Section):
    """The default tuning rule's ratios (``ambctl.design.pid``)."""

    stiffness_ratio: positive("-") = Field(1.0, description="net stiffness k_i kp + k_s "
                                                            "as a multiple of |k_s|")
    damping_ratio: positive("-") = Field(0.4, description="damping ratio of the axis's "
                                                          "rigid-body mode")
    integral_ratio: non_negative("-") = Field(0.1, description="integral corner ki/kp as "
                                                               "a fraction of omega_n; 0: "
                                                               "PD")
    roll_off_ratio: positive("-") = Field(5.0, description="derivative roll-off as a "
                                                           "multiple of omega_n")


class PIDSection(PIDGains):
    """Gains for every axis, overridden per bearing (or actuator) and per axis (a plant
    input: ``<bearing>_x``, ``<bearing>_y``; planar: ``<bearing>``); a gain given nowhere
    comes from the tuning rule."""

    tuning: PIDTuning = PIDTuning()
    bearings: dict[str, PIDGains] = Field(default_factory=dict, description="by bearing "
                                                                            "or actuator")
    axes: dict[str, PIDGains] = Field(default_factory=dict, description="by plant input")


class HinfOptions(_Section):
    """How the H∞ design (hinf) finds γ, and when the Riccati baseline runs."""

    gamma_search: choice("hamiltonian", "lmi") = Field(
        "hamiltonian", description="the optimal γ: hamiltonian (bisection on the Riccati "
                                   "conditions; lmi by itself, with a note, where D12 or "
                                   "D21 is rank deficient) or lmi (the projection SDP)")
    baseline: choice("auto", "always", "never") = Field(
        "auto", description="the Riccati baseline (python-control hinfsyn): auto (runs "
                            "for plants of at most 12 states, skipped with a note above), "
                            "always, never")


class ControllerSection(_Section):
    type: ControllerType = Field(description="the controller to design")
    compare: tuple[ControllerType, ...] = Field(
        (), description="also design these, evaluated on the same cost")
    method: choice("lmi", "riccati") = Field("lmi", description="H∞ synthesis (hinf)")
    gamma_margin: positive("-") = Field(0.02, description="back-off from the optimal γ "
                                                          "before reconstruction")
    gamma: positive("-") | None = Field(None, description="H∞ bound (h2hinf)")
    gamma_factor: positive("-") = Field(1.2, description="H∞ bound as a factor on the "
                                                         "optimal γ (h2hinf)")
    h2: Channel | None = Field(None, description="the H2 channel (h2hinf); all of w, z")
    riccati_baseline: bool = Field(True, description="also run the Riccati H∞ design; "
                                                     "false is hinf.baseline: never")
    hinf: HinfOptions = Field(HinfOptions(), description="the γ search and the Riccati "
                                                         "baseline (hinf)")
    pid: PIDSection | None = Field(None, description="decentralised PID gains (pid); the "
                                                     "default tuning if omitted")

    @model_validator(mode="after")
    def _baseline(self):
        if not self.riccati_baseline and self.hinf.baseline == "always":
            raise ValueError("riccati_baseline: false and hinf.baseline: always contradict "
                             "each other; give only hinf.baseline (auto | always | never)")
        return self


class Velocity(_Section):
    x: Number = 0.0
    y: Number = 0.0


class InitialState(_Section):
    """Initial state: q and qdot for a second-order plant, x for a state-space one; for a
    rotor also ``velocity``, one velocity [m/s] for every translational DOF of the full
    model (a dropped rotor), projected onto the reduced model's states."""

    velocity: Velocity | None = Field(None, description="uniform initial velocity of the "
                                                        "rotor [m/s], per direction")
    q: Vector | None = Field(None, description="initial displacements [m]")
    qdot: Vector | None = Field(None, description="initial velocities [m/s]")
    x: Vector | None = Field(None, description="initial state (state-space plant)")
    u: Vector | None = Field(None, description="initial force (lqr_rate); zero if omitted")


class DiscretiseSection(_Section):
    """The controllers realised at a sample rate (what a DSP runs), each checked on the
    full model as a sampled-data loop (exact ZOH plant, the computation delay)."""

    rate_hz: positive("Hz") = Field(description="sample rate [Hz]")
    method: choice("tustin", "zoh", "matched") = Field(
        "tustin", description="continuous -> discrete: tustin (bilinear), zoh, matched")
    prewarp_hz: positive("Hz") | None = Field(
        None, description="tustin only: frequency [Hz] below rate_hz/2 where the discrete "
                          "response equals the continuous one")
    delay_samples: Whole = Field(1, description="computation delay [samples]")
    design_for_delay: AutoBool = Field(
        "auto", description="hinf, h2hinf: design for the DSP's lag, a Padé approximation "
                            "of (delay_samples + 1/2)/rate_hz [s] at the plant inputs: "
                            "true, false, or auto (on for requirement weights "
                            "weights.bandwidth_hz ..., off for explicit W1, W2, W3)")
    delay_pade_order: PadeOrder = Field(
        1, description="order of that Padé approximation on each input (1 to 4; 1 is "
                       "within 1° of the delay's phase up to 0.6/delay [rad/s], 2 up to "
                       "1.72/delay)")

    @field_validator("prewarp_hz")
    @classmethod
    def _prewarp(cls, v, info: ValidationInfo):
        if v is None:
            return v
        method, rate = info.data.get("method"), info.data.get("rate_hz")
        if method is not None and method != "tustin":
            raise ValueError(f"prewarp is for method tustin, not {method}")
        if rate is not None and not v < rate / 2:
            raise ValueError(f"expected a frequency below rate_hz/2 = {rate / 2:g} Hz, "
                             f"got {v:g}")
        return v


class OutputSection(_Section):
    dir: str | None = Field(None, description="output folder; default out/<config file name>")
    plots: bool = Field(True, description="write PNG plots")


# ---------------------------------------------------------------------------------- rotor


#: the most beam elements in a shaft (4 DOFs per node: 40,004 DOFs)
MAX_ELEMENTS = 10_000

Metres = positive("m")
Position = non_negative("m")

#: built-in materials, overridable in rotor.materials
MATERIAL_PRESETS = {
    "steel": {"E": 211.0e9, "rho": 7810.0, "nu": 0.3},
    "aluminium": {"E": 70.0e9, "rho": 2700.0, "nu": 0.33},
}


class Material(_Section):
    E: positive("Pa") = Field(description="Young's modulus [Pa]")
    rho: non_negative("kg/m^3") = Field(description="density [kg/m^3]; 0: massless "
                                                    "(stiffness only)")
    nu: non_negative("-") = Field(0.3, description="Poisson's ratio [-]")

    @model_validator(mode="after")
    def _nu(self):
        if not self.nu < 0.5:
            raise ValueError(f"nu: expected a Poisson's ratio below 0.5 [-], got {self.nu:g}")
        return self


class ShaftSection(_Section):
    length: Metres = Field(description="section length [m]")
    diameter: Metres = Field(description="outer diameter [m]")
    bore: Position = Field(0.0, description="inner diameter [m]")
    elements: Count = Field(1, description="number of equal elements")
    material: str = "steel"

    @model_validator(mode="after")
    def _bore(self):
        if self.bore >= self.diameter:
            raise ValueError(f"expected bore < diameter = {self.diameter:g} m, got bore = "
                             f"{self.bore:g} m")
        return self


class Disc(_Section):
    """A rigid disc: from geometry (diameter, thickness, material) or from inertias."""

    at: Position = Field(description="position from the left end [m]")
    diameter: Metres | None = None
    bore: Position = 0.0
    thickness: Metres | None = None
    material: str | None = None
    mass: positive("kg") | None = None
    Ip: non_negative("kg m^2") | None = Field(None, description="polar inertia [kg m^2]")
    Id: non_negative("kg m^2") | None = Field(None, description="diametral inertia [kg m^2]")

    @model_validator(mode="after")
    def _one_form(self):
        geometry = self.diameter is not None or self.thickness is not None
        if geometry and self.mass is not None:
            raise ValueError("expected either geometry (diameter, thickness, material) or "
                             "inertias (mass, Ip, Id), not both")
        if geometry and (self.diameter is None or self.thickness is None):
            raise ValueError("expected both diameter [m] and thickness [m]")
        if not geometry and self.mass is None:
            raise ValueError("expected diameter and thickness [m], or mass [kg]")
        if geometry and self.bore >= self.diameter:
            raise ValueError(f"expected bore < diameter = {self.diameter:g} m, got "
                             f"{self.bore:g} m")
        return self


class LumpedMass(_Section):
    at: Position
    mass: positive("kg")
    Id: non_negative("kg m^2") = 0.0
    Ip: non_negative("kg m^2") = 0.0


class Support(_Section):
    """rigid: the displacements at the node are held at zero (tilts free); clamped:
    displacements and tilts held; spring: stiffness k and damping c on the displacements."""

    at: Position
    type: choice("rigid", "clamped", "spring") = "rigid"
    k: non_negative("N/m") | None = Field(None, description="stiffness [N/m] (spring)")
    c: non_negative("N s/m") = Field(0.0, description="damping [N s/m] (spring)")

    @model_validator(mode="after")
    def _spring(self):
        if self.type == "spring" and self.k is None:
            raise ValueError("a spring support needs k [N/m]")
        if self.type != "spring" and (self.k is not None or self.c):
            raise ValueError(f"a {self.type} support takes no k or c (use type: spring)")
        return self


class Bias(_Section):
    """Bias of a magnet pair: the force of one magnet, or its construction."""

    gap: Metres = Field(description="nominal air gap h0 [m]")
    current: positive("A") = Field(description="bias current i0 [A]")
    force: positive("N") | None = Field(None, description="bias force p0 of one magnet [N]")
    turns: positive("-") | None = None
    pole_area: positive("m^2") | None = None
    pole_angle: non_negative("rad") = Field(0.0, description="pole angle from the force "
                                                             "axis [rad]")

    @model_validator(mode="after")
    def _form(self):
        built = self.turns is not None or self.pole_area is not None
        if self.force is not None and built:
            raise ValueError("expected either force [N] or turns and pole_area, not both")
        if self.force is None and (self.turns is None or self.pole_area is None):
            raise ValueError("expected force [N], or turns and pole_area [m^2]")
        return self


class AmplifierSpec(_Section):
    """The power amplifier of a bearing axis: a differential pair of coils at i0 ± ic.

    Each coil current stays within [0, i_max]; a coil's voltage L di/dt + R i stays
    within the bus voltage V (``ambctl.types.Amplifier``). The bearing's x and y axes
    each have one such amplifier, with these values.
    """

    bias: positive("A") | None = Field(
        None, description="bias current i0 [A]; default (and, when given, equal to) the "
                          "bearing's bias.current, where k_i and k_s are linearised")
    i_max: positive("A") = Field(description="coil current limit [A], above the bias")
    inductance: positive("H") = Field(description="coil inductance L [H]")
    resistance: non_negative("Ω") = Field(description="coil resistance R [Ω]")
    voltage: positive("V") = Field(description="bus voltage V [V], above R i_max (else "
                                               "the current limit cannot be reached)")


class Bearing(_Section):
    """A magnetic bearing: coil-current input; k_s (< 0) is added to the stiffness, so the
    force on the rotor is f = k_i i - k_s x."""

    name: str
    at: Position
    k_i: positive("N/A") | None = Field(None, description="current gain [N/A]")
    k_s: negative("N/m") | None = Field(
        None, description="negative stiffness [N/m], added to the stiffness matrix: "
                          "f = k_i i - k_s x")
    bias: Bias | None = None
    axis_angle_deg: angle_deg() = Field(
        0.0, description="angle θ of its first axis u from the model's x axis [deg], "
                         "counter-clockwise seen from +z (v at θ + 90°), -180..180; "
                         "signals then named _u, _v; 4-DOF rotors only")
    amplifier: AmplifierSpec | None = Field(
        None, description="the power amplifier of each of its axes (current limit, coil "
                          "and bus voltage): the limits of a sampled-data simulation")
    backup_clearance: positive("m") | None = Field(
        None, description="radial clearance of the backup (touchdown) bearing [m], less "
                          "than the air gap bias.gap: the rotor touches it there "
                          "(contact fails a simulation scenario), and a lift_off starts "
                          "from it")
    backup_stiffness: positive("N/m") | None = Field(
        None, description="contact stiffness k_c of the backup bearing [N/m] (default "
                          "5e7: a rolling bearing in its housing), above the bearing's "
                          "negative stiffness |k_s|; only with backup_clearance")
    backup_damping: non_negative("N s/m") | None = Field(
        None, description="contact damping c_c of the backup bearing [N s/m] (default 10 % "
                          "of critical on the mass at the bearing's node, "
                          "0.2 sqrt(k_c m_b)); only with backup_clearance")

    @model_validator(mode="after")
    def _form(self):
        given = (self.k_i is not None, self.k_s is not None)
        if self.bias is not None and any(given):
            raise ValueError("expected either k_i and k_s, or bias, not both")
        if self.bias is None and not all(given):
            raise ValueError("expected k_i [N/A] and k_s [N/m, < 0], or bias")
        return self


class Actuator(_Section):
    """A force actuator: its input is the force itself [N]."""

    name: str
    at: Position


class Sensor(_Section):
    name: str
    at: Position
    gain: positive("V/m") = Field(1.0, description="sensitivity [V/m]")
    axis_angle_deg: angle_deg() = Field(
        0.0, description="angle θ of its first axis u from the model's x axis [deg], "
                         "counter-clockwise seen from +z (v at θ + 90°), -180..180; "
                         "signals then named _u, _v; 4-DOF rotors only")


class RayleighDamping(_Section):
    alpha: non_negative("1/s") = 0.0
    beta: non_negative("s") = 0.0


class Damping(_Section):
    """modal: one damping ratio for every elastic mode; or rayleigh: C = αM + βK."""

    modal: non_negative("-") | None = Field(None, description="damping ratio [-]")
    rayleigh: RayleighDamping | None = None

    @model_validator(mode="after")
    def _one(self):
        if (self.modal is None) == (self.rayleigh is None):
            raise ValueError("expected exactly one of modal, rayleigh")
        return self


class RotorSection(_Section):
    """Rotor geometry; positions ``at`` are metres from the left end, on element nodes."""

    beam: choice("timoshenko", "rayleigh", "euler_bernoulli") = "timoshenko"
    planar: bool = Field(False, description="one plane, 2 DOF per node (x, tx)")
    shear_coefficient: positive("-") | None = Field(
        None, description="Timoshenko shear coefficient; Cowper's for the section if omitted")
    materials: dict[str, Material] = Field(default_factory=dict)
    shaft: tuple[ShaftSection, ...] = Field(min_length=1)
    discs: tuple[Disc, ...] = ()
    masses: tuple[LumpedMass, ...] = ()
    supports: tuple[Support, ...] = ()
    bearings: tuple[Bearing, ...] = ()
    actuators: tuple[Actuator, ...] = ()
    sensors: tuple[Sensor, ...] = ()
    damping: Damping | None = None
    speed_rpm: non_negative("rpm") = Field(0.0, description="design speed [rpm]")

    @field_validator("shaft")
    @classmethod
    def _elements(cls, shaft):
        total = sum(sec.elements for sec in shaft)
        if total > MAX_ELEMENTS:
            raise ValueError(f"expected at most {MAX_ELEMENTS:,} elements in all, got "
                             f"{total:,} (an FE model of more is beyond what the later "
                             f"stages can solve)")
        return shaft


#: the most speeds ``analysis.speed_range`` may ask for
MAX_SPEED_POINTS = 1000


class SpeedRange(_Section):
    """Evenly spaced speeds from min_rpm to max_rpm, both included."""

    max_rpm: positive("rpm") = Field(description="the highest speed [rpm]")
    points: Count = Field(description=f"number of speeds, 2 to {MAX_SPEED_POINTS}")
    min_rpm: non_negative("rpm") = Field(0.0, description="the lowest speed [rpm]")

    @field_validator("points")
    @classmethod
    def _points(cls, v):
        if not 2 <= v <= MAX_SPEED_POINTS:
            raise ValueError(f"expected 2 to {MAX_SPEED_POINTS} speeds, got {v}")
        return v

    @field_validator("min_rpm")
    @classmethod
    def _below_max(cls, v, info: ValidationInfo):
        top = info.data.get("max_rpm")
        if top is not None and not v < top:
            raise ValueError(f"expected a speed below max_rpm = {top:g} rpm, got {v:g}")
        return v

    @property
    def speeds_rpm(self) -> tuple[float, ...]:
        """The speeds [rpm], ascending."""
        step = (self.max_rpm - self.min_rpm) / (self.points - 1)
        return tuple(self.min_rpm + k * step for k in range(self.points - 1)) + (
            self.max_rpm,)


def _unbalance_forms(entry):
    """An unbalance's position (at or disc) and size (m e, or m and e): one form each."""
    if (entry.at is None) == (entry.disc is None):
        raise ValueError("expected exactly one of at [m] (a position), disc (an index "
                         "into rotor.discs)")
    pair = (entry.mass is not None, entry.eccentricity is not None)
    if entry.mass_eccentricity is not None and any(pair):
        raise ValueError("expected either mass_eccentricity [kg m], or mass [kg] and "
                         "eccentricity [m], not both")
    if entry.mass_eccentricity is None and not all(pair):
        raise ValueError("expected mass_eccentricity [kg m], or mass [kg] and "
                         "eccentricity [m]")
    return entry


#: the most speeds of an unbalance response
MAX_UNBALANCE_POINTS = 20_000


class Unbalance(_Section):
    """A mass eccentricity at a node, turning with the rotor: the force m e Ω^2 (the
    fields of the ``unbalance`` scenario, without its speed)."""

    at: Position | None = Field(None, description="position of the unbalance [m], on a "
                                                  "node; or give disc")
    disc: Whole | None = Field(None, description="index of the disc in rotor.discs "
                                                 "(from 0) the unbalance is on; or give at")
    mass_eccentricity: positive("kg m") | None = Field(
        None, description="unbalance m e [kg m]; or give mass and eccentricity")
    mass: positive("kg") | None = Field(None, description="unbalance mass m [kg]")
    eccentricity: positive("m") | None = Field(None, description="its radius e [m]")
    phase_deg: Number = Field(0.0, description="angle of the unbalance from the rotor's "
                                               "0 mark (+x at t = 0) towards +y [deg], the "
                                               "spin's direction")

    @model_validator(mode="after")
    def _forms(self):
        return _unbalance_forms(self)

    @property
    def unbalance(self) -> float:
        """m e [kg m]."""
        if self.mass_eccentricity is not None:
            return self.mass_eccentricity
        return self.mass * self.eccentricity


class UnbalanceAnalysis(_Section):
    """The steady-state unbalance response of each design's closed loop over speed
    (``ambctl.signoff.unbalance``): the full model at each speed, the sampled loop with
    discretise:."""

    unbalances: tuple[Unbalance, ...] = Field(
        min_length=1, description="the unbalances, all present at once")
    max_rpm: positive("rpm") | None = Field(
        None, description="highest speed [rpm]; default the largest of "
                          "analysis.speeds_rpm and rotor.speed_rpm")
    min_rpm: non_negative("rpm") = Field(0.0, description="lowest speed [rpm]")
    points: Count = Field(200, description="speeds, evenly spaced from min_rpm to max_rpm")

    @field_validator("points")
    @classmethod
    def _points(cls, v):
        if not 2 <= v <= MAX_UNBALANCE_POINTS:
            raise ValueError(f"expected 2 to {MAX_UNBALANCE_POINTS:,} speeds, got {v}")
        return v

    @model_validator(mode="after")
    def _range(self):
        if self.max_rpm is not None and not self.max_rpm > self.min_rpm:
            raise ValueError(f"expected max_rpm above min_rpm = {self.min_rpm:g} rpm, got "
                             f"{self.max_rpm:g} rpm")
        return self


class Analysis(_Section):
    """Modes at each speed (a Campbell diagram) and each design's closed loop over the
    speeds (``ambctl.signoff.speed_range``); speeds checked against the rotor's rim
    speed, modes against the model's DOFs when it is built."""

    speeds_rpm: tuple[non_negative("rpm"), ...] = Field((0.0,), min_length=1)
    speed_range: SpeedRange | None = Field(
        None, description="points evenly spaced speeds from min_rpm (default 0) to max_rpm "
                          "[rpm]; with speeds_rpm given too, both sets of speeds")
    modes: Count | None = Field(None, description="number of modes to report at each "
                                                  "speed, at most the model's DOFs; default "
                                                  "12, or all of a smaller model's")
    # the sensitivity sign-off (ambctl.signoff.sensitivity)
    iso_limits: Vector = Field((3.0, 4.0, 5.0), description="ISO 14839-3 zone limits on "
                               "the sensitivity peak, A/B, B/C, C/D, as amplitude ratios "
                               "[-] (3, 4, 5: 9.5, 12, 14 dB)")
    frequencies: Count = Field(2000, description="logarithmic points of the sensitivity "
                                                 "grid (points around lightly damped "
                                                 "poles come on top)")
    f_min_hz: positive("Hz") | None = Field(None, description="lowest frequency of the "
                                                              "sensitivity grid [Hz]")
    f_max_hz: positive("Hz") | None = Field(None, description="highest frequency of the "
                                                              "sensitivity grid [Hz]; a "
                                                              "sampled loop's stops at "
                                                              "Nyquist")

    unbalance: UnbalanceAnalysis | None = Field(
        None, description="the closed loop's steady-state unbalance response over speed")

    @field_validator("iso_limits")
    @classmethod
    def _iso_limits(cls, v):
        if len(v) != 3 or not 1 < v[0] < v[1] < v[2]:
            raise ValueError(f"expected three increasing amplitude ratios above 1 (the "
                             f"A/B, B/C and C/D limits, e.g. [3, 4, 5]), got {list(v)}")
        return v

    @field_validator("frequencies")
    @classmethod
    def _frequencies(cls, v):
        if not 100 <= v <= 200_000:
            raise ValueError(f"expected between 100 and 200000 grid points, got {v}")
        return v

    @field_validator("f_max_hz")
    @classmethod
    def _f_range(cls, v, info: ValidationInfo):
        low = info.data.get("f_min_hz")
        if v is not None and low is not None and not v > low:
            raise ValueError(f"expected a frequency above f_min_hz = {low:g} Hz, got {v:g}")
        return v

    @property
    def speeds(self) -> tuple[float, ...]:
        """The analysis speeds [rpm]: ``speeds_rpm`` in its order; with ``speed_range``,
        the range's speeds and any given ``speeds_rpm``, ascending, each once."""
        if self.speed_range is None:
            return self.speeds_rpm
        given = self.speeds_rpm if "speeds_rpm" in self.model_fields_set else ()
        return tuple(sorted(set(self.speed_range.speeds_rpm) | set(given)))


class Master(_Section):
    at: Position
    dofs: tuple[choice("x", "y", "tx", "ty"), ...] = ("x", "y", "tx", "ty")


class Reduce(_Section):
    """Model reduction: guyan (masters), modal (lowest modes) or balanced (order)."""

    method: choice("guyan", "modal", "balanced")
    masters: tuple[Master, ...] = ()
    modes: Count | None = None
    order: Count | None = None
    error_up_to_hz: positive("Hz") | None = Field(
        None, description="frequency up to which the response error is measured [Hz]")

    @model_validator(mode="after")
    def _args(self):
        need = {"guyan": "masters", "modal": "modes", "balanced": "order"}[self.method]
        if not getattr(self, need):
            raise ValueError(f"method {self.method} needs {need}")
        return self


# ------------------------------------------------------------------------------ simulate

#: the scenario types, and where each is built (``ambctl.simulate.scenarios``)
SCENARIO_TYPES = ("initial", "impulse", "lift_off", "unbalance", "noise")
#: why a scenario type someone may look for is not one
SCENARIO_TYPE_HINTS = {
    "step": "there is no reference step: the controllers regulate to r = 0; use lift_off "
            "(the rise from the backup bearings) or initial (an offset to return from)",
}

_GRAVITY = ("switch gravity on at t = 0: g = 9.81 m/s^2 along -y for a 4-DOF rotor (y "
            "up), along -x for a planar rotor (its one plane taken as vertical)")


class _Scenario(_Section):
    """What every scenario has: a type, a name, a horizon, a speed and gravity."""

    type: str = Field(description="the scenario type: " + ", ".join(SCENARIO_TYPES))
    name: str = Field(min_length=1, description="the scenario's name, unique among "
                                                "simulate.scenarios")
    t_end: Seconds = Field(description="horizon [s]")
    speed_rpm: non_negative("rpm") | None = Field(
        None, description="spin speed [rpm] of the plant (gyroscopic terms); default "
                          "rotor.speed_rpm")
    gravity: bool = Field(False, description=_GRAVITY)


class Point(_Section):
    """A displacement at a rotor position."""

    at: Position = Field(description="position from the left end [m], on a node")
    x: Number = Field(0.0, description="displacement in x [m]")
    y: Number = Field(0.0, description="displacement in y [m] (not on a planar rotor)")


class InitialScenario(_Scenario):
    """The free response from an initial state: a uniform velocity and/or a rigid-body
    displacement through one or two points, or the full model's q and qdot."""

    type: Literal["initial"]
    velocity: Velocity | None = Field(None, description="uniform initial velocity [m/s] "
                                                        "of every translational DOF")
    displacement: tuple[Point, ...] | None = Field(
        None, min_length=1, max_length=2,
        description="the rotor displaced as a rigid body: through one point (a parallel "
                    "shift) or the straight line through two [m]")
    q: Vector | None = Field(None, description="initial displacements [m, rad] of the full "
                                               "model's DOFs, in model order")
    qdot: Vector | None = Field(None, description="initial velocities [m/s, rad/s] of the "
                                                  "full model's DOFs, in model order")


class ImpulseScenario(_Scenario):
    """A force impulse J at a node at t = 0: the velocity jump q'(0+) = M^-1 f J from
    rest (Sivrioglu et al., figures 7 and 11)."""

    type: Literal["impulse"]
    at: Position = Field(description="position of the impulse [m], on a node")
    direction: choice("x", "y") = Field("x", description="the force's direction (x only "
                                                         "on a planar rotor)")
    impulse: Number = Field(description="impulse J = ∫ f dt [N s], signed along direction")

    @field_validator("impulse")
    @classmethod
    def _nonzero(cls, v):
        if v == 0:
            raise ValueError("expected a non-zero impulse [N s], got 0")
        return v


class LiftOffScenario(_Scenario):
    """The lift-off: from rest on the backup bearings (each bearing's displacement at
    -backup_clearance along gravity, the rotor straight between them) to the centre."""

    type: Literal["lift_off"]
    gravity: bool = Field(True, description="must be on: the rotor rests on its backup "
                                            "bearings under its weight, g = 9.81 m/s^2 "
                                            "along -y (4-DOF) or -x (planar)")


class UnbalanceScenario(Unbalance, _Scenario):
    """A mass eccentricity turning with the rotor: the force m e Ω^2 at a node: an
    analysis unbalance's fields and the speed it turns at."""

    type: Literal["unbalance"]
    speed_rpm: positive("rpm") = Field(description="spin speed [rpm]: the force turns at "
                                                   "it, and the plant runs at it")


class NoiseScenario(_Scenario):
    """White sensor noise from rest: each sample of each sensor signal drawn
    independently from N(0, rms^2)."""

    type: Literal["noise"]
    rms: positive_or_list("V") = Field(
        description="RMS of each sample [V]: one for every sensor signal, or one per "
                    "entry of rotor.sensors (for both its axes)")
    seed: Whole = Field(0, description="seed of numpy's default_rng: the same seed gives "
                                       "the same noise")


ScenarioSpec = Annotated[Union[InitialScenario, ImpulseScenario, LiftOffScenario,
                               UnbalanceScenario, NoiseScenario],
                         Field(discriminator="type")]


class SimulateSection(_Section):
    """Simulations: the eq.-(7) cost simulation of the design plant from ``initial``
    (continuous, every state-feedback design), and the ``scenarios``, each a
    sampled-data run of the discrete controllers on the full rotor model, with the
    amplifiers' limits and contact with the backup bearings. Give initial, t_end and
    dt, or scenarios, or both."""

    initial: InitialState | None = Field(None, description="initial state of the eq.-(7) "
                                                           "cost simulation")
    t_end: Seconds | None = Field(None, description="horizon [s] of the eq.-(7) simulation")
    dt: Seconds | None = Field(None, description="output sample interval [s] of the "
                                                 "eq.-(7) simulation")
    scenarios: tuple[ScenarioSpec, ...] = Field(
        (), description="named scenarios: initial, impulse, lift_off, unbalance, noise "
                        "(the field type)")


class ChecksSection(_Section):
    """Gates for CI (``ambctl.gates``): figures of the main controller against limits;
    a failed gate fails the run (exit 1)."""

    sampled_stable: bool | None = Field(
        None, description="the sampled-data loop on the full model is stable (needs "
                          "discretise:)")
    min_damping_ratio: non_negative("-") | None = Field(
        None, description="least closed-loop damping ratio (the sampled loop's when "
                          "discretised)")
    iso_zone: choice("A", "B", "C", "D") | None = Field(
        None, description="the worst sensitivity zone allowed (ISO 14839-3)")
    speed_range_stable: bool | None = Field(
        None, description="the loop is stable at every analysis speed")
    max_unbalance_amplitude_um: positive("um") | None = Field(
        None, description="peak steady-state unbalance amplitude [µm] (needs "
                          "analysis.unbalance)")
    max_current_a: positive("A") | None = Field(
        None, description="peak control current [A] over simulate.scenarios")
    max_force_rate: positive("N/s") | None = Field(
        None, description="peak bearing force rate [N/s] over simulate.scenarios")


def _grid_values(value):
    from ..sweep.grid import parse_values

    parse_values(value)
    return value


#: a swept key's values as written: a list, or "linspace(a, b, n)" / "logspace(a, b, n)"
GridValues = Annotated[object, BeforeValidator(_grid_values), WithJsonSchema({
    "anyOf": [{"type": "array", "minItems": 1},
              {"type": "string",
               "pattern": r"^\s*(linspace|logspace)\s*\(.*\)\s*$|^\s*\[.*\]\s*$"}],
    "description": "a list, linspace(a, b, n) or logspace(a, b, n) (numpy's meaning)"})]


def _sweep_key(key: str) -> str:
    from ..sweep.grid import check_key

    return check_key(key)


SweepKey = Annotated[str, AfterValidator(_sweep_key)]


class SweepSection(_Section):
    """``ambctl sweep``: the keys to sweep and what to report (the command line's
    ``--grid``/``--zip``, when given, replace ``grid``/``zip``)."""

    grid: dict[SweepKey, GridValues] = Field(
        default_factory=dict, description="key path -> values; a Cartesian product, the "
                                          "first key varying slowest")
    zip: dict[SweepKey, GridValues] = Field(
        default_factory=dict, description="key path -> values, paired element by element "
                                          "(same lengths)")
    columns: tuple[str, ...] | None = Field(
        None, description="the figures in sweep.csv (default: per controller type)")
    pareto: tuple[str, str] = Field(
        ("J", "peak_force_rate"), description="the two figures of the Pareto plot "
                                              "(both minimised)")
    baseline: bool = Field(
        False, description="keep the Riccati baseline's child process (hinf.baseline: "
                           "always) inside the sweep")

    @field_validator("columns", "pareto")
    @classmethod
    def _figures(cls, v):
        from ..sweep.figures import check_columns

        if v is not None:
            check_columns(v)
        return v

    @model_validator(mode="after")
    def _zip_lengths(self):
        from ..sweep.grid import parse_values

        lengths = {k: len(parse_values(v)) for k, v in self.zip.items()}
        if len(set(lengths.values())) > 1:
            raise ValueError("sweep.zip: the zipped keys must have the same number of "
                             "values, got " + ", ".join(f"{k}: {n}"
                                                        for k, n in lengths.items()))
        overlap = sorted(set(self.grid) & set(self.zip))
        if overlap:
            raise ValueError(f"{overlap[0]} is in both sweep.grid and sweep.zip; give it "
                             f"once")
        return self


class Config(_Section):
    """A whole ambctl config: a plant (explicit matrices or rotor geometry), weights, a
    controller, and optionally analysis, reduction, simulation and output settings."""

    name: str | None = Field(None, description="short name of the machine or case")
    description: str | None = None
    plant: PlantSection | None = None
    rotor: RotorSection | None = None
    analysis: Analysis | None = None
    reduce: Reduce | None = None
    weights: WeightsSection | None = None
    scaling: ScalingSpec | None = Field(
        None, description="scaling of the plant for a mixed-sensitivity design: none, "
                          "machine or {inputs, outputs}; default machine for weights "
                          "stated as requirements (weights.bandwidth_hz), none otherwise")
    controller: ControllerSection | None = None
    simulate: SimulateSection | None = None
    discretise: DiscretiseSection | None = None
    checks: ChecksSection | None = None
    sweep: SweepSection | None = Field(None, description="ambctl sweep: the keys to sweep "
                                                         "and the figures to report")
    output: OutputSection = OutputSection()
    _source: str = PrivateAttr("<config>")
    _overrides: tuple = PrivateAttr(())

    @property
    def source(self) -> str:
        """The file (or other source) the config was read from, for messages."""
        return self._source

    @property
    def overrides(self) -> tuple[str, ...]:
        """The ``--set key=value`` items applied when it was read, for messages."""
        return self._overrides

    @model_validator(mode="after")
    def _one_plant(self):
        if (self.plant is None) == (self.rotor is None):
            raise ValueError("expected exactly one of plant (matrices), rotor (geometry)")
        return self

    @property
    def kinds(self) -> tuple[str, ...]:
        """The controller types to design: the main one first, then those compared."""
        if self.controller is None:
            return ()
        return (self.controller.type,) + tuple(
            k for k in dict.fromkeys(self.controller.compare) if k != self.controller.type)
