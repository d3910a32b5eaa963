"""The eq.-(7) cost of any state-feedback controller, exactly, by a Lyapunov equation.

Every controller is evaluated on the same cost (Houlston et al. eq. 7),

    J = 1/2 ∫₀^∞ x_a'Q_a x_a + v'S v dt,   x_a = [u; x],  v = du/dt,

from the same initial plant state. For ``lqr_rate`` the force is a state and starts from
u(0) (zero unless given); for ``lqr`` the force is u = -G x, so it jumps to -G x(0) at
t = 0 and v = -G (A - BG) x. With the closed loop z' = A_cl z, x_a = T z and v = V z,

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
from .types import Check, Controller, Cost, Evaluation, Weights

#: relative Riccati residual above which a design is reported as failed (a wrong gain
#: leaves O(1); ill-conditioned rotor models reach about 1e-8 here)
RICCATI_TOLERANCE = 1e-6


def cost_weight(controller: Controller, weights: Weights) -> np.ndarray:
    """The eq.-(7) integrand's weight in closed-loop coordinates, T'Q_a T + V'S V.

    Parameters
    ----------
    controller : Controller
        Its closed loop gives T (to x_a) and V (to the force rate v).
    weights : Weights
        Q, R and S (S = 0 when None).

    Returns
    -------
    (nz, nz) ndarray
        The symmetric weight W of z'Wz.
    """
    cl = controller.closed_loop
    T, V = cl.to_augmented, cl.to_rate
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


def quadratic_cost(controller: Controller, weights: Weights, x0, u0=None) -> Cost:
    """Exact eq.-(7) cost of a controller from plant state x0 (and force u0).

    Parameters
    ----------
    controller : Controller
        A controller whose closed loop is stable.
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
    cl = controller.closed_loop
    m = cl.to_rate.shape[0]
    u0 = np.zeros(m) if u0 is None else np.asarray(u0, dtype=float)
    z0 = cl.initial_state(np.asarray(x0, dtype=float), u0)
    X = observability_lyap(cl.A, cost_weight(controller, weights))
    return Cost(J=float(0.5 * z0 @ X @ z0), lyapunov=X, initial_state=z0)


def stability_margin(poles: np.ndarray) -> float:
    """Largest real part of the poles.

    Parameters
    ----------
    poles : ndarray
        Poles [rad/s].

    Returns
    -------
    float
        max Re(p) [1/s]; negative means stable.
    """
    return float(np.max(poles.real))


def is_stable(poles: np.ndarray) -> bool:
    """Whether every pole is strictly in the left half plane.

    Parameters
    ----------
    poles : ndarray
        Poles [rad/s].

    Returns
    -------
    bool
        True when every real part is below -1e-12 · max(1, max |p|): a few hundred times
        the rounding of the eigenvalues (about eps · ‖A‖), so numerically zero poles are
        rejected while a slow genuine pole beside a fast one is not (the Skogestad
        Example 2.11 loop: a pole at -1e-3 beside one at 1.1e8 rad/s).
    """
    scale = max(1.0, float(np.max(np.abs(poles)))) if poles.size else 1.0
    return bool(poles.size == 0 or stability_margin(poles) < -1e-12 * scale)


def evaluate(controller: Controller, weights: Weights, x0=None, u0=None) -> Evaluation:
    """Check a controller (stability, Riccati residual) and compute its cost.

    Parameters
    ----------
    controller : Controller
        The design to check.
    weights : Weights
        Weights of the cost every controller is compared on.
    x0 : (n,) array_like, optional
        Initial plant state; without it no cost is computed.
    u0 : (m,) array_like, optional
        Initial force (``lqr_rate`` only).

    Returns
    -------
    Evaluation
        The controller with its exact cost (None without x0 or for an unstable loop) and
        its checks.
    """
    poles = controller.closed_loop.poles
    stable = is_stable(poles)
    checks = [
        Check("closed_loop_stable", stable,
              f"largest closed-loop real part {stability_margin(poles):.6g} 1/s (must be < 0)"),
        Check("riccati_residual", controller.riccati_residual < RICCATI_TOLERANCE,
              f"relative Riccati residual {controller.riccati_residual:.3g} "
              f"(limit {RICCATI_TOLERANCE:.0e})"),
    ]
    cost = None
    if stable and x0 is not None:
        cost = quadratic_cost(controller, weights, x0, u0)
        checks.append(Check("cost_finite", bool(np.isfinite(cost.J) and cost.J >= 0),
                            f"J = {cost.J:.6g}"))
    return Evaluation(controller=controller, cost=cost, checks=tuple(checks))


def full_model_loop(controller: Controller, full, projection: np.ndarray) -> np.ndarray:
    """Closed-loop state matrix of a reduced-model state feedback on the full model.

    The reduced state is x_r = P x_full (P the reduction's projection), so the law acts
    on the full model as u = -G P x (``lqr``) or du/dt = -G [u; P x] (``lqr_rate``).

    Parameters
    ----------
    controller : Controller
        A design on the reduced plant.
    full : Plant
        The full (unreduced) plant.
    projection : (r, n) ndarray
        P.

    Returns
    -------
    ndarray
        The full closed loop's state matrix (n, n) or (m + n, m + n).
    """
    G = controller.gain
    if controller.kind == "lqr":
        return full.A - full.B @ G @ projection
    m = full.n_inputs
    return np.block([[-G[:, :m], -G[:, m:] @ projection], [full.B, full.A]])


def full_model_check(controller: Controller, full, projection: np.ndarray) -> Check:
    """Whether a reduced-model design stabilises the full model (spillover check).

    Parameters
    ----------
    controller : Controller
        A design on the reduced plant.
    full : Plant
        The full (unreduced) plant.
    projection : (r, n) ndarray
        x_r = P x_full.

    Returns
    -------
    Check
        ``full_model_stable``, with the largest real part and the smallest damping ratio
        of the full closed loop's poles.
    """
    return _full_model_check(np.linalg.eigvals(full_model_loop(controller, full,
                                                               projection)))


def _full_model_check(poles: np.ndarray) -> Check:
    """``full_model_stable`` from the full closed loop's poles, with the smallest damping."""
    mag = np.abs(poles)
    zeta = np.where(mag > 0, -poles.real / np.where(mag > 0, mag, 1.0), 1.0)
    return Check("full_model_stable", is_stable(poles),
                 f"on the full model ({len(poles)} states): largest real part "
                 f"{stability_margin(poles):.6g} 1/s, smallest damping ratio "
                 f"{float(np.min(zeta)):.4g}")


def output_feedback_full_loop(controller, full) -> np.ndarray:
    """Closed-loop state matrix of an output-feedback K(s) on the full rotor model.

    The controller sees the error e = -y (the sensors, for a zero reference) and commands
    u = K(s) e, as in the mixed-sensitivity plant it was designed on.

    Parameters
    ----------
    controller : OutputController
        K(s) = (A_K, B_K, C_K, D_K).
    full : Plant
        The full plant with its sensor matrix Cy.

    Returns
    -------
    ndarray
        [[A - B D_K Cy, B C_K], [-B_K Cy, A_K]].
    """
    K = controller
    C = full.Cy
    return np.block([[full.A - full.B @ K.D @ C, full.B @ K.C], [-K.B @ C, K.A]])


def output_feedback_full_check(controller, full) -> Check:
    """Whether an output-feedback design stabilises the full model (spillover check).

    Parameters
    ----------
    controller : OutputController
        The controller designed on the reduced model.
    full : Plant
        The full plant.

    Returns
    -------
    Check
        ``full_model_stable`` with the largest real part and smallest damping ratio.
    """
    return _full_model_check(np.linalg.eigvals(output_feedback_full_loop(controller, full)))
