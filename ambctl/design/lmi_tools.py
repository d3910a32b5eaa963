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
from dataclasses import replace

import numpy as np
import scipy.linalg as sla

from ..errors import DesignError

SOLVERS = ("CLARABEL", "SCS")
#: options per solver (none: capping CLARABEL's iterations at 60 made order-20 designs
#: no faster and their γ 0.5 % worse, measured)
SOLVER_OPTIONS: dict[str, dict] = {}


def balance(P):
    """Balance the plant's states (a similarity: every norm is unchanged).

    Parameters
    ----------
    P : GeneralizedPlant
        The plant.

    Returns
    -------
    tuple
        (balanced plant, the diagonal of the similarity x = diag(d) x~).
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
                   B2=P.B2 / d[:, None], C1=P.C1 * d[None, :], C2=P.C2 * d[None, :]), d


def solve(problem, what: str, solvers=SOLVERS) -> None:
    """Solve a cvxpy problem with CLARABEL, then SCS; raise DesignError if infeasible.

    Parameters
    ----------
    problem : cvxpy.Problem
        The SDP.
    what : str
        What it is, for messages.
    solvers : sequence of str
        Solvers to try in turn.
    """
    import cvxpy as cp

    last = None
    for solver in solvers:
        try:
            with warnings.catch_warnings():
                # an inaccurate solution is judged by the recomputed closed loop
                warnings.simplefilter("ignore", UserWarning)
                problem.solve(solver=solver, **SOLVER_OPTIONS.get(solver, {}))
        except (cp.error.SolverError, ValueError, ArithmeticError) as exc:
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


def hinf_lmi(P, X, Y, Ah, Bh, Ch, Dh, gamma, w=None, z=None, form="symmetric"):
    """The bounded-real LMI in the change of variables (must be made < 0).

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
    w, z : list of int, optional
        The channel (rows of w and z); all when omitted.
    form : str
        ``symmetric`` or ``mixed`` (see above).

    Returns
    -------
    cvxpy expression
        The symmetric LMI matrix.
    """
    import cvxpy as cp

    w = list(range(len(P.w))) if w is None else list(w)
    z = list(range(len(P.z))) if z is None else list(z)
    A, B2, C2 = P.A, P.B2, P.C2
    B1, D21 = P.B1[:, w], P.D21[:, w]
    C1, D12, D11 = P.C1[z], P.D12[z], P.D11[np.ix_(z, w)]
    nw, nz = len(w), len(z)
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
    """The controller (A_K, B_K, C_K, D_K) from the change of variables.

    U V' = I - XY is split by an SVD into equally scaled factors.

    Parameters
    ----------
    P : GeneralizedPlant
        The (balanced) plant the variables belong to.
    X, Y, Ah, Bh, Ch, Dh : ndarray
        The solved variables (see the module docstring).

    Returns
    -------
    tuple of ndarray
        A_K, B_K, C_K, D_K.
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
    return Ak, Bk, Ck, Dk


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
    tuple
        (the transformed plant, x = T x~, and σ: the diagonal R and S become); P itself
        and σ = 1 if R or S is not positive definite.
    """
    R, S = 0.5 * (R + R.T), 0.5 * (S + S.T)
    n = R.shape[0]
    try:
        L = np.linalg.cholesky(R)
    except np.linalg.LinAlgError:
        return P, np.ones(n)
    w, U = np.linalg.eigh(L.T @ S @ L)
    if np.any(w <= 0):
        return P, np.ones(n)
    T = L @ U @ np.diag(w ** -0.25)
    Ti = np.linalg.inv(T)
    return replace(P, A=Ti @ P.A @ T, B1=Ti @ P.B1, B2=Ti @ P.B2, C1=P.C1 @ T,
                   C2=P.C2 @ T), np.sqrt(w)


def conditioned_controller(P, gamma, *, scale: float, bound_factor: float = 10.0,
                           eps: float = 1e-6):
    """H∞ controller at a bound from the change-of-variables LMI, well conditioned.

    Maximises α with [[X, αI], [αI, Y]] ≥ 0 (α ≥ 1; larger α keeps I - XY away from
    singularity) subject to the bounded-real LMI at γ and X, Y ≤ β I,
    β = bound_factor × scale.

    Parameters
    ----------
    P : GeneralizedPlant
        The (Lyapunov-balanced) plant.
    gamma : float
        The bound.
    scale : float
        The largest σ of ``lyapunov_balance`` (the solutions' scale).
    bound_factor : float
        β relative to the scale.
    eps : float
        Margin of the strict inequality.

    Returns
    -------
    tuple of ndarray
        A_K, B_K, C_K, D_K.
    """
    import cvxpy as cp

    n, nu, ny = P.order, len(P.u), len(P.y)
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    Ah, Bh = cp.Variable((n, n)), cp.Variable((n, ny))
    Ch, Dh = cp.Variable((nu, n)), cp.Variable((nu, ny))
    alpha = cp.Variable()
    L = hinf_lmi(P, X, Y, Ah, Bh, Ch, Dh, gamma)
    coupling = cp.bmat([[X, alpha * np.eye(n)], [alpha * np.eye(n), Y]])
    # after lyapunov_balance the solutions are ~ diag(σ), σ from 1 upwards
    beta = bound_factor * max(1.0, scale)
    cons = [L << -eps * np.eye(L.shape[0]), 0.5 * (coupling + coupling.T) >> 0,
            alpha >= 1, X << beta * np.eye(n), Y << beta * np.eye(n)]
    solve(cp.Problem(cp.Maximize(alpha), cons), "H∞ change-of-variables LMIs")
    return controller_from_variables(P, X.value, Y.value, Ah.value, Bh.value, Ch.value,
                                     Dh.value)
