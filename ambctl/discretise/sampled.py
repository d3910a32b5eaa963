"""The sampled-data loop: the full plant sampled exactly (ZOH), closed through the
discrete controller and its delay; the damping of z-plane poles; the rate against the
modes.

References
----------
.. [1] G. F. Franklin, J. D. Powell and M. L. Workman, Digital Control of Dynamic
   Systems, 3rd ed., 1998, ch. 4 (the ZOH equivalent, z-plane damping).
.. [2] K. J. Åström and B. Wittenmark, Computer-Controlled Systems, 3rd ed., 1997,
   ch. 2 (sampling a state-space system with a ZOH; computational delay).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..errors import DesignError
from ..types import Check, _freeze
from .realise import DiscreteController, DiscreteStateSpace

# I + s·Dk·D of the algebraic loop counts as singular above this condition number.
ILL_POSED_CONDITION = 1e8


def zoh_plant(A, B, C, D=None, *, dt: float) -> DiscreteStateSpace:
    """Exact ZOH discretisation of x' = A x + B u, y = C x + D u.

    Φ = exp(A T) and Γ = ∫₀^T exp(A s) ds B are the blocks of exp([[A, B], [0, 0]] T),
    computed on the diagonally balanced block matrix (``scipy.linalg.matrix_balance``,
    powers of 2, so the scaling and its inverse are exact): a rotor's displacement and
    velocity states differ by the square of its highest natural frequency.

    Parameters
    ----------
    A : (n, n) ndarray
        State matrix [1/s].
    B : (n, m) ndarray
        Input matrix.
    C : (p, n) ndarray
        Output matrix.
    D : (p, m) ndarray, optional
        Feedthrough; zero if not given.
    dt : float
        Sample time T [s].

    Returns
    -------
    DiscreteStateSpace
        (Φ, Γ, C, D) with sample time T.

    References
    ----------
    .. [1] Franklin, Powell and Workman, Digital Control of Dynamic Systems, 3rd ed.,
       ch. 4 (the ZOH equivalent by one matrix exponential).
    """
    A, B, C = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C))
    n, m = B.shape
    D = np.zeros((C.shape[0], m)) if D is None else np.atleast_2d(np.asarray(D, float))
    if A.shape != (n, n) or C.shape[1] != n or D.shape != (C.shape[0], m):
        raise DesignError(f"zoh_plant: inconsistent shapes: A {A.shape}, B {B.shape}, "
                          f"C {C.shape}, D {D.shape}")
    for name, M in zip("ABCD", (A, B, C, D)):
        if not np.all(np.isfinite(M)):
            raise DesignError(f"zoh_plant: the plant's {name} has non-finite entries")
    if not (np.isfinite(dt) and dt > 0):
        raise DesignError(f"zoh_plant: dt: expected a positive sample time [s], got {dt!r}")
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A * dt, B * dt
    Mb, (s, _) = sla.matrix_balance(M, permute=False, separate=True)
    E = s[:, None] * sla.expm(Mb) / s[None, :]
    if not np.all(np.isfinite(E)):
        raise DesignError("zoh_plant: the matrix exponential is not finite")
    return DiscreteStateSpace(E[:n, :n], E[:n, n:], C, D, dt)


def z_damping(poles, dt: float) -> np.ndarray:
    """Damping ratios of discrete poles, mapped to s = ln(z)/T (principal branch).

    ζ = -Re(s)/|s|. A pole on the negative real axis is s = (ln|z| + iπ)/T, an
    oscillation at the Nyquist frequency; z = 0 (a pure delay, deadbeat) has ζ = 1;
    z = 1 (s = 0) has ζ = 0. A mode above the Nyquist frequency aliases: its ζ here is
    that of the alias, ζ·ω/ω_alias, not the continuous mode's own.

    Parameters
    ----------
    poles : (N,) array_like
        Poles z.
    dt : float
        Sample time T [s].

    Returns
    -------
    (N,) ndarray
        ζ for each pole; negative outside the unit circle.
    """
    z = np.asarray(poles, dtype=complex)
    zeta = np.ones(z.shape)
    nz = z != 0
    s = np.log(z[nz]) / dt
    mag = np.abs(s)
    zeta[nz] = np.where(mag > 0, -s.real / np.where(mag > 0, mag, 1.0), 0.0)
    return zeta


@dataclass(frozen=True)
class SampledLoop:
    """The sampled-data loop: the ZOH plant closed through a discrete controller.

    Parameters
    ----------
    A : (n + nc, n + nc) ndarray
        Closed-loop state matrix, states [plant x; controller state; delay states].
    dt : float
        Sample time [s].
    plant : DiscreteStateSpace
        The plant's exact ZOH equivalent (Φ, Γ, C, D).
    controller : DiscreteStateSpace
        The controller with its delay.
    measurement_sign : float
        The controller's input is measurement_sign · y.
    poles : (n + nc,) ndarray
        Closed-loop poles z, by decreasing modulus.
    max_modulus : float
        Largest |z| (stable when below 1).
    min_damping : float
        Least damping ratio of the poles mapped to s = ln(z)/T (``z_damping``).
    least_damped : complex
        The pole z with that damping.
    """

    A: np.ndarray
    dt: float
    plant: DiscreteStateSpace
    controller: DiscreteStateSpace
    measurement_sign: float
    poles: np.ndarray
    max_modulus: float
    min_damping: float
    least_damped: complex

    def __post_init__(self):
        _freeze(self)

    @property
    def stable(self) -> bool:
        """Whether every pole lies inside the unit circle."""
        return bool(self.max_modulus < 1.0)


def sampled_loop(A, B, C, D, controller: DiscreteController, *,
                 measurement_sign: float = 1.0) -> SampledLoop:
    """Close a discrete controller, with its delay, on a continuous plant sampled by ZOH.

    The plant x' = A x + B u, y = C x + D u is discretised exactly (``zoh_plant``) at
    the controller's sample time; the controller sees e[k] = measurement_sign · y[k] and
    gives u[k], held over the next sample. With D ≠ 0 and a controller feedthrough
    (no delay), u[k] = (I - s·Dk·D)⁻¹(Ck xk + s·Dk·C x) must be well posed.

    Parameters
    ----------
    A : (n, n) ndarray
        Plant state matrix [1/s] (the full-order model).
    B : (n, m) ndarray
        Plant input matrix.
    C : (p, n) ndarray
        Plant outputs the controller measures (sensors; the identity for state feedback).
    D : (p, m) ndarray or None
        Plant feedthrough; None for zero.
    controller : DiscreteController
        The controller; ``with_delay()`` is the one closed.
    measurement_sign : float
        +1 when the controller's input is y; -1 for mixed-sensitivity designs, whose
        input is the error e = r - y = -y for r = 0.

    Returns
    -------
    SampledLoop
        Closed-loop matrix, poles, largest pole modulus and least damping ratio.

    References
    ----------
    .. [1] Åström and Wittenmark, Computer-Controlled Systems, 3rd ed., ch. 2
       (sampling with a ZOH; computational delay).
    """
    if measurement_sign not in (1, -1):
        raise DesignError(f"sampled_loop: measurement_sign: expected +1 or -1, "
                          f"got {measurement_sign!r}")
    sgn = float(measurement_sign)
    P = zoh_plant(A, B, C, D, dt=controller.dt)
    K = controller.with_delay()
    Acl = loop_matrix(P, K, measurement_sign=sgn)
    return loop_with_poles(Acl, P, K, np.linalg.eigvals(Acl), measurement_sign=sgn)


def loop_matrix(plant: DiscreteStateSpace, controller: DiscreteStateSpace, *,
                measurement_sign: float = 1.0) -> np.ndarray:
    """The sampled loop's matrix: a ZOH plant closed through a discrete controller.

    Parameters
    ----------
    plant : DiscreteStateSpace
        The plant's ZOH equivalent (Φ, Γ, C, D), n states, m inputs, p outputs
        (``zoh_plant``).
    controller : DiscreteStateSpace
        The controller with its delay (``DiscreteController.with_delay()``), nc states,
        p inputs, m outputs.
    measurement_sign : float
        +1 or -1: the controller's input is measurement_sign · y.

    Returns
    -------
    (n + nc, n + nc) ndarray
        A_cl, states [plant x; controller state; delay states].

    Raises
    ------
    DesignError
        Inconsistent sizes, or an ill-posed algebraic loop (controller feedthrough with
        D ≠ 0 and I - s·Dk·D near singular).
    """
    P, K, sgn = plant, controller, float(measurement_sign)
    n, m = P.B.shape
    p = P.C.shape[0]
    if K.B.shape[1] != p or K.C.shape[0] != m:
        raise DesignError(f"sampled_loop: the controller maps {K.B.shape[1]} inputs to "
                          f"{K.C.shape[0]} outputs; the plant has {p} outputs and {m} "
                          "inputs")
    L = np.eye(m) - sgn * K.D @ P.D
    if np.any(K.D) and np.any(P.D):
        cond = np.linalg.cond(L)
        if not cond < ILL_POSED_CONDITION:
            raise DesignError(f"sampled_loop: the algebraic loop is ill-posed: I - Dk·D "
                              f"has condition number {cond:.3g} (above "
                              f"{ILL_POSED_CONDITION:.0e}); add a delay sample or "
                              "change the controller's feedthrough")
    Ux = np.linalg.solve(L, sgn * K.D @ P.C)
    Uc = np.linalg.solve(L, K.C)
    return np.block([[P.A + P.B @ Ux, P.B @ Uc],
                     [sgn * K.B @ (P.C + P.D @ Ux), K.A + sgn * K.B @ P.D @ Uc]])


def loop_with_poles(A_cl, plant: DiscreteStateSpace, controller: DiscreteStateSpace,
                    poles, *, measurement_sign: float = 1.0) -> SampledLoop:
    """A ``SampledLoop`` from its matrix and its poles, computed by the caller.

    For a caller that decomposes A_cl anyway (``simulate.sampled_system`` takes its
    eigenvectors): the eigenvalues of that decomposition are the poles, and A_cl is not
    decomposed twice.

    Parameters
    ----------
    A_cl : (nz, nz) ndarray
        The loop's matrix (``loop_matrix``).
    plant : DiscreteStateSpace
        The plant's ZOH equivalent.
    controller : DiscreteStateSpace
        The controller with its delay.
    poles : (nz,) array_like of complex
        The eigenvalues of A_cl, in any order.
    measurement_sign : float
        +1 or -1, as for ``loop_matrix``.

    Returns
    -------
    SampledLoop
        The poles by decreasing modulus, the largest modulus and the least damping ratio.
    """
    poles = np.asarray(poles, dtype=complex)
    if poles.shape != (A_cl.shape[0],):
        raise DesignError(f"loop_with_poles: expected {A_cl.shape[0]} poles, got "
                          f"{poles.shape}")
    poles = poles[np.argsort(-np.abs(poles), kind="stable")]
    zeta = z_damping(poles, controller.dt)
    i = int(np.argmin(zeta)) if zeta.size else 0
    return SampledLoop(A=A_cl, dt=controller.dt, plant=plant, controller=controller,
                       measurement_sign=float(measurement_sign), poles=poles,
                       max_modulus=float(np.abs(poles).max()) if poles.size else 0.0,
                       min_damping=float(zeta[i]) if zeta.size else 1.0,
                       least_damped=complex(poles[i]) if poles.size else 0j)


def sampled_check(loop: SampledLoop, continuous_poles, *, states=None,
                  advice=None) -> Check:
    """Whether the sampled loop keeps the stability the continuous loop has.

    Parameters
    ----------
    loop : SampledLoop
        The sampled-data loop.
    continuous_poles : array_like
        Poles [rad/s] of the same controller's continuous loop on the same plant.
    states : RotorStates, optional
        The rotor's DOFs in the loop's plant part (``ambctl.loop_modes.rotor_states``),
        to say which mode is unstable: its frequency (on its own branch, not its alias),
        whirl and the station where it is largest.
    advice : callable, optional
        ``(LoopPole) -> str``: what to change, given the most unstable pole
        (``ambctl.advice.mode_advice``), added to the detail when the check fails.

    Returns
    -------
    Check
        ``sampled_loop_stable``: fails when the continuous loop is stable and the
        sampled one is not (a design that the sample rate or the delay loses); the
        detail then names the unstable mode (``ambctl.loop_modes.instability_text``)
        and, with ``advice``, what to change.
    """
    cont_stable = bool(np.all(np.real(continuous_poles) < 0))
    detail = (f"largest |z| = {loop.max_modulus:.6f} at {1 / loop.dt:g} Hz, least damping "
              f"{loop.min_damping:.4g}; continuous loop "
              f"{'stable' if cont_stable else 'unstable'}")
    if not loop.stable:
        from ..loop_modes import instability_text, spectrum

        spec = spectrum(loop.A, states, offset=0, dt=loop.dt)
        text = instability_text(spec, states)
        if text:
            detail += f"; {text}"
        if advice is not None and cont_stable and spec.unstable.size:
            extra = advice(spec.pole(int(spec.unstable[0]), states))
            if extra:
                detail += f"; {extra}"
    return Check("sampled_loop_stable", loop.stable or not cont_stable, detail)


@dataclass(frozen=True)
class NyquistReport:
    """The sample rate against the modelled modes.

    Parameters
    ----------
    rate_hz : float
        Sample rate [Hz].
    nyquist_hz : float
        rate_hz / 2 [Hz].
    highest_mode_hz : float
        Highest modal frequency [Hz] (NaN without oscillatory modes).
    margin : float
        nyquist_hz / highest_mode_hz: above 1 when every mode is below Nyquist.
    modes_above_nyquist_hz : (k,) ndarray
        The modal frequencies [Hz] above the Nyquist frequency, ascending.
    """

    rate_hz: float
    nyquist_hz: float
    highest_mode_hz: float
    margin: float
    modes_above_nyquist_hz: np.ndarray

    def __post_init__(self):
        _freeze(self)

    @property
    def warning(self) -> str | None:
        """A warning naming the modes above the Nyquist frequency; None if there are none."""
        f = self.modes_above_nyquist_hz
        if not f.size:
            return None
        return (f"{f.size} mode{'s' if f.size > 1 else ''} above the Nyquist frequency "
                f"{self.nyquist_hz:g} Hz of the {self.rate_hz:g} Hz rate: "
                f"{', '.join(f'{x:.0f}' for x in f)} Hz; sampled, each appears at its "
                "alias |f - k·rate| (and its damping ratio there is scaled by f/f_alias)")


def nyquist_check(rate_hz: float, *, poles=None, mode_hz=None) -> NyquistReport:
    """How far the sample rate is from the Nyquist frequency of the highest mode.

    Parameters
    ----------
    rate_hz : float
        Sample rate [Hz].
    poles : array_like, optional
        Continuous plant poles [rad/s]; a mode's frequency is the damped one, |Im s|/2π
        (it sets the angle of z = exp(sT), so it is what aliases). Real poles are not
        modes.
    mode_hz : array_like, optional
        Modal frequencies [Hz] instead of poles. Give exactly one of the two.

    Returns
    -------
    NyquistReport
        Nyquist frequency, highest mode, their ratio and the modes above Nyquist.
    """
    if (poles is None) == (mode_hz is None):
        raise DesignError("nyquist_check: give exactly one of poles and mode_hz")
    if not (np.isfinite(rate_hz) and rate_hz > 0):
        raise DesignError(f"nyquist_check: rate_hz: expected a positive number [Hz], "
                          f"got {rate_hz!r}")
    if poles is not None:
        s = np.asarray(poles, dtype=complex).ravel()
        f = s.imag[s.imag > 0] / (2 * np.pi)
    else:
        f = np.abs(np.asarray(mode_hz, dtype=float).ravel())
    f = np.sort(f)
    nyq = rate_hz / 2
    top = float(f[-1]) if f.size else float("nan")
    return NyquistReport(rate_hz=float(rate_hz), nyquist_hz=nyq, highest_mode_hz=top,
                         margin=nyq / top if f.size else float("inf"),
                         modes_above_nyquist_hz=f[f > nyq])
