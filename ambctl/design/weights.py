"""Weight matrices from their config forms, the augmented weight of the rate design, and
the mixed-sensitivity weights stated as requirements.

Requirements (``weights.bandwidth_hz``, ``sensitivity_peak``, ``steady_state_error``,
``max_current_a``, ``roll_off_hz``) become first-order weights on the scaled plant
(``ambctl.design.scaling``), each of the form of eq. 2.72 of Skogestad & Postlethwaite
[1]_ (§2.7.2 and §3.4.6 of the 1st ed.: performance and control-effort weights of a
mixed-sensitivity design), w(s) = (s/M + ω_B)/(s + ω_B A), |w(0)| = 1/A,
|w(j∞)| = 1/M:

- W1 on S: ω_B = 2π ``bandwidth_hz``, M = ``sensitivity_peak`` (default 2: S&P's
  "typically M = 2"), A = ``steady_state_error`` (default 1e-3). |S| < 1/|W1| asks for
  |S(0)| ≤ A, |S| ≤ M at high frequency, and a bandwidth of about ω_B: |W1(jω)| = 1 at
  ω = ω_B √((1 − A²)/(1 − 1/M²)) (1.15 ω_B for M = 2).
- W2 on KS, per input channel k: u_k = ``max_current_a`` / Du_k (the allowed
  high-frequency gain from a scaled reference to a scaled current; Du_k the input's
  scale, 1 without scaling), ω_r = 2π ``roll_off_hz`` (default 10 ``bandwidth_hz``):
  W2 = (1/u_k)(s + ε ω_r)/(s + ω_r), ε = ``EFFORT_LOW_FREQUENCY_RATIO`` (0.01): |KS| is
  not penalised below ε ω_r (|W2(0)| = ε/u_k), and held to about u_k above ω_r
  (|W2(j∞)| = 1/u_k, |W2(jω_r)| = |1 + jε|/(√2 u_k)). In the form above 1/M = 1/u_k,
  1/A = ε/u_k, ω_B = ε ω_r/u_k.

- W3 on T, from a multiplicative model error (``weights.model_error``): the true plant
  is G (I + Δ) or (I + Δ) G with |Δ(jω)| ≤ |W3(jω)|, which the loop survives if
  |T(jω)| < 1/|W3(jω)| at every frequency (S&P eq. 7.33). With r0 = ``relative``, the
  error at low frequency, f0 = ``from_hz``, above which it grows by 20 dB/decade, and
  r∞ = ``high_frequency`` (default 2), the weight is S&P's eq. 7.28,
  W3(s) = (τ s + r0)/((τ/r∞) s + 1), τ = r0/(2π f0): |W3(0)| = r0, |W3(j∞)| = r∞, a zero
  at 2π f0 and a pole at 2π f0 r∞/r0, |W3| = 1 near f0/r0 (the frequency above which the
  model may be 100 % wrong, where |T| must have fallen below 1). In the form above
  1/A = r0, 1/M = r∞, ω_B = 2π r∞ f0. T is a ratio of sensor signals, so W3 does not
  depend on the scaling.

In physical terms (with the machine scaling) the high-frequency requirement is
|K(jω)| ≲ ``max_current_a`` / (h0 g) [A/V] above ``roll_off_hz``: the controller commands
at most ``max_current_a`` for a displacement of one air gap h0 (g the sensor gain).

References
----------
.. [1] S. Skogestad and I. Postlethwaite, Multivariable Feedback Control: Analysis and
   Design, Wiley, 1996 (1st ed.), eq. 2.72 and §3.4.6; eqs. 7.28 and 7.33 (§7.4, §7.5:
   multiplicative uncertainty and robust stability) for W3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..types import Plant, Weights


def energy_weight(plant: Plant) -> np.ndarray:
    """Q = blockdiag(K, M): x'Qx is twice the potential plus kinetic energy [J].

    Parameters
    ----------
    plant : Plant
        A plant given in second-order form.

    Returns
    -------
    (2d, 2d) ndarray
        The energy weight on x = [q; q'].
    """
    if plant.M is None:
        raise ValueError("the energy weight needs a second-order plant (M and K)")
    return sla.block_diag(plant.K, plant.M)


def weight_matrix(spec, size: int, energy: np.ndarray | None = None,
                  positions: np.ndarray | None = None) -> np.ndarray:
    """Expand a weight given as ``energy``, a scalar, a diagonal list, a full matrix, or a
    diagonal scaled at rotor positions.

    Parameters
    ----------
    spec : str, float, sequence, or ScaledDiagonal
        The config form of the weight.
    size : int
        Dimension of the square weight.
    energy : ndarray, optional
        The matrix that ``"energy"`` stands for.
    positions : (size,) ndarray, optional
        Node position [m] of each state, for a scaled diagonal.

    Returns
    -------
    (size, size) ndarray
        The weight; its shape is not checked here (the config loader does that).
    """
    if hasattr(spec, "scale_at"):
        if positions is None:
            raise ValueError("scale_at needs a model whose states sit at rotor nodes")
        diag = np.full(size, float(spec.diagonal))
        for at, factor in spec.scale_at:
            hit = np.abs(np.nan_to_num(positions, nan=np.inf) - at) < 1e-6
            if not hit.any():
                raise ValueError(f"scale_at: no state of the model sits at {at:g} m")
            diag[hit] *= factor
        return np.diag(diag)
    if isinstance(spec, str):
        if spec != "energy" or energy is None:
            raise ValueError(f"weight {spec!r} is not available here")
        return np.array(energy, dtype=float)
    arr = np.array(spec, dtype=float)
    if arr.ndim == 0:
        return float(arr) * np.eye(size)
    if arr.ndim == 1:
        return np.diag(arr)
    return arr


def resolve_weights(spec, plant: Plant) -> Weights:
    """Weights for a plant from a validated ``weights:`` config section.

    Parameters
    ----------
    spec : ambctl.config.WeightsSection
        Q, R and (optionally) S in any of their config forms.
    plant : Plant
        The plant they weight.

    Returns
    -------
    Weights
    """
    energy = energy_weight(plant) if plant.M is not None else None
    Q = weight_matrix(spec.Q, plant.n_states, energy, plant.state_positions)
    R = weight_matrix(spec.R, plant.n_inputs)
    S = None if spec.S is None else weight_matrix(spec.S, plant.n_inputs)
    return Weights(Q=Q, R=R, S=S)


def augmented_weight(weights: Weights) -> np.ndarray:
    """The augmented state weight of Houlston et al. eq. (8).

    Parameters
    ----------
    weights : Weights
        Q (n, n) and R (m, m).

    Returns
    -------
    (m + n, m + n) ndarray
        Q_a = blockdiag(R, Q), on x_a = [u; x].
    """
    return sla.block_diag(weights.R, weights.Q)


# --------------------------------------------------------- mixed-sensitivity requirements

#: |W2(0)| / |W2(j∞)| of the control-effort weight from requirements
EFFORT_LOW_FREQUENCY_RATIO = 0.01
#: S&P's typical peak of |S| (§2.7.2: "typically M = 2")
DEFAULT_SENSITIVITY_PEAK = 2.0
#: the low-frequency |S| of the default W1 (integral-like action: 0.1 % steady-state error)
DEFAULT_STEADY_STATE_ERROR = 1e-3
#: roll_off_hz as a multiple of bandwidth_hz when not given
DEFAULT_ROLL_OFF_RATIO = 10.0

#: the requirement keys of weights:, for the weight each one states
REQUIREMENTS = {"bandwidth_hz": "W1", "sensitivity_peak": "W1", "steady_state_error": "W1",
                "max_current_a": "W2", "roll_off_hz": "W2"}


@dataclass(frozen=True)
class Filter:
    """A first-order weight w(s) = (hf_gain s + ω_B)/(s + ω_B/dc_gain), ω_B = 2π
    ``crossover_hz``; the form ``generalized.weight_tf`` reads (num and den None).

    Parameters
    ----------
    dc_gain, hf_gain : float
        |w(0)| and |w(j∞)| [-].
    crossover_hz : float
        ω_B / 2π [Hz].
    """

    dc_gain: float
    hf_gain: float
    crossover_hz: float
    num: tuple | None = None
    den: tuple | None = None


@dataclass(frozen=True)
class ResolvedWeights:
    """The mixed-sensitivity weights a design applies, and what they came from.

    Parameters
    ----------
    W1, W3 : Filter, WeightFilter or None
        On S and T, the same on every output channel.
    W2 : tuple of Filter or WeightFilter, or None
        On KS, one per input channel.
    form : str
        ``filters`` (W1, W2, W3 given) or ``requirements``.
    requirements : dict or None
        The requirements, with their defaults filled in.
    """

    W1: object
    W2: tuple | None
    W3: object
    form: str
    requirements: dict | None = None

    def as_dict(self) -> dict:
        """JSON-ready: each weight's num/den in s (highest power first) and its form."""
        from .generalized import weight_tf

        def one(spec, on):
            if spec is None:
                return None
            tf = weight_tf(spec)
            out = {"on": on, "num": np.ravel(tf.num[0][0]).tolist(),
                   "den": np.ravel(tf.den[0][0]).tolist()}
            if spec.num is None:
                out.update(dc_gain=spec.dc_gain, hf_gain=spec.hf_gain,
                           crossover_hz=spec.crossover_hz)
            return out

        w2 = None if self.W2 is None else [one(w, "KS") for w in self.W2]
        if w2 is not None and all(x == w2[0] for x in w2):
            w2 = w2[0]
        return {"form": self.form, "requirements": self.requirements,
                "applied_to": "the plant given to the synthesis (scaled as scaling says)",
                "definition": "w(s) = num(s)/den(s) on every channel (W2: per input "
                              "when a list)",
                "W1": one(self.W1, "S"), "W2": w2, "W3": one(self.W3, "T")}


#: the model error's default relative error at high frequency (S&P §7.4.1: r∞ "typically
#: 2 or larger")
DEFAULT_HIGH_FREQUENCY_ERROR = 2.0


def model_error_weight(*, relative: float, from_hz: float,
                       high_frequency: float = DEFAULT_HIGH_FREQUENCY_ERROR) -> Filter:
    """W3 on T from a multiplicative model error (the formula of the module docstring).

    Parameters
    ----------
    relative : float
        r0, the relative model error at low frequency [-], below ``high_frequency``.
    from_hz : float
        f0, the frequency above which the error grows by 20 dB/decade [Hz].
    high_frequency : float
        r∞, the relative error at high frequency [-] (default 2).

    Returns
    -------
    Filter
        W3(s) = (τ s + r0)/((τ/r∞) s + 1), τ = r0/(2π f0): dc_gain r0, hf_gain r∞,
        crossover_hz r∞ f0.

    Examples
    --------
    >>> w = model_error_weight(relative=0.1, from_hz=100.0)
    >>> (w.dc_gain, w.hf_gain, w.crossover_hz)
    (0.1, 2.0, 200.0)
    """
    r0, rinf, f0 = float(relative), float(high_frequency), float(from_hz)
    if not 0 < r0 < rinf:
        raise ValueError(f"the model error's relative ({r0:g}) must be positive and below "
                         f"high_frequency ({rinf:g})")
    return Filter(dc_gain=r0, hf_gain=rinf, crossover_hz=rinf * f0)


def has_requirements(spec) -> bool:
    """Whether a ``weights:`` section states any mixed-sensitivity requirement.

    Parameters
    ----------
    spec : WeightsSection
        The section.

    Returns
    -------
    bool
    """
    return any(getattr(spec, k, None) is not None for k in REQUIREMENTS)


def requirement_weights(*, bandwidth_hz: float, max_current_a: float,
                        input_scales, sensitivity_peak: float | None = None,
                        steady_state_error: float | None = None,
                        roll_off_hz: float | None = None) -> tuple[Filter, tuple]:
    """W1 and W2 from requirements (the formulas of the module docstring).

    Parameters
    ----------
    bandwidth_hz : float
        Closed-loop bandwidth ω_B / 2π [Hz].
    max_current_a : float
        High-frequency control current per unit of scaled reference [A].
    input_scales : (m,) array_like
        Du of each input [A] (ones without scaling).
    sensitivity_peak : float, optional
        M, the allowed peak of |S| [-], > 1; default 2.
    steady_state_error : float, optional
        A, |S(0)| [-], < 1; default 1e-3.
    roll_off_hz : float, optional
        ω_r / 2π [Hz]; default 10 ``bandwidth_hz``.

    Returns
    -------
    W1 : Filter
    W2 : tuple of Filter
        One per input.
    """
    M = DEFAULT_SENSITIVITY_PEAK if sensitivity_peak is None else float(sensitivity_peak)
    A = DEFAULT_STEADY_STATE_ERROR if steady_state_error is None else float(steady_state_error)
    f_r = DEFAULT_ROLL_OFF_RATIO * bandwidth_hz if roll_off_hz is None else float(roll_off_hz)
    W1 = Filter(dc_gain=1.0 / A, hf_gain=1.0 / M, crossover_hz=float(bandwidth_hz))
    eps = EFFORT_LOW_FREQUENCY_RATIO
    W2 = tuple(Filter(dc_gain=eps / u, hf_gain=1.0 / u, crossover_hz=eps * f_r / u)
               for u in (max_current_a / np.asarray(input_scales, dtype=float)))
    return W1, W2


def resolve_filters(spec, scaling) -> ResolvedWeights:
    """The mixed-sensitivity weights of a validated ``weights:`` section.

    Parameters
    ----------
    spec : WeightsSection
        W1, W2, W3 (filters), or the requirements (``bandwidth_hz``, ...; W3 may be added).
    scaling : ambctl.design.scaling.Scaling
        The plant's scaling (its input scales set W2's level).

    Returns
    -------
    ResolvedWeights
    """
    W3, error = spec.W3, getattr(spec, "model_error", None)
    me = None
    if error is not None:
        me = {"relative": error.relative, "from_hz": error.from_hz,
              "high_frequency": error.high_frequency,
              "formula": "W3 = (tau s + relative)/((tau/high_frequency) s + 1), "
                         "tau = relative/(2 pi from_hz); robust stability: |T| < 1/|W3|"}
        W3 = model_error_weight(relative=error.relative, from_hz=error.from_hz,
                                high_frequency=error.high_frequency)
    if not has_requirements(spec):
        m = len(scaling.inputs)
        return ResolvedWeights(W1=spec.W1, W2=None if spec.W2 is None else (spec.W2,) * m,
                               W3=W3, form="filters",
                               requirements=None if me is None else {"model_error": me})
    req = {"bandwidth_hz": spec.bandwidth_hz, "max_current_a": spec.max_current_a,
           "sensitivity_peak": spec.sensitivity_peak or DEFAULT_SENSITIVITY_PEAK,
           "steady_state_error": spec.steady_state_error or DEFAULT_STEADY_STATE_ERROR,
           "roll_off_hz": spec.roll_off_hz or DEFAULT_ROLL_OFF_RATIO * spec.bandwidth_hz,
           "effort_low_frequency_ratio": EFFORT_LOW_FREQUENCY_RATIO}
    if me is not None:
        req["model_error"] = me
    W1, W2 = requirement_weights(bandwidth_hz=spec.bandwidth_hz,
                                 max_current_a=spec.max_current_a,
                                 input_scales=scaling.input_scales,
                                 sensitivity_peak=req["sensitivity_peak"],
                                 steady_state_error=req["steady_state_error"],
                                 roll_off_hz=req["roll_off_hz"])
    return ResolvedWeights(W1=W1, W2=W2, W3=W3, form="requirements", requirements=req)
