"""Frozen dataclasses passed between the pipeline stages.

Arrays are copied and made read-only on construction, so a result cannot be changed
after the stage that made it returned. All quantities are SI.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np


def _freeze(obj) -> None:
    """Copy every ndarray field of a dataclass instance and make it read-only."""
    for f in fields(obj):
        value = getattr(obj, f.name)
        if isinstance(value, np.ndarray):
            arr = np.array(value)
            arr.setflags(write=False)
            object.__setattr__(obj, f.name, arr)


@dataclass(frozen=True)
class Plant:
    """A linear plant x' = A x + B u, with its second-order origin when it has one.

    Parameters
    ----------
    A : (n, n) ndarray
        State matrix [1/s].
    B : (n, m) ndarray
        Input matrix [state unit / (s · input unit)].
    states : tuple of str
        Names of the n states.
    inputs : tuple of str
        Names of the m inputs.
    M, C, K : (ndof, ndof) ndarray or None
        Mass, damping and stiffness of M q'' + C q' + K q = F u, when the plant was
        given in second-order form; the states are then x = [q; q'].
    F : (ndof, m) ndarray or None
        Force input matrix of the second-order form.
    state_positions : (n,) ndarray or None
        Position [m] of the rotor node each state belongs to (NaN for states that are not
        at a node, e.g. modal coordinates); None for plants without geometry.
    Cy : (p, n) ndarray or None
        Sensor outputs y = Cy x [V], when the plant has sensors.
    outputs : tuple of str
        Names of the p sensor outputs.
    """

    A: np.ndarray
    B: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    M: np.ndarray | None = None
    C: np.ndarray | None = None
    K: np.ndarray | None = None
    F: np.ndarray | None = None
    state_positions: np.ndarray | None = None
    Cy: np.ndarray | None = None
    outputs: tuple[str, ...] = ()

    def __post_init__(self):
        _freeze(self)

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        return self.B.shape[1]


@dataclass(frozen=True)
class Weights:
    """Quadratic weights of the cost J = 1/2 ∫ x'Qx + u'Ru + v'Sv dt, v = du/dt.

    Parameters
    ----------
    Q : (n, n) ndarray
        State weight, symmetric positive semidefinite.
    R : (m, m) ndarray
        Input weight, symmetric positive definite.
    S : (m, m) ndarray or None
        Input-rate weight, symmetric positive definite; needed by ``lqr_rate`` and by the
        eq.-(7) cost.
    """

    Q: np.ndarray
    R: np.ndarray
    S: np.ndarray | None = None

    def __post_init__(self):
        _freeze(self)


@dataclass(frozen=True)
class ClosedLoop:
    """An autonomous closed loop z' = A z, with maps to the augmented state and the rate.

    Every controller, whatever its own state, is evaluated in the augmented coordinates
    x_a = [u; x] of Houlston et al. eq. (4), with the force rate v = du/dt.

    Parameters
    ----------
    A : (nz, nz) ndarray
        Closed-loop state matrix [1/s].
    states : tuple of str
        Names of the nz closed-loop states.
    to_augmented : (m + n, nz) ndarray
        x_a = to_augmented @ z.
    to_rate : (m, nz) ndarray
        v = to_rate @ z [input unit / s].
    force_is_state : bool
        True when the force u is part of z (its initial value is then free); False when u
        follows from the plant state by the control law (it jumps at t = 0).
    """

    A: np.ndarray
    states: tuple[str, ...]
    to_augmented: np.ndarray
    to_rate: np.ndarray
    force_is_state: bool

    def __post_init__(self):
        _freeze(self)

    @property
    def poles(self) -> np.ndarray:
        """Closed-loop poles [rad/s], sorted by real part then imaginary part."""
        p = np.linalg.eigvals(self.A)
        return p[np.lexsort((p.imag, p.real))]

    def initial_state(self, x0: np.ndarray, u0: np.ndarray) -> np.ndarray:
        """Closed-loop initial state from the plant state x0 and the initial force u0.

        u0 is used only when the force is a state; otherwise u(0) = -G x0.
        """
        x0 = np.asarray(x0, dtype=float)
        if self.force_is_state:
            return np.concatenate([np.asarray(u0, dtype=float), x0])
        return x0


@dataclass(frozen=True)
class Controller:
    """A state-feedback controller and the Riccati data it came from.

    Parameters
    ----------
    kind : str
        ``lqr`` (u = -G x) or ``lqr_rate`` (v = du/dt = -G x_a, x_a = [u; x]).
    gain : (m, nz) ndarray
        Feedback gain G, one row per output of the law.
    states : tuple of str
        Names of the states the gain multiplies (columns of G).
    outputs : tuple of str
        Names of what each row of G commands (u, or du/dt for ``lqr_rate``).
    riccati : (nz, nz) ndarray
        Stabilising solution P of the algebraic Riccati equation.
    riccati_residual : float
        ‖A'P + PA - PBR⁻¹B'P + Q‖_F relative to ‖Q‖_F + ‖A'P + PA‖_F.
    closed_loop : ClosedLoop
        The loop closed around the plant it was designed for.
    """

    kind: str
    gain: np.ndarray
    states: tuple[str, ...]
    outputs: tuple[str, ...]
    riccati: np.ndarray
    riccati_residual: float
    closed_loop: ClosedLoop

    def __post_init__(self):
        _freeze(self)


@dataclass(frozen=True)
class Check:
    """One pass/fail check of a result.

    Parameters
    ----------
    name : str
        Short identifier, e.g. ``closed_loop_stable``.
    passed : bool
        Whether the check passed.
    detail : str
        What was measured against what limit.
    """

    name: str
    passed: bool
    detail: str


@dataclass(frozen=True)
class Cost:
    """The eq.-(7) cost of one controller from one initial state, computed exactly.

    Parameters
    ----------
    J : float
        J = 1/2 ∫₀^∞ x_a'Q_a x_a + v'S v dt = 1/2 z0' X z0.
    lyapunov : (nz, nz) ndarray
        X solving A_cl' X + X A_cl + W = 0, W the weight in closed-loop coordinates.
    initial_state : (nz,) ndarray
        Closed-loop initial state z0.
    """

    J: float
    lyapunov: np.ndarray
    initial_state: np.ndarray

    def __post_init__(self):
        _freeze(self)


@dataclass(frozen=True)
class Evaluation:
    """A controller with its cost and its checks."""

    controller: Controller
    cost: Cost | None          # None without an initial state, or for an unstable loop
    checks: tuple[Check, ...]

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)


@dataclass(frozen=True)
class SimResult:
    """Response of a closed loop from its initial state.

    Parameters
    ----------
    kind : str
        The controller simulated.
    t : (N,) ndarray
        Time [s].
    x : (n, N) ndarray
        Plant states.
    u : (m, N) ndarray
        Control force u [input unit].
    v : (m, N) ndarray
        Force rate du/dt [input unit / s].
    integrand : (N,) ndarray
        x_a'Q_a x_a + v'S v along the response.
    J_sim : float
        1/2 ∫₀^T integrand dt by the trapezoidal rule.
    J_tail : float
        Exact cost remaining after t_end, 1/2 z(T)' X z(T).
    horizon_needed : float
        Time [s] by which the remaining cost falls below ``tail_tolerance`` · J
        (from the response, extrapolated with the slowest closed-loop decay past t_end).
    tail_tolerance : float
        The relative tolerance ``horizon_needed`` refers to.
    checks : tuple of Check
        Agreement of J_sim + J_tail with the exact J.
    """

    kind: str
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    v: np.ndarray
    integrand: np.ndarray
    J_sim: float
    J_tail: float
    horizon_needed: float
    tail_tolerance: float
    checks: tuple[Check, ...] = field(default=())

    def __post_init__(self):
        _freeze(self)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)


@dataclass(frozen=True)
class OutputController:
    """A continuous output-feedback controller u = K(s) y (the lower-LFT convention of
    MATLAB's and python-control's hinfsyn): xk' = A xk + B y, u = C xk + D y.

    Parameters
    ----------
    A, B, C, D : ndarray
        The controller's matrices (SI: y in sensor units, u in coil currents [A]).
    inputs : tuple of str
        Names of y.
    outputs : tuple of str
        Names of u.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    def __post_init__(self):
        _freeze(self)

    @property
    def order(self) -> int:
        return self.A.shape[0]

    def statespace(self):
        """The controller as a python-control StateSpace."""
        import control as ct

        return ct.ss(self.A, self.B, self.C, self.D)
