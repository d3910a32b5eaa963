"""Shared pieces of the LMI syntheses: plant balancing, the solver call, and the
controller change of variables of Scherer, Gahinet & Chilali (1997).

With the closed-loop Lyapunov matrix P = [[X, U], [U', *]], P⁻¹ = [[Y, V], [V', *]],
U V' = I - X Y, and the new variables

    Â = X(A + B2 D_K C2)Y + U B_K C2 Y + X B2 C_K V' + U A_K V',
    B̂ = X B2 D_K + U B_K,   Ĉ = D_K C2 Y + C_K V',   D̂ = D_K,

the bounded-real and H2 conditions become LMIs in (X, Y, Â, B̂, Ĉ, D̂) (D22 = 0), and
the controller follows back exactly (``controller_from_variables``).

References
----------
.. [1] C. Scherer, P. Gahinet, M. Chilali, "Multiobjective output-feedback control via
   LMI optimization", IEEE Trans. Automatic Control 42 (1997) 896-911.
.. [2] P. Gahinet, P. Apkarian, "A linear matrix inequality approach to H∞ control",
   Int. J. Robust Nonlinear Control 4 (1994) 421-448.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from types import MappingProxyType

import numpy as np
import scipy.linalg as sla

from ..errors import DesignError
from ..types import Controller, _freeze
from .generalized import GeneralizedPlant

SOLVERS = ("CLARABEL", "SCS")
#: options per solver. CLARABEL on one thread: 90 instead of 120 ms per iteration on
#: the order-20 projection SDP on these 2 cores (measured). Capping its iterations at 60
#: made order-20 designs no faster and their γ 0.5 % worse.
SOLVER_OPTIONS = MappingProxyType({"CLARABEL": MappingProxyType({"max_threads": 1})})
#: CLARABEL's tolerances for the γ minimisation: 1e-5 on the gap instead of 1e-8 stops
#: it about 20 iterations earlier on rotor plants, with γ within 0.1 % of the tighter
#: solve (measured; the controller is built at a bound backed off by 1-2 % anyway)
GAMMA_TOLERANCES = MappingProxyType({"CLARABEL": MappingProxyType(
    {"tol_gap_rel": 1e-5, "tol_gap_abs": 1e-6, "tol_feas": 1e-6})})
#: the conditioning SDP needs a well-centred feasible point, not an accurate optimum:
#: a gap tolerance of 1e-3 (instead of 1e-8) halved its time on the order-20 rotor plant
#: (1e-2 let the rebuilt spindle controller end up at its bound's tolerance)
CONDITIONING_OPTIONS = MappingProxyType({"CLARABEL": MappingProxyType(
    {"tol_gap_rel": 1e-3, "tol_gap_abs": 1e-4, "tol_feas": 1e-6})})


@dataclass(frozen=True)
class FrequencyScaled:
    """A plant in scaled frequency, P~(s) = P(α s).

    Parameters
    ----------
    plant : GeneralizedPlant
        P~.
    alpha : float
        α [rad/s].
    """

    plant: GeneralizedPlant
    alpha: float


@dataclass(frozen=True)
class Balanced:
    """A plant after the state transformation that makes two Lyapunov-type solutions
    (R-like and S-like) equal and diagonal.

    Parameters
    ----------
    plant : GeneralizedPlant
        The transformed plant (the original one when ``done`` is false).
    sigma : ndarray
        The diagonal both solutions become (ones when ``done`` is false).
    done : bool
        False when the solutions were not positive definite (or, for
        ``riccati_balance``, a Riccati equation had no stabilising solution).
    """

    plant: GeneralizedPlant
    sigma: np.ndarray
    done: bool

    def __post_init__(self):
        _freeze(self)


def balance(P):
    """Balance the plant's states diagonally (a similarity: every norm is unchanged).

    Parameters
    ----------
    P : GeneralizedPlant
        The plant.

    Returns
    -------
    GeneralizedPlant
        The plant in the states x~ = diag(d)⁻¹ x, d from LAPACK's balancing of
        [[A, B], [C, 0]].
    """
    B = np.hstack([P.B1, P.B2])
    C = np.vstack([P.C1, P.C2])
    n = P.order
    k = max(B.shape[1], C.shape[0])
    big = np.zeros((n + k, n + k))
    big[:n, :n], big[:n, n:n + B.shape[1]], big[n:n + C.shape[0], :n] = P.A, B, C
    _, (s, _) = sla.matrix_balance(big, permute=False, separate=True)
    d = s[:n]
    return replace(P, A=P.A / d[:, None] * d[None, :], B1=P.B1 / d[:, None],
                   B2=P.B2 / d[:, None], C1=P.C1 * d[None, :], C2=P.C2 * d[None, :])


def frequency_scale(P):
    """Scale frequency so that the plant's fastest pole is at 1 rad/s: P~(s) = P(αs).

    A → A/α, B → B/√α, C → C/√α (D unchanged): the H∞ norm is unchanged, the H2 norm
    divided by √α. The LMI data then have entries of order one beside the identity
    blocks. On the order-20 AMB rotor plant (poles from 0.4 to 1e5 rad/s) the first,
    diagonally balanced projection solve stopped at γ = 15.9 without it and at 1.96
    with it (optimum 1.517); after a second, Lyapunov-balanced solve, 1.523 against
    1.5177 (measured).

    Parameters
    ----------
    P : GeneralizedPlant
        The plant.

    Returns
    -------
    FrequencyScaled
    """
    ev = np.abs(np.linalg.eigvals(P.A))
    alpha = float(ev.max()) if ev.size and ev.max() > 0 else 1.0
    r = 1.0 / np.sqrt(alpha)
    return FrequencyScaled(plant=replace(P, A=P.A / alpha, B1=P.B1 * r, B2=P.B2 * r,
                                         C1=P.C1 * r, C2=P.C2 * r), alpha=alpha)


def unscale_controller(K, alpha: float):
    """The controller K(s) = K~(s/α) of the plant P(s) from K~ designed for P(αs).

    Parameters
    ----------
    K : Controller
        K~.
    alpha : float
        The frequency scale of ``frequency_scale`` [rad/s].

    Returns
    -------
    Controller
    """
    r = np.sqrt(alpha)
    return replace(K, A=K.A * alpha, B=K.B * r, C=K.C * r)


def solve(problem, what: str, solvers=SOLVERS, options=None) -> None:
    """Solve a cvxpy problem with CLARABEL, then SCS; raise DesignError if infeasible.

    Parameters
    ----------
    problem : cvxpy.Problem
        The SDP.
    what : str
        What it is, for messages.
    solvers : sequence of str
        Solvers to try in turn.
    options : dict of str to dict, optional
        Options per solver for this problem, over ``SOLVER_OPTIONS``.
    """
    import cvxpy as cp

    last = None
    for solver in solvers:
        try:
            with warnings.catch_warnings():
                # an inaccurate solution is judged by the recomputed closed loop
                warnings.simplefilter("ignore", UserWarning)
                problem.solve(solver=solver, **{**SOLVER_OPTIONS.get(solver, {}),
                                                **(options or {}).get(solver, {})})
        except cp.error.SolverError:
            last = f"{solver} stopped on a numerical error"
            continue
        except (ValueError, ArithmeticError) as exc:
            last = f"{solver}: {exc}"
            continue
        # an inaccurate optimum is accepted: every result is verified downstream on the
        # recomputed closed loop
        if problem.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and \
                problem.value is not None and np.isfinite(problem.value):
            return
        last = f"{solver}: {problem.status}"
        if problem.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
            raise DesignError(f"the {what} are infeasible ({solver}): no controller meets "
                              f"the bound; raise the bound or relax the weights")
    raise DesignError(f"the {what} could not be solved ({last})")


def hinf_lmi(P, X, Y, Ah, Bh, Ch, Dh, gamma, form="symmetric"):
    """The bounded-real LMI in the change of variables (must be made < 0); the SDPs
    use it with Â eliminated (``split_hinf_lmis``).

    ``form="symmetric"`` has -γI on both the w and the z block (as the projection LMIs);
    ``form="mixed"`` has -I on w and -γ²I on z, the normalisation in which the H∞
    inequality implies the H2 Lyapunov inequality with the same matrix, so that a mixed
    design is feasible whenever the H∞ bound alone is (Scherer et al. 1997).

    Parameters
    ----------
    P : GeneralizedPlant
        The (balanced) plant.
    X, Y, Ah, Bh, Ch, Dh : ndarray or cvxpy expression
        The variables (see the module docstring).
    gamma : float or cvxpy expression
        The bound.
    form : str
        ``symmetric`` or ``mixed`` (see above).

    Returns
    -------
    cvxpy expression
        The symmetric LMI matrix.
    """
    import cvxpy as cp

    A, B1, B2, C1, C2 = P.A, P.B1, P.B2, P.C1, P.C2
    D11, D12, D21 = P.D11, P.D12, P.D21
    nw, nz = len(P.w), len(P.z)
    AY = A @ Y + B2 @ Ch
    XA = X @ A + Bh @ C2
    A0 = A + B2 @ Dh @ C2
    top = cp.bmat([[AY + AY.T, A0 + Ah.T], [Ah + A0.T, XA + XA.T]])
    Bc = cp.vstack([B1 + B2 @ Dh @ D21, X @ B1 + Bh @ D21])
    Cc = cp.hstack([C1 @ Y + D12 @ Ch, C1 + D12 @ Dh @ C2])
    Dc = D11 + D12 @ Dh @ D21
    gw, gz = (gamma, gamma) if form == "symmetric" else (1.0, gamma ** 2)
    M = cp.bmat([[top, Bc, Cc.T], [Bc.T, -gw * np.eye(nw), Dc.T],
                 [Cc, Dc, -gz * np.eye(nz)]])
    return 0.5 * (M + M.T)


def controller_from_variables(P, X, Y, Ah, Bh, Ch, Dh):
    """The controller from the change of variables.

    U V' = I - XY is split by an SVD into equally scaled factors.

    Parameters
    ----------
    P : GeneralizedPlant
        The (balanced) plant the variables belong to.
    X, Y, Ah, Bh, Ch, Dh : ndarray
        The solved variables (see the module docstring).

    Returns
    -------
    Controller
        u = K(s) y for P (and for every plant P is a state transformation of).
    """
    n = P.order
    Uu, sv, Vt = np.linalg.svd(np.eye(n) - X @ Y)
    U = Uu * np.sqrt(sv)[None, :]
    V = Vt.T * np.sqrt(sv)[None, :]
    A, B2, C2 = P.A, P.B2, P.C2
    Dk = Dh
    Vinv_t = np.linalg.inv(V).T
    Ck = (Ch - Dk @ C2 @ Y) @ Vinv_t
    Bk = np.linalg.solve(U, Bh - X @ B2 @ Dk)
    Ak = np.linalg.solve(U, Ah - X @ (A + B2 @ Dk @ C2) @ Y - U @ Bk @ C2 @ Y
                         - X @ B2 @ Ck @ V.T) @ Vinv_t
    return Controller(kind="hinf", A=Ak, B=Bk, C=Ck, D=Dk, inputs=tuple(P.y),
                      outputs=tuple(P.u), input_units=P.y_units, output_units=P.u_units)


def riccati_balance(P, eps: float = 1e-8):
    """Balance the states on the H2 (LQG) Riccati solutions, a cheap stand-in for the
    projection LMIs' own R and S (R ~ the filter solution, S ~ the control solution).

    Singular plants (D12 or D21 rank deficient, states that z does not see) are
    regularised by ``eps`` relative to the data's scale.

    Parameters
    ----------
    P : GeneralizedPlant
        The (diagonally balanced, frequency-scaled) plant.
    eps : float
        Relative regularisation.

    Returns
    -------
    Balanced
        Not ``done`` if a Riccati equation has no stabilising solution.
    """
    A, B1, B2, C1, C2 = P.A, P.B1, P.B2, P.C1, P.C2
    n = P.order

    def care(a, b, q, r, s):
        r = r + eps * max(1.0, float(np.trace(r))) * np.eye(r.shape[0])
        q = q + eps * max(1.0, float(np.abs(q).max(initial=0.0))) * np.eye(n)
        return sla.solve_continuous_are(a, b, q, r, s=s)

    try:
        Xc = care(A, B2, C1.T @ C1, P.D12.T @ P.D12, C1.T @ P.D12)
        Yf = care(A.T, C2.T, B1 @ B1.T, P.D21 @ P.D21.T, B1 @ P.D21.T)
    except (np.linalg.LinAlgError, ValueError):
        return Balanced(plant=P, sigma=np.ones(n), done=False)
    if not (np.all(np.isfinite(Xc)) and np.all(np.isfinite(Yf))):
        return Balanced(plant=P, sigma=np.ones(n), done=False)
    scale = eps * max(np.abs(Xc).max(), np.abs(Yf).max(), 1e-300)
    return lyapunov_balance(P, Yf + scale * np.eye(n), Xc + scale * np.eye(n))


def lyapunov_balance(P, R, S):
    """Transform the states so that R and S (Y- and X-like solutions) become equal and
    diagonal: with R = L L' and L'SL = U Σ² U', T = L U Σ^(-1/2) gives T⁻¹RT⁻ᵀ = T'ST = Σ.

    Parameters
    ----------
    P : GeneralizedPlant
        The plant.
    R, S : ndarray
        Positive definite solutions of the projection LMIs.

    Returns
    -------
    Balanced
        The plant in x~ = T⁻¹ x and σ; not ``done`` if R or S is not positive
        definite.
    """
    R, S = 0.5 * (R + R.T), 0.5 * (S + S.T)
    n = R.shape[0]
    try:
        L = np.linalg.cholesky(R)
    except np.linalg.LinAlgError:
        return Balanced(plant=P, sigma=np.ones(n), done=False)
    w, U = np.linalg.eigh(L.T @ S @ L)
    if np.any(w <= 0):
        return Balanced(plant=P, sigma=np.ones(n), done=False)
    T = L @ U @ np.diag(w ** -0.25)
    Ti = np.linalg.inv(T)
    return Balanced(plant=replace(P, A=Ti @ P.A @ T, B1=Ti @ P.B1, B2=Ti @ P.B2,
                                  C1=P.C1 @ T, C2=P.C2 @ T),
                    sigma=np.sqrt(w), done=True)


def _split_blocks(P, X, Y, Bh, Ch, Dh, gamma, form, hstack, bmat):
    """The blocks of the bounded-real LMI that ``split_hinf_lmis`` and ``free_block``
    share, rows ordered (ξ1, ξ2, r), r = (w, z): M_1r, M_2r and M_rr, built with the
    given stacking functions (cvxpy's for the SDP, numpy's for solved values)."""
    B1, B2, C1, C2, D12, D21 = P.B1, P.B2, P.C1, P.C2, P.D12, P.D21
    gw, gz = (gamma, gamma) if form == "symmetric" else (1.0, gamma ** 2)
    Dc = P.D11 + D12 @ Dh @ D21
    Mrr = bmat([[-gw * np.eye(len(P.w)), Dc.T], [Dc, -gz * np.eye(len(P.z))]])
    M1r = hstack([B1 + B2 @ Dh @ D21, (C1 @ Y + D12 @ Ch).T])
    M2r = hstack([X @ B1 + Bh @ D21, (C1 + D12 @ Dh @ C2).T])
    return M1r, M2r, Mrr


def split_hinf_lmis(P, X, Y, Bh, Ch, Dh, gamma, form="symmetric"):
    """The bounded-real LMI of ``hinf_lmi`` with Â eliminated: two LMIs that share D̂.

    Â enters only the (ξ2, ξ1) block, and freely, so the LMI holds for some Â iff it
    holds with the ξ2 rows and columns deleted (a state-feedback-like LMI in Y, Ĉ, D̂)
    and with the ξ1 ones deleted (a filter-like LMI in X, B̂, D̂); ``free_block`` gives
    an Â for which it then holds.

    Parameters
    ----------
    P : GeneralizedPlant
        The (balanced) plant.
    X, Y, Bh, Ch, Dh : ndarray or cvxpy expression
        The variables (see the module docstring).
    gamma : float
        The bound.
    form : str
        ``symmetric`` or ``mixed``, as in ``hinf_lmi``.

    Returns
    -------
    tuple of cvxpy expression
        The two symmetric LMI matrices (each must be made < 0).
    """
    import cvxpy as cp

    M1r, M2r, Mrr = _split_blocks(P, X, Y, Bh, Ch, Dh, gamma, form, cp.hstack, cp.bmat)
    AY = P.A @ Y + P.B2 @ Ch
    XA = X @ P.A + Bh @ P.C2
    out = []
    for top, r in ((AY + AY.T, M1r), (XA + XA.T, M2r)):
        M = cp.bmat([[top, r], [r.T, Mrr]])
        out.append(0.5 * (M + M.T))
    return tuple(out)


def free_block(P, X, Y, Bh, Ch, Dh, gamma, form="symmetric"):
    """Â for solved X, Y, B̂, Ĉ, D̂ of ``split_hinf_lmis``.

    With the LMI's rows ordered (ξ1, ξ2, r), r = (w, z), the (ξ2, ξ1) block
    K = Â + (A + B2 D̂ C2)' is chosen as M_2r M_rr⁻¹ M_r1: the Schur complement of M_rr
    is then block diagonal, its blocks those of the two split LMIs, so the full LMI
    holds with their margins.

    Parameters
    ----------
    P : GeneralizedPlant
        The plant.
    X, Y, Bh, Ch, Dh : ndarray
        The solved variables.
    gamma : float
        The bound.
    form : str
        ``symmetric`` or ``mixed``, as in ``hinf_lmi``.

    Returns
    -------
    ndarray
        Â.
    """
    M1r, M2r, Mrr = _split_blocks(P, X, Y, Bh, Ch, Dh, gamma, form, np.hstack, np.block)
    K = M2r @ np.linalg.solve(Mrr, M1r.T)
    return K - (P.A + P.B2 @ Dh @ P.C2).T


def conditioned_controller(P, gamma, sigma, *, fixed: str = "Y",
                           bound_factor: float = 10.0, eps: float = 1e-6):
    """H∞ controller at a bound from the change-of-variables LMI, well conditioned.

    The plant is the one ``lyapunov_balance`` made from the γ-optimal R and S, so that
    both are diag(σ). One of the two Lyapunov-type variables is kept there (``fixed``:
    Y, the R side, or X, the S side) and the other, V, is solved for with the controller
    variables, maximising a with V ≥ a·diag(σ)⁻¹ (a ≥ 1; that is
    [[X, √a I], [√a I, Y]] ≥ 0: a larger a keeps I - XY away from singularity, where
    the rebuilt controller's poles run off to 1e7-1e9 rad/s) and trace(V) ≤ β n,
    β = bound_factor × max σ. With one side fixed, the coupling constraint is an n × n
    inequality instead of a 2n × 2n one; with Â eliminated (``split_hinf_lmis``), the
    bounded-real LMI is two of about half the size. On the order-20 rotor plant this
    SDP takes ~0.3 s against 2.5 s with X, Y and Â all free, and the achieved γ is 1.3 %
    lower (measured).

    Parameters
    ----------
    P : GeneralizedPlant
        The (Lyapunov-balanced) plant.
    gamma : float
        The bound.
    sigma : ndarray
        The balanced solutions' diagonal (``lyapunov_balance``).
    fixed : str
        ``Y`` or ``X``: the side kept at diag(σ).
    bound_factor : float
        β relative to the largest σ.
    eps : float
        Margin of the strict bounded-real inequalities.

    Returns
    -------
    Controller
        For P (in P's frequency scale).
    """
    import cvxpy as cp

    n, nu, ny = P.order, len(P.u), len(P.y)
    sigma = np.asarray(sigma, dtype=float)
    V = cp.Variable((n, n), symmetric=True)
    Bh, Ch, Dh = cp.Variable((n, ny)), cp.Variable((nu, n)), cp.Variable((nu, ny))
    a = cp.Variable()
    if fixed == "Y":
        X, Y = V, np.diag(sigma)
    elif fixed == "X":
        X, Y = np.diag(sigma), V
    else:
        raise ValueError(f"fixed must be 'X' or 'Y', not {fixed!r}")
    L1, L2 = split_hinf_lmis(P, X, Y, Bh, Ch, Dh, gamma)
    beta = bound_factor * max(1.0, float(sigma.max()))
    cons = [L1 << -eps * np.eye(L1.shape[0]), L2 << -eps * np.eye(L2.shape[0]),
            V - a * np.diag(1.0 / sigma) >> 0, a >= 1, cp.trace(V) <= beta * n]
    # CLARABEL only: where it fails here (singular plants close to the optimum), SCS
    # took 4 s for an inaccurate answer that failed the check; the next back-off step
    # (or the other side fixed) is cheaper
    solve(cp.Problem(cp.Maximize(a), cons), "H∞ change-of-variables LMIs",
          solvers=("CLARABEL",), options=CONDITIONING_OPTIONS)
    Xv = V.value if fixed == "Y" else np.diag(sigma)
    Yv = np.diag(sigma) if fixed == "Y" else V.value
    Ah = free_block(P, Xv, Yv, Bh.value, Ch.value, Dh.value, gamma)
    return controller_from_variables(P, Xv, Yv, Ah, Bh.value, Ch.value, Dh.value)
