"""The eq.-(7) cost of any controller, exactly, by a Lyapunov equation.

Every controller is evaluated on the same cost (Houlston et al. eq. 7),

    J = 1/2 ∫₀^∞ x_a'Q_a x_a + v'S v dt,   x_a = [u; x],  v = du/dt,

from the same initial plant state. For ``lqr_rate`` the force is a state and starts from
u(0) (zero unless given); for ``lqr`` the force is u = -G x, so it jumps to -G x(0) at
t = 0 and v = -G (A - BG) x. With the closed loop z' = A_cl z, x_a = T z and v = V z
(``ambctl.loop``, which closes every controller the same way),

    J = 1/2 z0' X z0,   A_cl'X + X A_cl + T'Q_a T + V'S V = 0.

When no S is given, S = 0 and J is the plain LQR cost of eq. (2).

The paper prints the integral without the factor 1/2 (161 for G_aug in example 1, where
J = 80.11); see the README.
"""

from __future__ import annotations

import control as ct
import numpy as np
import scipy.linalg as sla

from .design.weights import augmented_weight
from .linalg import is_stable, stability_margin
from .loop import ClosedLoop, close
from .types import Check, Controller, Cost, Evaluation, Plant, Weights

__all__ = ["RICCATI_TOLERANCE", "cost_weight", "evaluate", "full_loop_poles", "full_model_check",
           "is_stable", "observability_lyap", "quadratic_cost", "stability_margin",
           "with_cost"]

#: relative Riccati residual above which a design is reported as failed (a wrong gain
#: leaves O(1); ill-conditioned rotor models reach about 1e-8 here)
RICCATI_TOLERANCE = 1e-6


def cost_weight(loop: ClosedLoop, weights: Weights) -> np.ndarray:
    """The eq.-(7) integrand's weight in closed-loop coordinates, T'Q_a T + V'S V.

    Parameters
    ----------
    loop : ClosedLoop
        Gives T (to x_a) and V (to the force rate v).
    weights : Weights
        Q, R and S (S = 0 when None).

    Returns
    -------
    (nz, nz) ndarray
        The symmetric weight W of z'Wz.
    """
    T, V = loop.to_augmented, loop.to_rate
    W = T.T @ augmented_weight(weights) @ T
    if weights.S is not None:
        W = W + V.T @ weights.S @ V
    return 0.5 * (W + W.T)


def observability_lyap(A: np.ndarray, W: np.ndarray) -> np.ndarray:
    """X solving A'X + X A + W = 0 (python-control/slycot), on the balanced A.

    Parameters
    ----------
    A : (n, n) ndarray
        A stable state matrix [1/s].
    W : (n, n) ndarray
        Symmetric weight.

    Returns
    -------
    (n, n) ndarray
        Symmetric X. The equation is solved for D⁻¹AD, D from
        ``scipy.linalg.matrix_balance`` (a rotor's states differ in scale by the square of
        its highest frequency), then X = D⁻¹ X~ D⁻¹ exactly.
    """
    _, (d, _) = sla.matrix_balance(A, permute=False, separate=True)
    As = A / d[:, None] * d[None, :]
    Ws = W * d[:, None] * d[None, :]
    Xs = np.asarray(ct.lyap(As.T, 0.5 * (Ws + Ws.T)))
    X = Xs / d[:, None] / d[None, :]
    return 0.5 * (X + X.T)


def quadratic_cost(loop: ClosedLoop, weights: Weights, x0, u0=None) -> Cost:
    """Exact eq.-(7) cost of a closed loop from plant state x0 (and force u0).

    Parameters
    ----------
    loop : ClosedLoop
        A stable closed loop (``ambctl.loop.close``).
    weights : Weights
        Q, R and S of the cost.
    x0 : (n,) array_like
        Initial plant state.
    u0 : (m,) array_like, optional
        Initial force, used when the force is a state (``lqr_rate``); zero by default.

    Returns
    -------
    Cost
        J [cost unit] with the Lyapunov solution and the initial closed-loop state.
    """
    m = loop.to_rate.shape[0]
    u0 = np.zeros(m) if u0 is None else np.asarray(u0, dtype=float)
    z0 = loop.initial_state(np.asarray(x0, dtype=float), u0)
    X = observability_lyap(loop.A, cost_weight(loop, weights))
    return Cost(J=float(0.5 * z0 @ X @ z0), lyapunov=X, initial_state=z0)


def evaluate(controller: Controller, plant: Plant, weights: Weights, x0=None,
             u0=None) -> Evaluation:
    """Close a state feedback on its design plant, check it and compute its cost.

    Parameters
    ----------
    controller : Controller
        A state-feedback design (its ``design`` holds the Riccati residual).
    plant : Plant
        The plant it was designed on.
    weights : Weights
        Weights of the cost every controller is compared on.
    x0 : (n,) array_like, optional
        Initial plant state; without it no cost is computed.
    u0 : (m,) array_like, optional
        Initial force (``lqr_rate`` only).

    Returns
    -------
    Evaluation
        The controller, its loop, its exact cost (None without x0 or for an unstable
        loop) and its checks.
    """
    loop = close(controller, plant)
    poles = loop.poles
    stable = is_stable(poles)
    residual = controller.design.riccati_residual
    checks = (
        Check("closed_loop_stable", stable,
              f"largest closed-loop real part {stability_margin(poles):.6g} 1/s (must be < 0)"),
        Check("riccati_residual", residual < RICCATI_TOLERANCE,
              f"relative Riccati residual {residual:.3g} (limit {RICCATI_TOLERANCE:.0e})"),
    )
    ev = Evaluation(controller=controller, loop=loop, cost=None, checks=checks)
    return ev if x0 is None else with_cost(ev, weights, x0, u0)


def with_cost(ev: Evaluation, weights: Weights, x0, u0=None) -> Evaluation:
    """The evaluation with its exact eq.-(7) cost and the check ``cost_finite``.

    Parameters
    ----------
    ev : Evaluation
        Any controller closed on the plant of ``weights`` (``ev.loop`` with its maps to
        x_a and v); unchanged when the loop is unstable.
    weights : Weights
        Q, R and S of the cost.
    x0 : (n,) array_like
        Initial plant state.
    u0 : (m,) array_like, optional
        Initial force (``lqr_rate`` only).

    Returns
    -------
    Evaluation
        With ``cost`` and the check ``cost_finite``.
    """
    from dataclasses import replace

    if not is_stable(ev.loop.poles):
        return ev
    cost = quadratic_cost(ev.loop, weights, x0, u0)
    check = Check("cost_finite", bool(np.isfinite(cost.J) and cost.J >= 0),
                  f"J = {cost.J:.6g}")
    return replace(ev, cost=cost, checks=ev.checks + (check,))


def full_model_check(controller: Controller, full: Plant,
                     projection: np.ndarray | None = None, *, rotor=None,
                     advice=None) -> Check:
    """Whether a design on the (reduced) plant stabilises the full model (spillover).

    Parameters
    ----------
    controller : Controller
        Any design on the reduced plant.
    full : Plant
        The full (unreduced) plant, with its sensors for output feedback.
    projection : (r, n) ndarray, optional
        x_r = P x_full, for state feedback (``ambctl.loop.close``).
    rotor : RotorModel, optional
        The FE model, to name the bearing, actuator or sensor where an unstable mode is
        largest.
    advice : callable, optional
        ``(LoopPole) -> str``: what to change, given the most unstable pole
        (``ambctl.advice.mode_advice``), added to a failure's detail.

    Returns
    -------
    Check
        ``full_model_stable``, with the largest real part and the smallest damping ratio
        of the full closed loop's poles (``full_loop_poles``: from the half-size problem
        of an isotropic loop); when it fails, which mode is unstable: its
        frequency, whirl and the station (node position [m], and the device there) where
        the plant part of its eigenvector is largest (``ambctl.loop_modes``), and the
        advice.
    """
    A = close(controller, full, projection=projection).A
    poles, turn = full_loop_poles(A, full, offset=controller.order)
    mag = np.abs(poles)
    zeta = np.where(mag > 0, -poles.real / np.where(mag > 0, mag, 1.0), 1.0)
    stable = is_stable(poles)
    detail = (f"on the full model ({len(poles)} states): largest real part "
              f"{stability_margin(poles):.6g} 1/s, smallest damping ratio "
              f"{float(np.min(zeta)):.4g}")
    if not stable:
        from .loop_modes import instability_text, rotor_states, spectrum

        states = rotor_states(full, rotor)
        spec = spectrum(A, states, offset=controller.order, isotropic=turn is not None,
                        turn=turn)
        text = instability_text(spec, states)
        if text:
            detail += f"; {text}"
        if advice is not None and spec.unstable.size:
            extra = advice(spec.pole(int(spec.unstable[0]), states))
            if extra:
                detail += f"; {extra}"
    return Check("full_model_stable", stable, detail)


def full_loop_poles(A: np.ndarray, full: Plant, *, offset: int):
    """The poles of a loop closed on the full model, from the half-size problem when the
    loop is isotropic (``ambctl.loop_modes.QuarterTurn``), else by ``numpy.linalg.eigvals``.

    Parameters
    ----------
    A : (N, N) ndarray
        The closed loop [1/s], the plant state x = [q; q'] from ``offset`` on
        (``ambctl.loop.close``: after the controller's states).
    full : Plant
        The full rotor plant (its DOF names say which states the quarter turn pairs; a
        plant that is not a rotor's, or a planar one, takes the general path).
    offset : int
        Index of x in the loop's state (the controller's order).

    Returns
    -------
    tuple of (N,) ndarray and QuarterTurn or None
        The poles [rad/s] (in no particular order), and the quarter turn with which A
        commutes to ``loop_modes.ISOTROPY_TOL`` ‖A‖_F (None: the general path was taken).
    """
    from .loop_modes import quarter_turn, rotor_states, split_eigvals

    states = rotor_states(full)
    turn = (quarter_turn(A, states.dofs, offset=offset)
            if states is not None and not states.planar else None)
    if turn is None:
        return np.linalg.eigvals(A), None
    return split_eigvals(A, turn), turn
