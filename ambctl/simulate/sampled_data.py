"""The sampled-data closed loop in time: the full plant exact between samples, the discrete
controller with its delay, and amplifier current and slew limits.

The loop is the one ``ambctl.discretise.sampled_loop`` checks. The plant
x' = A x + B u + E w, with w' = S w from an optional ``Disturbance``, is propagated exactly
over each sample with the input held (ZOH): the exosystem is part of the plant state, so
Φ and Γ come from one matrix exponential of [[A, E, B], [0, S, 0], [0, 0, 0]] T
(``zoh_plant``). Once per sample the controller, with its computation delay
(``DiscreteController.with_delay()``), reads its measurement

    e[k] = measurement_sign · (C x[k] + D u[k]) + noise[k]

and commands u_cmd[k]; each limited input passes its amplifier (``amplifier.py``), and
the applied u[k] is held until the next sample. The controller runs on its measurements,
as an implementation does: it does not know that its command was clipped (no
anti-windup). A controller feedthrough together with D ≠ 0 would make each sample an
implicit equation through the amplifier; it is refused (give the controller a delay
sample, as a DSP has).

How it is computed
------------------
Write the loop as z[k+1] = A_cl z[k] + B_δ δ[k] + B_n noise[k] with z = [x; w; x_K],
A_cl the sampled loop's matrix and δ = u - u_cmd what the amplifiers take away. The loop
is linear in (z0, noise, δ), and δ is zero except where a limit acts. ``sampled_system``
diagonalises A_cl once (balanced, complex eigenvectors; conjugate modes kept once and
doubled; the same decomposition gives the loop's poles), so that a stretch of L samples
without noise or active limits is z[k + j] = Re(W diag(μ)^j ζ[k]): any output C z of it
is Re((C W ⊙ ζ[k]) (μ^j)ᵀ), one matrix product with the precomputed powers μ^j, and no
state is stored for it. ``simulate_sampled``

1. computes the loop's response to the noise (one first-order recurrence per mode,
   ``scipy.signal.lfilter``) for the whole horizon, when there is noise;
2. walks the horizon: a stretch that the amplifiers pass unchanged (checked on its
   commands, one product with the powers and one vectorised test; at the start and
   after a window the first ``PROBE`` samples are tried one by one first, on their own
   PROBE commands, and the stretch's are computed only once those have passed) is
   accepted whole. Before each stretch a bound on the free response is tried (``_Bound``: with
   every |μ| ≤ 1 the commands from ζ[k] on are at most Σ|Cu_i ζ_i| and their changes at
   most Σ|Cu_i ζ_i| |μ_i - 1|); once it is within the limits (by ``BOUND_MARGIN``, far
   above the commands' rounding), no stretch after it is checked: the checks would all
   pass. At a sample where a limit acts, a window of up to ``STEP_WINDOW`` samples is
   stepped sample by sample on the m commands alone, in Python floats: the window's free
   commands are one product (or the failed stretch's own), and each δ[k] adds its
   response to the commands after it, δ[k] times the commands' Markov parameters
   Re(Cu W diag(μ)^l W⁻¹ B_δ) (``ModalForm.markov``, one axpy). Once ``RESTART_SPAN``
   samples in a row have passed, the modal state over the window is kept in blocks of
   ``WINDOW_BLOCK`` samples (the block starts, carried by μ^WINDOW_BLOCK plus one
   product of the δ's with the blocks' end responses); a window that ends still limited
   is followed by the next;
3. evaluates each output in one product per stretch and per window (a window's from
   its block starts and δ's, ``_WindowRows``: the system's own output matrices for it
   are built once, in ``SampledSystem``).

With backup bearings (``contacts``) the loop is piecewise linear: the walk above runs
while no bearing is touched, and from the sample before a touch the loop steps sample by
sample with each contact mode propagated exactly over sub-steps (``contact.py``, where
the model and its error bound are), back to the walk once the contacts have let go. A
run that touches nothing is the linear run, bit for bit.

The result equals the sample-by-sample recurrence to rounding: each sample is the same
linear map, only evaluated in the eigenvector basis. The rounding is relative to the
norm of the whole (balanced) state and grows with the eigenvector matrix's condition
number cond(W) and, through the eigenvalues' own rounding, with the number of samples:
about (100 + N) cond(W) eps of the state's scale. A signal much smaller than the rest of
the state (Houlston example 2's forces, 3e-4 N beside velocities of 10 m/s) therefore
carries a larger relative error than the dense recurrence gives it (1e-8 of its own
peak there, against 3e-12 for the measured states). Above ``MODAL_CONDITION_LIMIT`` (a
defective or nearly defective loop, e.g. a delay chain the plant does not close) the
dense recurrence (Φ, Γ and the controller, sample by sample, as a DSP runs it) is used
instead; it is 15-50 times slower (``benchmarks/bench_simulate.py``).

Cost: the unlimited run is a few products over the horizon (on Houlston example 2's full
model, 8 001 samples and 28 output rows, ~6 ms, two thirds of it the outputs' product);
a sample stepped near the limits costs ~0.6 µs of Python (the amplifier in floats, and
at a limited sample one axpy of the m commands, about half of it; the applied input,
δ and flags are written through memoryviews, no Python object per sample), and each
window ~0.1 ms of numpy calls to keep its modal state by block (the block starts by a
log2 scan, ``_window``). On the benchmark's systems a limited run costs 1.2-1.4 times
the unlimited one in CPU time (Houlston's ``aggressive`` amplifier, ~960 samples stepped
in 5 windows: 1.37; ``benchmarks/bench_simulate.py``, ``benchmarks/results/simulate.json``).

References
----------
.. [1] K. J. Åström and B. Wittenmark, Computer-Controlled Systems, 3rd ed., 1997, ch. 2
   (sampling a state-space system with a ZOH; computational delay).
.. [2] C. Moler and C. Van Loan, Nineteen dubious ways to compute the exponential of a
   matrix, twenty-five years later, SIAM Review 45(1), 2003 (the eigenvector method and
   its dependence on the condition of the eigenvectors).
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from scipy.linalg.blas import daxpy
from scipy.signal import lfilter

from ..errors import AmbctlError, SimulationError
from ..types import Disturbance, _freeze
from .amplifier import (AmplifierLimits, amplifier_limits, amplifier_step, least_allowance,
                        passes_from, stack_limits, voltage_demands)
from .contact import (CHECK_POINTS, ContactRecord, _Modes, _Record, check_contacts,
                      _contact_stretch, _first_contact, substeps_for)

#: Above this condition number of the (balanced) closed-loop eigenvectors the modal
#: propagation would lose more than half of the 16 digits; the dense recurrence is used.
MODAL_CONDITION_LIMIT = 1e8

#: Samples per block of precomputed eigenvalue powers μ^j (j = 0 ... CHUNK).
CHUNK = 1024

#: After a limited sample the walk goes on sample by sample until RESTART_SPAN samples in
#: a row have passed the amplifiers; then it tries a stretch of CHUNK samples again (a
#: stretch that fails early costs one product of its commands, no states).
RESTART_SPAN = 8

#: Samples of the short first test of a stretch at the start and after a window, where a
#: limit often acts within a few samples (the whole stretch's test costs ~10 times more).
PROBE = 32

#: Samples per window stepped near the limits (at most CHUNK): each limited sample adds
#: its δ's response to the rest of the window's commands (one product of that length),
#: and the modal state over the window is kept by block at its end (``WINDOW_BLOCK``).
STEP_WINDOW = 256

#: The modal state over a stepped window is kept in blocks of WINDOW_BLOCK samples: each
#: block's start, carried to the next by μ^WINDOW_BLOCK plus its δ's response at its end
#: (``ModalForm.block_end``); inside a block the state and the outputs come from the start
#: and the δ's (``ModalForm.block_response``) where they are needed.
WINDOW_BLOCK = 8

#: Subnormal numbers make floating-point arithmetic ~100 times slower on x86, and a fast
#: mode (|μ| ~ 1e-3: a delay state, a fast controller pole) reaches them in a few hundred
#: samples. So powers μ^j below POWER_FLOOR (relative to μ^0 = 1) and modal amplitudes
#: below SUBNORMAL_GUARD (checked every FLUSH_EVERY samples when stepping one by one) are
#: set to zero, and poles |μ| < ZERO_POLE (a pole at z = 0, as computed) are zero; each
#: product of the kept numbers stays above 1e-300. None of these changes a result by
#: more than 1e-18 of its scale, below the rounding of one sample.
POWER_FLOOR = 1e-150
SUBNORMAL_GUARD = 1e-150
ZERO_POLE = 1e-18
FLUSH_EVERY = 8

#: Relative margin of the bound that ends the checks of the stretches (``_Bound``): the
#: rounding of a computed command, about (CHUNK + 2 nh) eps of its bound (the powers' and
#: the product's), is below 1e-9 of it for any loop of fewer than 10^6 modes.
BOUND_MARGIN = 1e-9

PROPAGATIONS = ("auto", "modal", "dense")


@dataclass(frozen=True)
class ModalForm:
    """The sampled closed loop in its eigenvector basis: z = Re(from_modal @ ζ).

    Real eigenvalues are kept with their (real) eigenvector; of each conjugate pair the
    one with positive imaginary part is kept and its eigenvector doubled, so that the
    real part of the sum reconstructs the real state.

    Parameters
    ----------
    eigenvalues : (nh,) ndarray of complex
        The kept closed-loop poles μ.
    to_modal : (nh, nz) ndarray of complex
        ζ = to_modal @ z (rows of W⁻¹).
    from_modal : (nz, nh) ndarray of complex
        z = Re(from_modal @ ζ).
    condition : float
        2-norm condition number of the eigenvector matrix of the balanced A_cl (unit
        columns); the rounding of the propagation is about condition · eps.
    powers : (CHUNK + 1, nh) ndarray of complex
        μ^j for j = 0 ... CHUNK.
    command : (m, nh) ndarray of complex
        u_cmd = Re(command @ ζ) (+ the controller's noise feedthrough).
    input_delta : (nh, m) ndarray of complex
        How δ = u - u_cmd enters ζ[k+1].
    input_noise : (nh, p) ndarray of complex
        How the measurement noise enters ζ[k+1].
    markov : (STEP_WINDOW, m, m) ndarray
        The commands' Markov parameters Re(command diag(μ^l) input_delta), l = 0 ...
        STEP_WINDOW - 1: what a δ = u - u_cmd at sample k adds to u_cmd[k + 1 + l].
    block_response : (m, b, b + 1, nh) ndarray of complex
        b = WINDOW_BLOCK: at [c, i, r], μ^(r-1-i) input_delta[:, c] for i < r (zero
        otherwise), what a unit δ_c at sample i of a block adds to ζ at its sample r.
    markov_by_input : (m, STEP_WINDOW m) ndarray
        ``markov`` in the layout the stepping loop reads: row c is markov[:, :, c]
        flattened, l major (what a δ_c adds to the (STEP_WINDOW, m) commands after it).
    block_end : (m, b, 2 nh) ndarray
        block_response[:, :, b] as real numbers (real and imaginary parts interleaved):
        what each δ of a block adds to ζ at the block's end.
    bound_gains : (nh, 2) ndarray
        Columns 1 and |μ - 1|: the free response's bound on the commands and on their
        changes (``_Bound``).
    growth : float
        max(1, max |μ|).
    """

    eigenvalues: np.ndarray
    to_modal: np.ndarray
    from_modal: np.ndarray
    condition: float
    powers: np.ndarray
    command: np.ndarray
    input_delta: np.ndarray
    input_noise: np.ndarray
    markov: np.ndarray
    block_response: np.ndarray
    markov_by_input: np.ndarray | None = None
    block_end: np.ndarray | None = None
    bound_gains: np.ndarray | None = None
    growth: float | None = None

    def __post_init__(self):
        m, b = self.markov.shape[2], self.block_response.shape[1]
        if self.markov_by_input is None:
            object.__setattr__(self, "markov_by_input", np.ascontiguousarray(
                np.moveaxis(np.asarray(self.markov), 2, 0)).reshape(m, -1))
        if self.bound_gains is None:
            gains = np.ones((self.eigenvalues.size, 2))
            gains[:, 1] = np.abs(np.asarray(self.eigenvalues) - 1.0)
            object.__setattr__(self, "bound_gains", gains)
        if self.growth is None:
            object.__setattr__(self, "growth", max(1.0, float(
                np.abs(self.eigenvalues).max(initial=0.0))))
        if self.block_end is None:
            end = np.ascontiguousarray(np.asarray(self.block_response)[:, :, b])
            object.__setattr__(self, "block_end",
                               end.view(float).reshape(m, b, 2 * end.shape[-1]))
        _freeze(self)


@dataclass(frozen=True)
class SampledSystem:
    """A sampled-data loop prepared for ``simulate_sampled``: z = [x; w; x_K].

    Parameters
    ----------
    loop : SampledLoop
        The sampled loop (``discretise.sampled_loop``) of the plant with the exosystem
        appended to its state; its poles include the exosystem's e^{λ(S) T}.
    n_states : int
        Plant states n.
    n_exo : int
        Exosystem states nw (0 without a disturbance).
    measurement_sign : float
        The controller reads measurement_sign · y (+ noise).
    input_delta : (nz, m) ndarray
        B_δ: how δ = u - u_cmd enters z[k+1].
    input_noise : (nz, p) ndarray
        B_n: how the measurement noise enters z[k+1].
    command : (m, nz) ndarray
        u_cmd[k] = command @ z[k] + command_noise @ noise[k] [input unit].
    command_noise : (m, p) ndarray
        The controller's feedthrough of its measurement (zero with a delay).
    outputs : dict of str to tuple of ndarray
        Extra outputs, each (C_out (q, n), D_out (q, m)): C_out x + D_out u.
    output_units : dict of str to str
        Unit of each extra output ('' where not given).
    disturbance : Disturbance or None
        The exosystem, as given.
    propagation : str
        ``modal`` or ``dense``: what ``simulate_sampled`` uses.
    modal : ModalForm or None
        The eigenvector basis (None when ``propagation`` is ``dense`` and it was not
        computed).
    inputs : tuple of str
        Names of the m plant inputs (the controller's outputs).
    measured : tuple of str
        Names of the p measurements (the controller's inputs).
    contacts : tuple of BackupBearing
        The backup bearings as contacts (``contact.py``); empty for the linear loop.
    A_continuous : (n + nw, n + nw) ndarray
        The continuous plant with its exosystem, [[A, E], [0, S]] (for the contact modes).
    B_continuous : (n + nw, m) ndarray
        Its input matrix [B; 0].
    window_outputs : object
        The output rows' matrices over a stepped window (``_WindowRows``), built here.
    """

    loop: object
    n_states: int
    n_exo: int
    measurement_sign: float
    input_delta: np.ndarray
    input_noise: np.ndarray
    command: np.ndarray
    command_noise: np.ndarray
    outputs: dict
    output_units: dict
    disturbance: Disturbance | None
    propagation: str
    modal: ModalForm | None
    inputs: tuple[str, ...]
    measured: tuple[str, ...]
    contacts: tuple = ()
    A_continuous: np.ndarray | None = None
    B_continuous: np.ndarray | None = None
    window_outputs: object = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        _freeze(self)
        object.__setattr__(self, "outputs", {k: tuple(_frozen(M) for M in v)
                                             for k, v in self.outputs.items()})
        if self.window_outputs is None and self.modal is not None:
            Cm = _output_rows(self) @ self.modal.from_modal
            object.__setattr__(self, "window_outputs", _WindowRows(self.modal, Cm, every=True))

    @property
    def dt(self) -> float:
        """Sample time T [s]."""
        return self.loop.dt

    @property
    def condition(self) -> float:
        """Condition number of the closed-loop eigenvectors (NaN if not computed)."""
        return float("nan") if self.modal is None else self.modal.condition

    @property
    def n_inputs(self) -> int:
        """Plant inputs m."""
        return self.input_delta.shape[1]

    @property
    def n_measurements(self) -> int:
        """Measurements p."""
        return self.input_noise.shape[1]

    @property
    def n_controller(self) -> int:
        """Controller states with the delay states."""
        return self.loop.controller.A.shape[0]


@dataclass(frozen=True)
class SampledSimResult:
    """A sampled-data simulation: each signal at the N + 1 samples t = kT, k = 0 ... N.

    The input u[k] is the value held over [kT, (k + 1)T).

    Parameters
    ----------
    t : (N + 1,) ndarray
        Sample times [s].
    dt : float
        Sample time T [s].
    y : (p, N + 1) ndarray
        The measured plant outputs C x + D u, before the sign and the noise (sensor
        signals [V] for output feedback, the projected states for state feedback).
    measurements : (p, N + 1) ndarray
        What the controller read: measurement_sign · y + noise.
    u_command : (m, N + 1) ndarray
        The controller's commands [input unit].
    u_applied : (m, N + 1) ndarray
        The inputs after the amplifiers [input unit] (the command where unlimited).
    rate : (m, N + 1) ndarray
        Applied input rate (u[k] - u[k-1])/T [input unit / s], u[-1] = ``u_initial``.
    voltage : (m, N + 1) ndarray
        Voltage demand of each limited axis, L |Δic|/T + R (i0 + peak |ic|) [V]
        (``amplifier.voltage_demand``); NaN for inputs without an amplifier.
    current_limited : (m, N + 1) ndarray of bool
        Where the current limit clipped the command.
    slew_limited : (m, N + 1) ndarray of bool
        Where the slew limit stopped the current short of the (clipped) command.
    outputs : dict of str to ndarray
        Each extra output (q, N + 1), C_out x + D_out u.
    x_end : (n,) ndarray
        Plant state at the last sample.
    controller_end : (nk,) ndarray
        Controller state (with the delay states) at the last sample.
    amplifiers : tuple of (Amplifier or None)
        The amplifier of each input, as given.
    inputs : tuple of str
        Names of the m inputs.
    measured : tuple of str
        Names of the p measurements.
    propagation : str
        ``modal`` or ``dense``.
    contact : ContactRecord or None
        What the backup bearings did (``contact.py``): time in contact, force and
        penetration per sample, and each contact's start and end; None when the system
        has no contacts.
    """

    t: np.ndarray
    dt: float
    y: np.ndarray
    measurements: np.ndarray
    u_command: np.ndarray
    u_applied: np.ndarray
    rate: np.ndarray
    voltage: np.ndarray
    current_limited: np.ndarray
    slew_limited: np.ndarray
    outputs: dict = field(default_factory=dict)
    x_end: np.ndarray | None = None
    controller_end: np.ndarray | None = None
    amplifiers: tuple = ()
    inputs: tuple[str, ...] = ()
    measured: tuple[str, ...] = ()
    propagation: str = "modal"
    contact: ContactRecord | None = None

    def __post_init__(self):
        _freeze(self)
        object.__setattr__(self, "outputs", {k: _frozen(v) for k, v in self.outputs.items()})

    @property
    def peak_u(self) -> np.ndarray:
        """max |u_applied| of each input [input unit]."""
        return np.abs(self.u_applied).max(axis=1)

    @property
    def peak_rate(self) -> np.ndarray:
        """max |rate| of each input [input unit / s]."""
        return np.abs(self.rate).max(axis=1)

    @property
    def peak_voltage(self) -> np.ndarray:
        """Largest voltage demand of each input [V]; NaN without an amplifier."""
        return np.array([np.nan if a is None else float(v.max())
                         for a, v in zip(self.amplifiers, self.voltage)])

    @property
    def current_limit_time(self) -> np.ndarray:
        """Time [s] each input spent at its current limit (samples clipped times T)."""
        return self.current_limited.sum(axis=1) * self.dt

    @property
    def slew_limit_time(self) -> np.ndarray:
        """Time [s] each input spent slew-limited (samples times T)."""
        return self.slew_limited.sum(axis=1) * self.dt

    def summary(self) -> dict:
        """Peak values and limit times per input, for reports.

        Returns
        -------
        dict of str to dict
            Per input name: ``peak_u``, ``peak_rate``, ``peak_voltage`` (None without an
            amplifier), ``current_limit_time_s``, ``slew_limit_time_s``.
        """
        out = {}
        for i, name in enumerate(self.inputs):
            v = self.peak_voltage[i]
            out[name] = {"peak_u": float(self.peak_u[i]),
                         "peak_rate": float(self.peak_rate[i]),
                         "peak_voltage": None if np.isnan(v) else float(v),
                         "current_limit_time_s": float(self.current_limit_time[i]),
                         "slew_limit_time_s": float(self.slew_limit_time[i])}
        return out


def _frozen(a) -> np.ndarray:
    arr = np.array(a)
    arr.setflags(write=False)
    return arr


def _matrix(value, shape, what: str) -> np.ndarray:
    M = np.asarray(value, dtype=float)
    if M.size == 0 and 0 in shape:
        return np.zeros(shape)
    if M.ndim == 1 and len(shape) == 2 and shape[0] == 1:
        M = M[None, :]
    if M.shape != shape:
        raise SimulationError(f"{what}: expected shape {shape}, got {M.shape}")
    if not np.all(np.isfinite(M)):
        raise SimulationError(f"{what}: has non-finite entries")
    return M


def sampled_system(A, B, C, controller, *, D=None, measurement_sign: float = 1.0,
                   disturbance: Disturbance | None = None, outputs=None,
                   output_units=None, propagation: str = "auto",
                   contacts=None) -> SampledSystem:
    """Prepare a sampled-data loop for simulation: exact ZOH plant and its modal form.

    Parameters
    ----------
    A : (n, n) array_like
        Plant state matrix [1/s] (the full model).
    B : (n, m) array_like
        Plant input matrix [state unit / (s · input unit)].
    C : (p, n) array_like
        What the controller measures: the sensors Cy (output feedback, sign -1) or the
        projection x_r = P x (state feedback, sign +1), as for ``sampled_loop``.
    controller : DiscreteController
        The controller; ``with_delay()`` is what runs.
    D : (p, m) array_like, optional
        Feedthrough of the measurement (zero if not given); only with a controller that
        has no feedthrough (a delay of at least one sample).
    measurement_sign : float
        +1 or -1: the controller reads measurement_sign · (C x + D u) + noise.
    disturbance : Disturbance, optional
        An exosystem w' = S w entering x' = A x + B u + E w, propagated exactly.
    outputs : dict of str to tuple (C_out, D_out) or array_like C_out, optional
        Extra outputs C_out x + D_out u, C_out (q, n) and D_out (q, m) (zero when only
        C_out is given; a tuple is always the pair), e.g. displacements and forces at the bearings
        (``bearing_outputs``).
    output_units : dict of str to str, optional
        Unit of each extra output, for reports.
    propagation : str
        ``auto`` (modal unless its eigenvectors' condition number exceeds
        ``MODAL_CONDITION_LIMIT``), ``modal`` (an error if it does) or ``dense``:
        how the stretches without contact are propagated.
    contacts : sequence of BackupBearing, optional
        Backup bearings, each a one-sided spring and damper acting beyond its clearance
        (``contact.py``); the loop is linear without them.

    Returns
    -------
    SampledSystem
        The loop's matrices and, unless dense, its eigenvector basis.

    Raises
    ------
    SimulationError
        Inconsistent shapes, non-finite values, an algebraic loop (controller
        feedthrough with D ≠ 0), an unknown ``propagation``, ``modal`` on an
        ill-conditioned loop, or a contact that does not fit the plant
        (``contact.check_contacts``).
    """
    from ..discretise.sampled import loop_matrix, loop_with_poles, zoh_plant

    if propagation not in PROPAGATIONS:
        raise SimulationError(f"sampled_system: unknown propagation {propagation!r}; valid: "
                              f"{', '.join(PROPAGATIONS)}")
    if measurement_sign not in (1, -1):
        raise SimulationError(f"sampled_system: measurement_sign: expected +1 or -1, got "
                              f"{measurement_sign!r}")
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    A = _matrix(A, (n, n), "sampled_system: A")
    B = np.atleast_2d(np.asarray(B, dtype=float))
    m = B.shape[1]
    B = _matrix(B, (n, m), "sampled_system: B")
    C = np.atleast_2d(np.asarray(C, dtype=float))
    p = C.shape[0]
    C = _matrix(C, (p, n), "sampled_system: C")
    D = np.zeros((p, m)) if D is None else _matrix(D, (p, m), "sampled_system: D")
    if disturbance is None:
        nw, Aa, Ba, Ca = 0, A, B, C
    else:
        S = np.atleast_2d(np.asarray(disturbance.S, dtype=float))
        nw = S.shape[0]
        S = _matrix(S, (nw, nw), "sampled_system: disturbance.S")
        E = np.asarray(disturbance.E, dtype=float)
        E = _matrix(E.reshape(n, nw) if E.size == n * nw else E, (n, nw),
                    "sampled_system: disturbance.E")
        _matrix(np.ravel(disturbance.w0), (nw,), "sampled_system: disturbance.w0")
        Aa = np.block([[A, E], [np.zeros((nw, n)), S]])
        Ba = np.vstack([B, np.zeros((nw, m))])
        Ca = np.hstack([C, np.zeros((p, nw))])
    extra, units = {}, dict(output_units or {})
    for name, value in (outputs or {}).items():
        Co, Do = value if isinstance(value, tuple) else (value, None)
        Co = np.atleast_2d(np.asarray(Co, dtype=float))
        Co = _matrix(Co, (Co.shape[0], n), f"sampled_system: outputs[{name!r}] C_out")
        Do = (np.zeros((Co.shape[0], m)) if Do is None else
              _matrix(Do, (Co.shape[0], m), f"sampled_system: outputs[{name!r}] D_out"))
        extra[name] = (Co, Do)
        units.setdefault(name, "")
    contacts = check_contacts(contacts, n)
    try:
        P = zoh_plant(Aa, Ba, Ca, D, dt=controller.dt)
        K = controller.with_delay()
        Acl = loop_matrix(P, K, measurement_sign=measurement_sign)
    except AmbctlError as exc:
        raise SimulationError(f"sampled_system: {exc}") from exc
    if np.any(K.D) and np.any(D):
        raise SimulationError("sampled_system: the controller has a feedthrough (no delay) "
                              "and the measurement has D ≠ 0: each sample would be an "
                              "implicit equation through the amplifiers; give the "
                              "controller a delay sample or set D = 0")
    sgn = float(measurement_sign)
    # z = [xa; xk]; u_app = u_cmd + δ. With K.D = 0 or D = 0 (one of the two products
    # below vanishes): u_cmd = sgn K.D Ca xa + K.C xk + K.D n,
    # e = sgn (Ca xa + D u_app) + n.
    Bd = np.vstack([P.B, sgn * K.B @ D])
    Bn = np.vstack([P.B @ K.D, K.B])
    Cu = np.hstack([sgn * K.D @ Ca, K.C])
    modal = None
    if propagation == "dense":
        poles = np.linalg.eigvals(Acl)
    else:                                  # one eigen-decomposition: poles and modes
        poles, modal = _modal_form(Acl, Bd, Bn, Cu)
        if not modal.condition <= MODAL_CONDITION_LIMIT:
            if propagation == "modal":
                raise SimulationError(
                    f"sampled_system: the closed loop's eigenvectors have condition number "
                    f"{modal.condition:.3g} (above {MODAL_CONDITION_LIMIT:.0e}); use "
                    "propagation 'dense' or 'auto'")
            modal = None
    loop = loop_with_poles(Acl, P, K, poles, measurement_sign=sgn)
    return SampledSystem(
        loop=loop, n_states=n, n_exo=nw, measurement_sign=sgn, input_delta=Bd,
        input_noise=Bn, command=Cu, command_noise=np.array(K.D), outputs=extra,
        output_units=units, disturbance=disturbance,
        propagation="dense" if modal is None else "modal", modal=modal,
        inputs=tuple(controller.outputs), measured=tuple(controller.inputs),
        contacts=contacts, A_continuous=Aa, B_continuous=Ba)


def _modal_form(Acl, Bd, Bn, Cu):
    """The eigenvector basis of A_cl, balanced first (exact power-of-2 scaling): its
    eigenvalues (all nz, the loop's poles) and the ``ModalForm``."""
    nz = Acl.shape[0]
    Ab, (s, _) = sla.matrix_balance(Acl, permute=False, separate=True)
    mu, Wb = np.linalg.eig(Ab)
    poles = mu.copy()
    with np.errstate(all="ignore"):
        cond = float(np.linalg.cond(Wb)) if nz else 1.0
    if not np.isfinite(cond):
        cond = float("inf")
    real = mu.imag == 0
    upper = mu.imag > 0
    keep = real | upper
    # LAPACK returns each conjugate pair together, the positive imaginary part first and
    # the eigenvectors exactly conjugate: the pair is represented by its first member.
    partner = np.flatnonzero(upper) + 1
    if (partner.size and (partner.max() >= nz or np.any(mu[partner] != np.conj(mu[upper]))
                          )) or np.count_nonzero(real) + 2 * partner.size != nz:
        cond = float("inf")
    if not np.isfinite(cond):
        m = Bd.shape[1]
        return poles, ModalForm(
            np.zeros(0, complex), np.zeros((0, nz), complex), np.zeros((nz, 0), complex),
            cond, np.zeros((CHUNK + 1, 0), complex), np.zeros((Cu.shape[0], 0), complex),
            np.zeros((0, m), complex), np.zeros((0, Bn.shape[1]), complex),
            np.zeros((STEP_WINDOW, Cu.shape[0], m)),
            np.zeros((m, WINDOW_BLOCK, WINDOW_BLOCK + 1, 0), complex))
    Winv = np.linalg.inv(Wb)
    weight = np.where(real[keep], 1.0, 2.0)
    to_modal = Winv[keep] / s[None, :]
    from_modal = (s[:, None] * Wb[:, keep]) * weight[None, :]
    mu = np.where(np.abs(mu[keep]) < ZERO_POLE, 0.0, mu[keep])
    powers = np.empty((CHUNK + 1, mu.size), complex)
    powers[0] = 1.0
    powers[1:] = mu
    with np.errstate(under="ignore"):
        np.cumprod(powers, axis=0, out=powers)
    powers[np.abs(powers) < POWER_FLOOR] = 0.0
    command, input_delta = _flushed(Cu @ from_modal), _flushed(to_modal @ Bd)
    markov = np.empty((STEP_WINDOW, Cu.shape[0], Bd.shape[1]))
    for c in range(Bd.shape[1]):
        markov[:, :, c] = ((powers[:STEP_WINDOW] * input_delta[:, c]) @ command.T).real
    b = WINDOW_BLOCK
    block = np.zeros((Bd.shape[1], b, b + 1, mu.size), complex)
    for r in range(1, b + 1):
        for i in range(r):
            block[:, i, r] = powers[r - 1 - i] * input_delta.T
    return poles, ModalForm(eigenvalues=mu, to_modal=to_modal, from_modal=from_modal,
                            condition=cond, powers=powers, command=command,
                            input_delta=input_delta, input_noise=to_modal @ Bn,
                            markov=markov, block_response=block)


def _flushed(M: np.ndarray) -> np.ndarray:
    """M with entries below POWER_FLOOR times its largest set to zero (no subnormal
    products with the modal amplitudes; a change of 1e-150 of M's scale)."""
    M = np.array(M)
    M[np.abs(M) < POWER_FLOOR * np.abs(M).max(initial=0.0)] = 0.0
    return M


def _real_stack(M: np.ndarray) -> np.ndarray:
    """(q, nh) complex -> (2 nh, q) real R with Re(M ζ) = ζ.view(float) @ R."""
    R = np.empty((M.shape[1], 2, M.shape[0]))
    R[:, 0] = M.real.T
    R[:, 1] = -M.imag.T
    return R.reshape(2 * M.shape[1], M.shape[0])


def simulate_sampled(system: SampledSystem, *, x0, t_end: float, amplifiers=None,
                     noise=None, controller_state0=None, u_initial=None,
                     contact_substeps: int | None = None) -> SampledSimResult:
    """Run a sampled-data loop from an initial plant state, with amplifier limits.

    Parameters
    ----------
    system : SampledSystem
        The loop (``sampled_system``).
    x0 : (n,) array_like
        Initial plant state (the full state, e.g. [q; q'] of a rotor).
    t_end : float
        Horizon [s]; N = round(t_end / T) samples after t = 0.
    amplifiers : sequence of (Amplifier or None), optional
        One per plant input (None for an unlimited one); all unlimited when omitted. A
        limited input is a control current [A] (``amplifier.py``).
    noise : (p, N + 1) array_like, optional
        Added to each sample's measurement, after the sign.
    controller_state0 : (nk,) array_like, optional
        Initial state of the controller with its delay states (zero by default).
    u_initial : (m,) array_like, optional
        Applied input before t = 0 [input unit], where the first sample's slew starts
        (zero by default; within each current limit).
    contact_substeps : int, optional
        Sub-steps per sample where the loop steps with contacts (a multiple of
        ``contact.CHECK_POINTS``); by default ``contact.substeps_for`` (ω h ≤ 0.02 for
        the fastest contact).

    Returns
    -------
    SampledSimResult
        Measurements, commands, applied inputs and their rates, voltage demands, where
        each limit acted, the extra outputs, the final state, and with contacts what
        they did (``contact``).

    Raises
    ------
    SimulationError
        Inconsistent shapes, non-finite values, a horizon shorter than one sample, an
        amplifier that is not physical (``amplifier.amplifier_limits``), or a
        ``contact_substeps`` that is not a positive multiple of ``CHECK_POINTS``.
    """
    sys = system
    T, n, nw, m, p = sys.dt, sys.n_states, sys.n_exo, sys.n_inputs, sys.n_measurements
    nk = sys.n_controller
    if not (np.isfinite(t_end) and t_end > 0):
        raise SimulationError(f"simulate_sampled: t_end: expected a positive time [s], "
                              f"got {t_end!r}")
    N = int(round(t_end / T))
    if N < 1:
        raise SimulationError(f"simulate_sampled: t_end = {t_end!r} s is shorter than one "
                              f"sample ({T:g} s)")
    N1 = N + 1
    x0 = _matrix(np.ravel(x0), (n,), "simulate_sampled: x0")
    xk0 = (np.zeros(nk) if controller_state0 is None else
           _matrix(np.ravel(controller_state0), (nk,), "simulate_sampled: controller_state0"))
    u_prev = (np.zeros(m) if u_initial is None else
              _matrix(np.ravel(u_initial), (m,), "simulate_sampled: u_initial"))
    if noise is not None:
        noise = _matrix(noise, (p, N1), "simulate_sampled: noise")
    amps = (None,) * m if amplifiers is None else tuple(amplifiers)
    if len(amps) != m:
        raise SimulationError(f"simulate_sampled: amplifiers: expected {m} (one per input, "
                              f"None for unlimited), got {len(amps)}")
    lims = [None if a is None else amplifier_limits(a, T) for a in amps]
    for i, lim in enumerate(lims):
        if lim is not None and abs(u_prev[i]) > lim.limit:
            raise SimulationError(f"simulate_sampled: u_initial[{i}] = {u_prev[i]!r} is "
                                  f"beyond the current limit {lim.limit:g}")
    w0 = np.zeros(0) if sys.disturbance is None else np.ravel(sys.disturbance.w0).astype(float)
    z0 = np.concatenate([x0, w0, xk0])
    contact = None
    if sys.contacts:
        s = substeps_for(sys.contacts, T) if contact_substeps is None else contact_substeps
        if not (isinstance(s, (int, np.integer)) and s > 0 and s % CHECK_POINTS == 0):
            raise SimulationError(f"simulate_sampled: contact_substeps: expected a positive "
                                  f"multiple of {CHECK_POINTS}, got {contact_substeps!r}")
        ucmd, uapp, cur, slew, rows, z_end, contact = _run_contacts(
            sys, z0, N1, noise, lims, u_prev, int(s))
    else:
        run = _run_modal if sys.propagation == "modal" else _run_dense
        # each signal (channels, N1); u[k] applied over [kT, (k+1)T)
        seg = run(sys, z0, N1, noise, lims, u_prev)
        ucmd, uapp, cur, slew = seg.ucmd, seg.uapp, seg.cur, seg.slew
        rows = seg.rows(_output_rows(sys), windows=sys.window_outputs)
        z_end = seg.state(N1 - 1)
    D = sys.loop.plant.D
    y = rows[:p] + D @ uapp if np.any(D) else rows[:p]
    measurements = sys.measurement_sign * y
    if noise is not None:
        measurements += noise
    extra, row = {}, p
    for name, (Co, Do) in sys.outputs.items():
        q = Co.shape[0]
        extra[name] = rows[row:row + q] + Do @ uapp if np.any(Do) else rows[row:row + q]
        row += q
    rate = np.empty((m, N1))
    rate[:, 0] = uapp[:, 0] - u_prev
    np.subtract(uapp[:, 1:], uapp[:, :-1], out=rate[:, 1:])
    rate /= T
    limited = [i for i, a in enumerate(amps) if a is not None]
    if len(limited) == m:
        voltage = voltage_demands(amps, uapp, u_prev, T)
    else:
        voltage = np.full((m, N1), np.nan)
        if limited:
            voltage[limited] = voltage_demands([amps[i] for i in limited], uapp[limited],
                                               u_prev[limited], T)
    return SampledSimResult(
        t=np.arange(N1) * T, dt=T, y=y, measurements=measurements, u_command=ucmd,
        u_applied=uapp, rate=rate, voltage=voltage, current_limited=cur,
        slew_limited=slew, outputs=extra, x_end=z_end[:n], controller_end=z_end[n + nw:],
        amplifiers=amps, inputs=sys.inputs, measured=sys.measured,
        propagation=sys.propagation, contact=contact)


def _output_rows(sys: SampledSystem) -> np.ndarray:
    """Rows of z giving [y - D u; each C_out x] (the feedthroughs are added after)."""
    n, nz = sys.n_states, sys.loop.A.shape[0]
    Ca = sys.loop.plant.C
    rows = [np.hstack([Ca, np.zeros((Ca.shape[0], nz - Ca.shape[1]))])]
    for Co, _ in sys.outputs.values():
        rows.append(np.hstack([Co, np.zeros((Co.shape[0], nz - n))]))
    return np.vstack(rows)


class _Segment:
    """A linear stretch of the loop: its commands, applied inputs and limit flags, each
    (m, L); ``rows(C, stop)`` gives C z at its first ``stop`` samples (all by default),
    ``state(j)`` z at sample j."""

    def __init__(self, ucmd, uapp, cur, slew, rows, state):
        self.ucmd, self.uapp, self.cur, self.slew = ucmd, uapp, cur, slew
        self.rows, self.state = rows, state


def _run_contacts(sys, z0, N1, noise, lims, u_prev, substeps):
    """The loop with its backup bearings: linear stretches on the modal (or dense)
    engine while no bearing is touched, contact stretches sample by sample with the
    contact modes (``contact.py``) from the sample before a touch."""
    n, nw, m = sys.n_states, sys.n_exo, sys.n_inputs
    na, nz = n + nw, z0.size
    modes = _Modes(sys.A_continuous, sys.B_continuous, sys.contacts, n, sys.dt, substeps)
    record = _Record(modes, N1, sys.dt)
    Cout = _output_rows(sys)
    Cx, Cu = modes.check_rows()
    Cx = np.hstack([Cx, np.zeros((Cx.shape[0], nz - na))])
    out = {"ucmd": np.empty((m, N1)), "uapp": np.empty((m, N1)),
           "cur": np.zeros((m, N1), bool), "slew": np.zeros((m, N1), bool),
           "Z": np.empty((N1, nz))}
    rows = np.empty((Cout.shape[0], N1))
    run = _run_modal if sys.propagation == "modal" else _run_dense
    k, z, prev = 0, np.array(z0, dtype=float), [float(v) for v in u_prev]
    stretch = any(modes.key_of(z[:na])[0])
    z_end = z
    while k < N1:
        if stretch:
            k1, z, prev = _contact_stretch(sys, modes, record, z, k, N1, noise, lims, prev,
                                          out)
            rows[:, k:k1] = Cout @ out["Z"][k:k1].T
            z_end = out["Z"][k1 - 1]
            k, stretch = k1, False
            continue
        L = N1 - k
        seg = run(sys, z, L, None if noise is None else noise[:, k:], lims, prev)
        j = _first_contact(modes, seg.rows(Cx) + Cu @ seg.uapp)
        j = L if j is None else j
        for name in ("ucmd", "uapp", "cur", "slew"):
            out[name][:, k:k + j] = getattr(seg, name)[:, :j]
        if j:
            rows[:, k:k + j] = seg.rows(Cout, j, windows=sys.window_outputs)
            prev = seg.uapp[:, j - 1].tolist()
        if j == L:
            z_end = seg.state(L - 1)
            break
        z = seg.state(j)
        k, stretch = k + j, True
    return (out["ucmd"], out["uapp"], out["cur"], out["slew"], rows, z_end,
            record.finish())


def _run_modal(sys, z0, N1, noise, lims, u_prev):
    """The loop in the eigenvector basis: the noise response first, then the walk; every
    output is then one product per piece of the walk (``_walk``)."""
    md = sys.modal
    nh = md.eigenvalues.size
    P = md.powers
    if noise is None:
        Hn, u_noise = None, None
    else:                                  # the response to the noise from z = 0
        Hn = noise.T @ md.input_noise.T
        for i in range(nh):
            Hn[:, i] = lfilter([0.0, 1.0], [1.0, -md.eigenvalues[i]], Hn[:, i])
        u_noise = (_real_stack(md.command).T @ Hn.view(float).T
                   + sys.command_noise @ noise)
    ucmd, uapp, cur, slew, pieces = _walk(md, md.to_modal @ z0, N1, u_noise, lims, u_prev)
    starts = [piece[0] for piece in pieces]

    def rows(C, stop=None, windows=None):
        # windows: the ``_WindowRows`` of C when the caller has them (the system's own
        # output rows: ``SampledSystem.window_outputs``)
        stop = N1 if stop is None else stop
        Cm = C @ md.from_modal
        out = np.empty((C.shape[0], stop))
        for k, n, zeta, window in pieces:
            if k >= stop:
                break
            n = min(n, stop - k)
            if window is None:             # Re(Cm diag(μ^t) ζ[k]) for t < n
                out[:, k:k + n] = _real_stack(Cm * zeta).T @ P[:n].view(float).T
            else:
                if windows is None:
                    windows = _WindowRows(md, Cm)
                out[:, k:k + n] = windows(window)[:n].T
        if Hn is not None:
            out += _real_stack(Cm).T @ Hn[:stop].view(float).T
        return out

    def state(j):
        k, n, zeta, window = pieces[bisect_right(starts, j) - 1]
        z = P[j - k] * zeta if window is None else _window_state(md, window, j - k)
        return (md.from_modal @ (z if Hn is None else z + Hn[j])).real

    return _Segment(ucmd, uapp, cur, slew, rows, state)


class _Bound:
    """A sufficient test that no limit can act again on the free response from ζ[k].

    With every |μ| ≤ 1, the free commands u[k + j] = Re(command diag(μ^j) ζ[k]) are
    bounded by U = Σ_i |command_ci ζ_i| and their changes u[k + j + 1] - u[k + j] by
    D = Σ_i |command_ci ζ_i| |μ_i - 1|, for every j ≥ 0 (with |μ| > 1, times
    max|μ|^(N - k)); with noise, the largest |u_noise| and |Δu_noise| from k on are added.
    When U is within each current limit and D within each ``least_allowance``, each by
    the margin ``BOUND_MARGIN``, every computed command from k on passes the amplifiers
    (their rounding, about (CHUNK + 2 nh) eps of U, is far below the margin) and no
    stretch after k needs checking: the answer is the one the checks would give, not an
    approximation of it. Only the change at k itself, from the applied input before it,
    is not covered (the walk checks that one sample).
    """

    def __init__(self, md: ModalForm, idx, every: bool, limit, least, u_noise, N1: int):
        self.idx = slice(None) if every else idx
        self.N1 = N1
        self.gains, self.growth = md.bound_gains, md.growth
        self.thresholds = np.array([limit, least]).T * (1.0 - BOUND_MARGIN)
        self.noise = None
        if u_noise is not None:            # max over k' >= k of |u_noise|, |Δu_noise|
            un = u_noise[idx]
            self.noise = np.zeros((un.shape[1], len(idx), 2))
            self.noise[:, :, 0] = np.maximum.accumulate(np.abs(un[:, ::-1]), axis=1)[:, ::-1].T
            step = np.abs(np.diff(un, axis=1))[:, ::-1]
            self.noise[:-1, :, 1] = np.maximum.accumulate(step, axis=1)[:, ::-1].T

    def holds(self, scaled, k: int) -> bool:
        """Whether no limit acts from sample k on; scaled = command * ζ[k] (m, nh)."""
        A = np.abs(scaled[self.idx]) @ self.gains
        if self.growth > 1.0:
            with np.errstate(over="ignore"):
                A *= self.growth ** (self.N1 - k)
        if self.noise is not None:
            A += self.noise[k]
        return bool((A <= self.thresholds).all())


def _walk(md: ModalForm, zeta, N1: int, u_noise, lims, u_prev):
    """Through the horizon: whole stretches the amplifiers pass, limited ones in windows.

    zeta is the modal state at sample 0 of the loop's response to its initial state (and,
    once a limit has acted, to each δ[k] = u[k] - u_cmd[k]); between limited samples it
    evolves freely, ζ[k + j] = μ^j ζ[k]. With noise, u_noise (m, N1) is the command of
    the loop's response to it, which the commands here add. A stretch of up to CHUNK
    samples is checked on its commands, Re(command diag(μ^j) ζ[k]), one product with
    the powers, and accepted up to the first sample a limit would act on. From there a
    window of up to STEP_WINDOW samples is stepped on the commands alone
    (``_step_window``) until ``RESTART_SPAN`` samples in a row have passed; the modal
    state over the window is then kept in blocks (``_window``), and the walk goes on
    with stretches of CHUNK samples. Before each stretch a bound on the free response
    (``_Bound``) is tried: once it shows that no limit can act again, the stretches that
    follow are accepted without checking their commands.

    Returns the commands, the applied inputs and the limit flags, each (m, N1), and the
    pieces of the state, each (k, n, ζ[k], None) for a free stretch of n samples from k
    or (k, n, None, window) for a stepped window (``_window``); in order, covering the
    horizon.
    """
    m, nh = md.command.shape
    P = md.powers
    B = P.shape[0] - 1
    pieces = []
    idx = [i for i, lim in enumerate(lims) if lim is not None]
    limits = [lims[i] for i in idx]
    checks = None                          # the stacked limits for ``_passing``, once needed
    if idx:
        every = idx == list(range(m))
        markov = [md.markov_by_input[i] for i in idx]
        allowances = [least_allowance(lim) for lim in limits]  # floats, as stacked
        bound = _Bound(md, idx, every, [lim.limit for lim in limits], allowances,
                       u_noise, N1)
    ucmd = np.empty((m, N1))
    uapp = np.empty((m, N1))
    cur = np.zeros((m, N1), bool)
    slew = np.zeros((m, N1), bool)
    prev = [float(v) for v in u_prev]
    k, stepping, free, probe, pending = 0, False, None, True, None
    while k < N1:
        zeta[np.abs(zeta) < SUBNORMAL_GUARD] = 0.0
        if stepping:
            # a limit acts at sample k: step a window on its commands (the free response
            # from ζ[k] plus what each δ adds), then keep the modal state over it
            W = min(STEP_WINDOW, N1 - k)
            if pending is not None and pending.shape[1] >= W:
                commands = pending[:, :W]  # the free commands the stretch computed
            else:
                commands = _free_commands(md, md.command * zeta, W)
                if u_noise is not None:
                    commands += u_noise[:, k:k + W]
            pending = None
            n, calm, delta = _step_window(commands, markov, idx, limits, allowances,
                                          prev, ucmd, uapp, cur, slew, k)
            window = _window(md, zeta, delta, n)
            pieces.append((k, n, None, window))
            zeta = _window_state(md, window, n)
            k += n
            stepping = not calm
            continue
        L = min(B, N1 - k)
        scaled = md.command * zeta
        if idx and free is None and bound.holds(scaled, k):
            free = k                       # no limit acts after k: check k alone
        # at the start and after a window a limit often acts within a few samples:
        # those are tried one by one first, on their own PROBE commands, and the
        # stretch's commands are computed only once they have passed
        short = bool(idx) and free is None and probe and L > PROBE
        u = _free_commands(md, scaled, PROBE if short else L)
        if u_noise is not None:
            u += u_noise[:, k:k + u.shape[1]]
        if not idx:
            j = L
        else:
            if free is None:
                j0 = 0
                if short:
                    j0 = _passing_prefix(limits, allowances, prev, idx, u, PROBE)
                    if j0 == PROBE:        # the probe passed: the whole stretch
                        whole = _free_commands(md, scaled, L)
                        if u_noise is not None:
                            whole += u_noise[:, k:k + L]
                        whole[:, :PROBE] = u   # the commands the probe tested
                        u = whole
                if j0 == PROBE and bound.holds(md.command * (zeta * P[PROBE]), k + PROBE):
                    # the probe passed and from its end on no limit acts: only the
                    # change at its end is left to check
                    after = u[:, PROBE - 1].tolist()
                    j = L if _passing_prefix(limits, allowances, after, idx, u[:, PROBE:],
                                             1) else PROBE
                    if j == L:
                        free = k + PROBE
                elif j0 == PROBE or not (probe and L > PROBE):
                    before = ([prev[i] for i in idx] if j0 == 0 else
                              u[idx, j0 - 1] if not every else u[:, j0 - 1])
                    if checks is None:
                        checks = _stacked_checks(limits)
                    j = j0 + _passing(*checks, before, u[:, j0:] if every else u[idx, j0:])
                elif j0 < RESTART_SPAN:    # the window steps these few samples too
                    j = 0
                else:
                    j = j0
            elif free == k:                # the bound covers all but the change at k
                j = L if _passing_prefix(limits, allowances, prev, idx, u, 1) else 0
            else:
                j = L
        if j:
            pieces.append((k, j, zeta, None))
            ucmd[:, k:k + j] = u[:, :j]
            uapp[:, k:k + j] = u[:, :j]
            zeta = zeta * P[j]
            prev = u[:, j - 1].tolist()
            k += j
        stepping = j < L
        probe = stepping
        if stepping:
            free = None
            pending = u[:, j:]
    return ucmd, uapp, cur, slew, pieces


def _stacked_checks(limits):
    """The limited inputs' constants for ``_passing``: stacked, as (k, 1) columns, their
    ``least_allowance`` column and the smallest limit and allowance."""
    stacked = stack_limits(limits)
    column = AmplifierLimits(stacked.amplifier, stacked.dt, stacked.limit[:, None],
                             stacked.reach[:, None], stacked.rho[:, None])
    least = least_allowance(column)
    return stacked, column, least, (float(column.limit.min()), float(least.min()))


def _passing_prefix(limits, least, prev, idx, commands, count: int) -> int:
    """How many of the first ``count`` samples of the commands (m, L) every limited input
    passes unchanged, sample by sample in Python floats: the sufficient test, then
    ``amplifier_step`` (which agrees with ``passes`` bit for bit)."""
    p = [prev[i] for i in idx]
    channels = list(enumerate(zip(idx, limits, least)))
    for t, row in enumerate(commands[:, :count].T.tolist()):
        for c, (i, lim, allow) in channels:
            x, q = row[i], p[c]
            if not (-lim.limit <= x <= lim.limit and -allow <= x - q <= allow):
                _, clipped, slewed = amplifier_step(lim, q, x)
                if clipped or slewed:
                    return t
            p[c] = x
    return min(count, commands.shape[1])


def _free_commands(md: ModalForm, scaled, L: int) -> np.ndarray:
    """The commands (m, L) of the free response from ζ: Re(command diag(μ^j) ζ), j < L,
    one product with the powers; scaled = command * ζ (m, nh)."""
    return _real_stack(scaled).T @ md.powers[:L].view(float).T


def _step_window(commands, markov, idx, limits, least, prev, ucmd, uapp, cur, slew, k):
    """Step the amplifiers sample by sample over a window of free commands (m, W).

    Each δ = u - u_cmd of a limited sample adds its response to the commands that follow,
    δ times the Markov parameters ``ModalForm.markov`` of its input (one product per
    limited input and sample), so that each sample's work is the amplifier's and m
    numbers, not the loop's n. Stops after ``RESTART_SPAN`` samples in a row have passed
    or at the window's end. Writes the commands, the applied inputs and the flags into
    ucmd, uapp, cur, slew at k ... k + n - 1 and updates ``prev`` in place (the applied
    inputs of the limited channels at the last sample, the only ones the walk reads).

    The per-sample work is plain Python floats: the commands are read through a
    memoryview of the (W, m) array the axpys correct, the amplifier
    (``amplifier.amplifier_step``) is written out here with the same operations in the
    same order, so that it lets through exactly what ``amplifier_step`` does, and where
    a limit acts its applied input, δ and flags are written through memoryviews into
    (W, m) arrays (no Python object per limited sample).

    Every limited channel is stepped. (Stepping only those whose free commands fail the
    sufficient test, and checking the others' corrected commands after the loop in one
    vectorised test, was measured and dropped: on the benchmark's Houlston run it saved
    nothing measurable, 8.35 against 8.35 ms, and the vectorised checks cost the spindle
    3 %: a sample's sufficient test in Python floats costs less than they do.)

    Returns
    -------
    tuple of (int, bool, (n, m) ndarray)
        The samples n stepped, whether the window ended calm, and the δ's (zero on the
        inputs without a limit and where the amplifiers passed the command).
    """
    m, W = commands.shape
    cmd = np.array(commands.T, order="C")  # (W, m), corrected as the δ's come
    flat = cmd.reshape(-1)                 # a view: daxpy writes into cmd
    read = flat.data                       # ... and this reads it as Python floats
    applied = np.empty((W, m))             # where a limit acted: the applied input,
    delta = np.zeros((W, m))               # δ = applied - command, and the flags
    flags = np.zeros((W, m), np.int8)      # (1 clipped, 2 slew-limited)
    out = (applied.reshape(-1).data, delta.reshape(-1).data, flags.reshape(-1).data)
    channels = [(i, lim.limit, float(a), lim.reach, lim.rho, 1.0 + lim.rho, h)
                for i, lim, a, h in zip(idx, limits, least, markov)]
    if len(channels) == 1:                 # one limited channel: its own loop
        n, calm = _step_one(channels[0], read, flat, m, W, prev, out)
    else:
        n, calm = _step_all(channels, read, flat, m, W, prev, out)
    del read, out
    flags = flags[:n]
    ucmd[:, k:k + n] = cmd[:n].T
    uapp[:, k:k + n] = np.where(flags != 0, applied[:n], cmd[:n]).T
    cur[:, k:k + n] = (flags & 1).T != 0
    slew[:, k:k + n] = (flags & 2).T != 0
    return n, calm >= RESTART_SPAN, delta[:n]


def _step_all(channels, read, flat, m: int, W: int, prev, out):
    """``_step_window``'s loop over several limited channels. Returns the samples stepped
    and the samples in a row at their end that no limit acted on."""
    app, dl, fl = out
    calm = 0
    for t in range(W):
        base = t * m
        limited = False
        for i, limit, allow, reach, rho, rho1, h in channels:
            x, p = read[base + i], prev[i]
            if -limit <= x <= limit and -allow <= x - p <= allow:
                prev[i] = x                # the sufficient test (``least_allowance``)
                continue
            # amplifier_step(lim, p, x), operation by operation
            c = x
            clipped = abs(c) > limit
            if clipped:
                c = limit if c > 0 else -limit
            d = c - p
            slewed = False
            if d != 0.0:
                sign = 1.0 if d > 0 else -1.0
                ap = abs(p)
                q = sign * p
                first = reach - rho * ap
                step = first if abs(q + first) <= ap else (reach - rho * q) / rho1
                if abs(d) > step:
                    c = p + sign * step
                    slewed = True
            prev[i] = c
            if clipped or slewed:
                j = base + i
                app[j], dl[j], fl[j] = c, c - x, clipped + 2 * slewed
                if t + 1 < W:              # cmd[t + 1:] += (c - x) h[:W - t - 1]
                    daxpy(h, flat, (W - t - 1) * m, c - x, 0, 1, base + m, 1)
                limited = True
        if limited:
            calm = 0
        else:
            calm += 1
            if calm >= RESTART_SPAN:
                return t + 1, calm
    return W, calm


def _step_one(channel, read, flat, m: int, W: int, prev, out):
    """``_step_all`` for one limited channel: the same operations on the same numbers,
    without the loop over the channels."""
    app, dl, fl = out
    i, limit, allow, reach, rho, rho1, h = channel
    p = prev[i]
    calm = 0
    for t in range(W):
        x = read[t * m + i]
        if -limit <= x <= limit and -allow <= x - p <= allow:
            p = x                          # the sufficient test (``least_allowance``)
            calm += 1
            if calm >= RESTART_SPAN:
                prev[i] = p
                return t + 1, calm
            continue
        # amplifier_step(lim, p, x), operation by operation
        c = x
        clipped = abs(c) > limit
        if clipped:
            c = limit if c > 0 else -limit
        d = c - p
        slewed = False
        if d != 0.0:
            sign = 1.0 if d > 0 else -1.0
            ap = abs(p)
            q = sign * p
            first = reach - rho * ap
            step = first if abs(q + first) <= ap else (reach - rho * q) / rho1
            if abs(d) > step:
                c = p + sign * step
                slewed = True
        p = c
        if clipped or slewed:
            j = t * m + i
            app[j], dl[j], fl[j] = c, c - x, clipped + 2 * slewed
            if t + 1 < W:                  # cmd[t + 1:] += (c - x) h[:W - t - 1]
                daxpy(h, flat, (W - t - 1) * m, c - x, 0, 1, j - i + m, 1)
            calm = 0
        else:
            calm += 1
            if calm >= RESTART_SPAN:
                prev[i] = p
                return t + 1, calm
    prev[i] = p
    return W, calm


def _window(md: ModalForm, zeta, delta, n: int):
    """The modal state over a stepped window of n samples, in blocks of b = WINDOW_BLOCK.

    ζ[t + 1] = μ ζ[t] + input_delta δ[t] from ζ[0] = zeta, with the δ's (n, m). The
    state at each block's start is carried to the next by μ^b plus the block's δ's
    response at its end, one product of all blocks' δ's with ``ModalForm.block_end``
    (per input, ``block_response[c, :, b]`` as a (b, 2 nh) real array); inside a block,
    ζ[s b + r] = μ^r ζ[s b] + (the block's own response at r), evaluated where it is
    needed (``_window_state``, ``_WindowRows``), not stored.

    Returns
    -------
    tuple of ((n // b + 1, nh) ndarray, list of (int, (n // b + 1, b) ndarray))
        The state at each block's start, and each input a limit acted on with its δ's by
        block (zero beyond n).
    """
    P = md.powers
    nh = zeta.size
    b = WINDOW_BLOCK
    nb = n // b + 1
    deltas, ends = [], None
    for c in np.flatnonzero(delta[:n].any(axis=0)):  # the inputs a limit acted on
        d = np.zeros(nb * b)
        d[:n] = delta[:n, c]
        d = d.reshape(nb, b)
        deltas.append((int(c), d))
        part = d @ md.block_end[c]
        if ends is None:
            ends = part
        else:
            ends += part
    if ends is None:                       # the free response: μ^(s b) ζ[0]
        starts = P[0:nb * b:b] * zeta
    else:
        # starts[s + 1] = μ^b starts[s] + ends[s] as a scan (Hillis and Steele): with
        # starts[0] = ζ[0] and starts[s] = ends[s - 1], after the steps d = 1, 2, 4, ...
        # (starts[s] += μ^(d b) starts[s - d], from the values before the step) each
        # starts[s] is Σ_j μ^((s - j) b) of them: log2(nb) products, not nb
        starts = np.empty((nb, nh), complex)
        starts[0] = zeta
        starts[1:] = ends.view(complex)[:nb - 1]
        d = 1
        while d < nb:
            starts[d:] += P[d * b] * starts[:-d]
            d *= 2
    starts[np.abs(starts) < SUBNORMAL_GUARD] = 0.0
    return starts, deltas


def _window_state(md: ModalForm, window, t: int) -> np.ndarray:
    """ζ at sample t (0 ≤ t ≤ n) of a stepped window (``_window``)."""
    starts, deltas = window
    s, r = divmod(t, WINDOW_BLOCK)
    z = md.powers[r] * starts[s]
    for c, d in deltas:
        z += d[s] @ md.block_response[c, :, r]
    return z


class _WindowRows:
    """Outputs Re(Cm ζ) over stepped windows, straight from their blocks (``_window``).

    At sample s b + r of a window, Re(Cm ζ) = Re(Cm diag(μ^r) ζ[s b]) + Σ_c Σ_i
    d_c[s, i] Re(Cm block_response[c, i, r]): the first is one product of the blocks'
    starts with the (b q, 2 nh) real matrix of Cm diag(μ^r), r < b, the second one product
    per input of its δ's with the (b, b q) output block response; both are built once per
    output matrix Cm (q, nh).
    """

    def __init__(self, md: ModalForm, Cm, every: bool = False):
        b = WINDOW_BLOCK
        q, nh = Cm.shape
        self.md, self.Cm, self.q = md, Cm, q
        self.free = _real_stack((md.powers[:b, None, :] * Cm[None]).reshape(b * q, nh))
        self.local = {}
        if every:                          # for every input now, not when first needed
            for c in range(md.block_response.shape[0]):
                self._local(c)

    def _local(self, c: int) -> np.ndarray:
        if c not in self.local:
            b, q = WINDOW_BLOCK, self.q
            resp = self.md.block_response[c, :, :b].reshape(b * b, -1)
            self.local[c] = (resp @ self.Cm.T).real.reshape(b, b * q)
        return self.local[c]

    def __call__(self, window) -> np.ndarray:
        """The outputs ((n // b + 1) b, q) of a window; rows beyond n are not part of it."""
        starts, deltas = window
        b, q = WINDOW_BLOCK, self.q
        out = starts.view(float) @ self.free           # (nb, b q): [s, r q + row]
        for c, d in deltas:
            out += d @ self._local(c)
        return out.reshape(-1, q)


def _passing(stacked, column, least, bounds, previous, commands) -> int:
    """How many leading samples of the commands (k, L) every amplifier passes unchanged.

    First a sufficient test on the whole block (every |command| within the smallest
    current limit, every change within the smallest ``least_allowance``: ``bounds``),
    then per sample and amplifier (``column``: the limits as (k, 1) columns), and at the
    samples that fail that, the exact test (``amplifier.passes_from``, each from the
    command before it: exact up to the first sample that does not pass).
    """
    d = np.empty_like(commands)
    np.subtract(commands[:, 0], previous, out=d[:, 0])
    np.subtract(commands[:, 1:], commands[:, :-1], out=d[:, 1:])
    limit, allow = bounds
    if np.abs(commands).max() <= limit and np.abs(d).max() <= allow:
        return commands.shape[1]
    ok = np.logical_and.reduce((np.abs(commands) <= column.limit) & (np.abs(d) <= least))
    bad = np.flatnonzero(~ok)
    if not bad.size:
        return commands.shape[1]
    before = np.empty((commands.shape[0], bad.size))
    before[:, 1:] = commands[:, bad[1:] - 1]
    before[:, 0] = commands[:, bad[0] - 1] if bad[0] else previous
    exact = np.logical_and.reduce(passes_from(stacked, before.T, commands[:, bad].T), axis=1)
    return commands.shape[1] if exact.all() else int(bad[np.argmin(exact)])


def _run_dense(sys, z0, N1, noise, lims, u_prev):
    """The dense recurrence, sample by sample: Φ, Γ and the controller as a DSP runs it."""
    P, K = sys.loop.plant, sys.loop.controller
    Phi, Gam, Ca, D = P.A, P.B, P.C, P.D
    KA, KB, KC, KD = K.A, K.B, K.C, K.D
    sgn = sys.measurement_sign
    na = Phi.shape[0]
    m = Gam.shape[1]
    feedthrough = bool(np.any(KD))
    idx = [i for i, lim in enumerate(lims) if lim is not None]
    Z = np.empty((N1, z0.size))
    ucmd = np.empty((N1, m))
    uapp = np.empty((N1, m))
    cur = np.zeros((N1, m), bool)
    slew = np.zeros((N1, m), bool)
    x, xk = z0[:na].copy(), z0[na:].copy()
    prev = [float(v) for v in u_prev]
    zero_noise = np.zeros(Ca.shape[0])
    for k in range(N1):
        Z[k, :na], Z[k, na:] = x, xk
        nk_ = zero_noise if noise is None else noise[:, k]
        if feedthrough:                    # then D = 0: the measurement comes first
            e = sgn * (Ca @ x) + nk_
            command = KC @ xk + KD @ e
        else:
            command = KC @ xk
        applied = command.copy()
        for i in idx:
            a, clipped, slewed = amplifier_step(lims[i], prev[i], float(command[i]))
            applied[i], cur[k, i], slew[k, i] = a, clipped, slewed
        if not feedthrough:
            e = sgn * (Ca @ x + D @ applied) + nk_
        ucmd[k], uapp[k] = command, applied
        xk = KA @ xk + KB @ e
        x = Phi @ x + Gam @ applied
        prev = applied.tolist()
    return _Segment(ucmd.T, uapp.T, cur.T, slew.T,
                    lambda C, stop=None, windows=None: C @ Z[:stop].T,
                    lambda j: Z[j])


__all__ = ["CHUNK", "MODAL_CONDITION_LIMIT", "PROPAGATIONS", "RESTART_SPAN", "ModalForm",
           "STEP_WINDOW", "SampledSimResult", "SampledSystem",
           "sampled_system",
           "simulate_sampled"]
