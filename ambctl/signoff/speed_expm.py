"""Matrix exponentials along the speed: exp(M0 + Ω M1) at many speeds Ω from a few.

A sampled loop on a gyroscopic rotor needs the ZOH plant at every speed: one matrix
exponential of the (balanced) block matrix M(Ω) T = M0 + Ω M1 per speed, which dominates
the speed range and the unbalance response of a large model (Houlston example 2 at
8 kHz: 324 x 324, about 25 ms each, 200 of them for the unbalance response). M(Ω) is
affine in Ω, so E(Ω) = exp(M0 + Ω M1) is an entire function of Ω, and on an interval
[Ω_lo, Ω_hi] its Chebyshev series converges faster than geometrically: E is interpolated
on Chebyshev-Lobatto points, τ_j = cos(π j / (N - 1)), Ω = c + r τ (c the interval's
centre, r its half width), N = 9, 17, 33, ... (each set nested in the next, so a doubling
computes only the new points), until the last two Chebyshev coefficients are below
``TAIL`` of the largest |E| (the usual estimate of the interpolation error, as chebfun's;
the coefficients fall like (r ‖M1‖)^k / k! once k exceeds r ‖M1‖, down to the level of
the exponentials' rounding, a few 1e-14 of the largest |E|: Houlston example 2 at 8 kHz,
0-30 000 rpm, reaches it at the tenth coefficient, so 17 points do). The interpolant is
then checked against a direct exponential at the speed asked for farthest from any
point (relative to the largest |E|, within ``CHECK``); if it is not, or if interpolating
would not need fewer exponentials than the speeds asked for, every speed gets its own
exponential, as before.

The interpolation error (the sum of the coefficients left out, of the order of the
rounding of the exponentials it is built from: a few 1e-14 to 1e-13 of the largest
entry) is close to the exponential's own rounding, so what the parts report does not
change beyond that; ``tests/test_speed_expm.py`` compares it with
direct exponentials.

References
----------
.. [1] L. N. Trefethen, Approximation Theory and Approximation Practice, SIAM, 2013,
   chs. 3, 8 (Chebyshev interpolation, convergence for analytic and entire functions).
.. [2] N. J. Higham, Functions of Matrices, SIAM, 2008, ch. 10 (scaling and squaring).
"""

from __future__ import annotations

import numpy as np

#: the last two Chebyshev coefficients at most this fraction of max |E| (the
#: coefficients of exponentials computed in double precision level off at a few 1e-14
#: of max |E|: their rounding; measured on Houlston example 2 at 8 kHz)
TAIL = 1e-12
#: the check against a direct exponential: at most this fraction of max |E|
CHECK = 1e-12
#: the most interpolation points tried (beyond, direct exponentials)
MAX_POINTS = 65
#: fewest speeds for which interpolating is tried
MIN_SPEEDS = 12


def _expm(stack: np.ndarray, batch: int, turn=None) -> np.ndarray:
    import scipy.linalg as sla

    fn = sla.expm if turn is None else turn.expm
    return np.concatenate([fn(stack[k:k + batch])
                           for k in range(0, stack.shape[0], batch)])


def isotropic_turn(M0: np.ndarray, M1: np.ndarray, dofs, top: float):
    """The quarter turn (``loop_modes.QuarterTurn``) with which both M0 and M1 commute,
    plant state [q; q'] first, or None: then ``expm_along(..., turn=...)`` computes each
    exponential from its half (a complex one of half the size).

    Parameters
    ----------
    M0, M1 : (k, k) ndarray
        As for ``expm_along``.
    dofs : sequence of str
        The names of q.
    top : float
        The highest speed [rad/s] (J_k is solved on M0 + top M1).

    Returns
    -------
    QuarterTurn or None
    """
    from ..loop_modes import ISOTROPY_TOL, quarter_turn

    turn = quarter_turn(M0 + top * M1, dofs, offset=0)
    if turn is None:
        return None
    ok = all(turn.commutator(M) <= ISOTROPY_TOL for M in (M0, M1) if np.any(M))
    return turn if ok else None


def _coefficients(values: np.ndarray) -> np.ndarray:
    """Chebyshev coefficients of the interpolant through values at the Lobatto points
    τ_j = cos(π j / (N - 1)) (DCT-I along the first axis)."""
    import scipy.fft

    N = values.shape[0]
    c = scipy.fft.dct(values, type=1, axis=0) / (N - 1)
    c[0] /= 2
    c[-1] /= 2
    return c


def expm_along(M0: np.ndarray, M1: np.ndarray, speeds, *, batch: int = 8, turn=None):
    """exp(M0 + Ω M1) at each speed, interpolated in Ω where that is accurate.

    Parameters
    ----------
    M0, M1 : (k, k) ndarray
        The constant and the speed's part [per (rad/s)] of the (balanced, dimensionless)
        matrix.
    speeds : (S,) array_like
        Ω [rad/s], any order.
    batch : int
        Exponentials computed together (a stack) at most.
    turn : QuarterTurn, optional
        A quarter turn with which M0 and M1 commute (``isotropic_turn``): each
        exponential from its half (``QuarterTurn.expm``), the same to rounding.

    Returns
    -------
    callable
        ``at(i)``: an (len(i), k, k) stack of the exponentials at ``speeds[i]`` (an index
        array or slice); with the attributes ``points`` (the exponentials computed to build
        it, the check included) and ``interpolated`` (False: one exponential per speed).
    """
    W = np.asarray(speeds, dtype=float)
    M0, M1 = np.asarray(M0, float), np.asarray(M1, float)
    k = M0.shape[0]
    lo, hi = (float(W.min()), float(W.max())) if W.size else (0.0, 0.0)
    centre, half = (hi + lo) / 2, (hi - lo) / 2

    def direct(w):
        return _expm(M0[None] + np.asarray(w, float)[:, None, None] * M1[None], batch,
                     turn)

    def plain(idx):
        return direct(W[idx].reshape(-1))

    def done(fn, points, interpolated):
        fn.points, fn.interpolated = points, interpolated
        return fn

    if W.size < MIN_SPEEDS or half <= 0 or not np.any(M1):
        return done(plain, 0, False)
    N, values = 9, None
    while N <= min(MAX_POINTS, W.size // 2):
        tau = np.cos(np.pi * np.arange(N) / (N - 1))
        if values is None:
            values = direct(centre + half * tau)
        else:                                   # the old points are the even ones
            new = np.empty((N, k, k))
            new[0::2] = values
            new[1::2] = direct(centre + half * tau[1::2])
            values = new
        scale = float(np.abs(values).max())
        coef = _coefficients(values)
        tail = max(float(np.abs(coef[-1]).max()), float(np.abs(coef[-2]).max()))
        if tail <= TAIL * scale:
            break
        N = 2 * N - 1
    else:
        return done(plain, 0 if values is None else values.shape[0], False)
    flat = coef.reshape(N, -1)

    def interpolated(idx):
        t = (W[idx].reshape(-1) - centre) / half
        T = np.cos(np.arange(N)[None, :] * np.arccos(np.clip(t, -1.0, 1.0))[:, None])
        return (T @ flat).reshape(-1, k, k)

    # the check: the speed asked for farthest from every point
    tau_w = (W - centre) / half
    far = int(np.argmax(np.min(np.abs(tau_w[:, None] - tau[None, :]), axis=1)))
    exact = direct(W[far:far + 1])[0]
    if np.abs(interpolated(np.array([far]))[0] - exact).max() > CHECK * scale:
        return done(plain, N + 1, False)
    return done(interpolated, N + 1, True)
