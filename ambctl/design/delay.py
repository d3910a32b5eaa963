"""The DSP's sampling and computation delay in the design plant (``discretise.design_for_delay``).

A controller run on a DSP at the rate f_s = 1/T with d samples of computation delay acts
on the plant through the zero-order hold (a lag of about T/2: its phase is -ωT/2 exactly,
Franklin, Powell & Workman [1]_ §6.3.1) and the delay d·T, together about

    τ = (d + 1/2) T,   a phase lag of 360° · f · τ at f [Hz].

A continuous synthesis on the plant alone does not see this lag: on a rig at 10 kHz with
one sample of delay it is 42° at a 775 Hz bending mode, enough to turn the phase the
design relied on into an unstable sampled loop. With ``design_for_delay`` the design
plant is G(s) P(s), P(s) a Padé approximation of e^{-sτ} of order N (python-control's
``pade``, Golub & Van Loan's coefficients) on each input channel: the synthesis then
trades performance for the phase the DSP will cost.

The delay states belong to the plant: the controller designed has the same inputs
(the sensor errors) and outputs (the coil currents) as without them, and is closed on
the real plant (the reduced model without the Padé states, the full model, the sampled
loop with the real ZOH and delay) by every check.

A Padé approximant of order N is all-pass and matches the phase of e^{-jωτ} to within
1° up to ωτ = 0.60 (N = 1), 1.72 (N = 2), 3.08 (N = 3), 4.56 (N = 4) (computed from its
coefficients): at order 2 and τ = 150 µs (10 kHz, one sample of delay), to 1.8 kHz.

References
----------
.. [1] G. F. Franklin, J. D. Powell and M. L. Workman, Digital Control of Dynamic
   Systems, 3rd ed., 1998, §6.3.1 (the ZOH's delay of T/2) and §5.3 (Padé).
.. [2] G. H. Golub and C. F. Van Loan, Matrix Computations, 3rd ed., 1996, §11.3.1
   (the Padé coefficients python-control's ``pade`` uses).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..types import Plant

#: the modes of ``discretise.design_for_delay``
MODES = ("auto", True, False)


def delay_seconds(rate_hz: float, delay_samples: int) -> float:
    """The loop's delay a design should see: the ZOH's T/2 plus the computation delay.

    Parameters
    ----------
    rate_hz : float
        Sample rate 1/T [Hz].
    delay_samples : int
        Computation delay d [samples].

    Returns
    -------
    float
        τ = (d + 1/2) / rate_hz [s].
    """
    return (delay_samples + 0.5) / float(rate_hz)


def phase_lag_deg(f_hz, delay_s: float):
    """The phase lag of a pure delay at a frequency.

    Parameters
    ----------
    f_hz : float or array_like
        Frequency [Hz].
    delay_s : float
        Delay τ [s].

    Returns
    -------
    float or ndarray
        360 f τ [deg].
    """
    return 360.0 * np.asarray(f_hz, dtype=float) * float(delay_s)


@dataclass(frozen=True)
class DelayModel:
    """Whether (and how) a design plant carries the DSP's delay.

    Parameters
    ----------
    requested : str
        ``auto``, ``true`` or ``false``: what ``discretise.design_for_delay`` said.
    applied : bool
        Whether the synthesis plant carries the delay.
    reason : str
        Why it is applied or not.
    delay_s : float or None
        τ = (delay_samples + 1/2) / rate_hz [s].
    delay_samples : int or None
        The computation delay [samples].
    rate_hz : float or None
        The sample rate [Hz].
    pade_order : int or None
        The order N of the Padé approximation on each input channel.
    states : int
        States the delay adds to the plant (N per input).
    """

    requested: str
    applied: bool
    reason: str
    delay_s: float | None = None
    delay_samples: int | None = None
    rate_hz: float | None = None
    pade_order: int | None = None
    states: int = 0

    def as_dict(self) -> dict:
        """JSON-ready (design.json's ``design_for_delay``)."""
        return {"requested": self.requested, "applied": self.applied, "reason": self.reason,
                "delay_s": self.delay_s, "delay_samples": self.delay_samples,
                "rate_hz": self.rate_hz, "pade_order": self.pade_order,
                "states": self.states,
                "definition": "the synthesis plant is G(s) P(s), P a Padé approximation "
                              "of exp(-s delay_s) on each input, delay_s = (delay_samples "
                              "+ 1/2) / rate_hz (ZOH T/2 and the computation delay); the "
                              "controller stored is the one for the real plant (its "
                              "inputs and outputs are unchanged), and every check closes "
                              "it on the real plant"}


def requested_text(value) -> str:
    """``auto``, ``true`` or ``false`` for a config value.

    Parameters
    ----------
    value : bool or str
        ``discretise.design_for_delay``.

    Returns
    -------
    str
    """
    return value if isinstance(value, str) else ("true" if value else "false")


def pade_ss(delay_s: float, order: int):
    """A Padé approximation of e^{-sτ} as a state space (python-control ``pade``).

    Parameters
    ----------
    delay_s : float
        τ [s], > 0.
    order : int
        N ≥ 1 (numerator and denominator of degree N).

    Returns
    -------
    A, B, C, D : ndarray
        (N, N), (N, 1), (1, N), (1, 1); |P(jω)| = 1, P(0) = 1.
    """
    import control as ct

    num, den = ct.pade(float(delay_s), int(order))
    sys = ct.ss(ct.tf(num, den))
    return (np.asarray(sys.A, dtype=float), np.asarray(sys.B, dtype=float),
            np.asarray(sys.C, dtype=float), np.asarray(sys.D, dtype=float))


def with_input_delay(plant: Plant, delay_s: float, order: int) -> Plant:
    """The plant with a Padé delay on each input: G(s) P(s) I.

    With P = (Ad, Bd, Cd, Dd) on each of the m inputs (block diagonal), x_d its states:

        x' = A x + B (Cd x_d + Dd u),   x_d' = Ad x_d + Bd u,   y = Cy x.

    Parameters
    ----------
    plant : Plant
        The design plant (inputs u, sensors ``Cy``).
    delay_s : float
        τ [s].
    order : int
        The Padé order N.

    Returns
    -------
    Plant
        States [x; x_d] (``delay_<input>_<k>``), the same inputs and outputs; the
        second-order data dropped (the plant is no longer M, C, K).
    """
    import scipy.linalg as sla

    Ad1, Bd1, Cd1, Dd1 = pade_ss(delay_s, order)
    m = plant.n_inputs
    Ad = sla.block_diag(*([Ad1] * m))
    Bd = sla.block_diag(*([Bd1] * m))
    Cd = sla.block_diag(*([Cd1] * m))
    Dd = sla.block_diag(*([Dd1] * m))
    n, nd = plant.n_states, Ad.shape[0]
    A = np.block([[plant.A, plant.B @ Cd], [np.zeros((nd, n)), Ad]])
    B = np.vstack([plant.B @ Dd, Bd])
    Cy = None if plant.Cy is None else np.hstack([plant.Cy, np.zeros((plant.Cy.shape[0],
                                                                      nd))])
    states = tuple(plant.states) + tuple(f"delay_{u}_{k + 1}" for u in plant.inputs
                                         for k in range(Ad1.shape[0]))
    positions = (None if plant.state_positions is None else
                 np.concatenate([plant.state_positions, np.full(nd, np.nan)]))
    units = (tuple(plant.state_units) + ("",) * nd) if plant.state_units else ()
    return replace(plant, A=A, B=B, Cy=Cy, states=states, M=None, C=None, K=None, F=None,
                   state_positions=positions, state_units=units)


def delay_model(cfg, kind: str) -> DelayModel:
    """What ``discretise.design_for_delay`` means for one design of a config.

    ``auto`` is on for weights stated as requirements (``weights.bandwidth_hz``, ...:
    the same configs that get ``scaling: machine`` by default) and off for the explicit
    filters W1, W2, W3 (the papers' designs, whose controllers stay as published);
    ``true`` and ``false`` force it. It applies to the designs on a mixed-sensitivity
    plant (``hinf``, ``h2hinf``); the state feedbacks (``lqr``, ``lqr_rate``) and
    ``pid`` are designed without it, and a ``plant.generalized`` has no plant input to
    put it at.

    Parameters
    ----------
    cfg : Config
        A validated config.
    kind : str
        The controller type.

    Returns
    -------
    DelayModel
    """
    from .registry import GENERALIZED_PLANT, get
    from .weights import has_requirements

    d = cfg.discretise
    if d is None:
        return DelayModel("false", False, "no discretise: section (no DSP rate)")
    requested = requested_text(d.design_for_delay)
    if get(kind).designed_on != GENERALIZED_PLANT:
        return DelayModel(requested, False, f"{kind} is not designed on a mixed-sensitivity "
                                            f"plant: design_for_delay does not apply")
    if cfg.plant is not None and cfg.plant.generalized is not None:
        return DelayModel(requested, False, "plant.generalized: no plant input to put the "
                                            "delay at")
    if d.design_for_delay is False:
        return DelayModel(requested, False, "discretise.design_for_delay: false")
    if d.design_for_delay == "auto" and not (cfg.weights is not None
                                             and has_requirements(cfg.weights)):
        return DelayModel(requested, False, "auto: off for the explicit weights W1, W2, W3 "
                                            "(on for requirement weights)")
    order = d.delay_pade_order
    tau = delay_seconds(d.rate_hz, d.delay_samples)
    why = ("discretise.design_for_delay: true" if d.design_for_delay is True else
           "auto: on for requirement weights (weights.bandwidth_hz, ...)")
    return DelayModel(requested, True, why, delay_s=tau, delay_samples=d.delay_samples,
                      rate_hz=float(d.rate_hz), pade_order=order, states=0)
