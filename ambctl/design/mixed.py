"""Mixed H2/H∞ output feedback: minimise ‖T_z2w2‖₂ subject to ‖T_z∞w∞‖∞ < γ.

One common Lyapunov matrix for both objectives (Scherer, Gahinet & Chilali 1997, as
MATLAB's ``hinfmix``/``h2hinfsyn``), in the change of variables of ``lmi_tools.py``:

    H∞:  the bounded-real LMI of the (w∞, z∞) channel at the bound γ, normalised with
         -I on w and -γ²I on z (then it implies the H2 Lyapunov inequality below, and
         the mixed problem is feasible whenever the H∞ bound is),
    H2:  [[sym(AY + B2Ĉ), A + B2D̂C2 + Â', B1 + B2D̂D21],
          [*, sym(XA + B̂C2), XB1 + B̂D21], [*, *, -I]] < 0,
         [[W, C1Y + D12Ĉ, C1 + D12D̂C2], [*, Y, I], [*, I, X]] > 0,
         D11 + D12 D̂ D21 = 0 on the H2 channel,   trace(W) minimised,

so the H2 bound is sqrt(trace W). γ is a number or a factor times the optimal H∞ γ.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ..errors import DesignError
from .generalized import GeneralizedPlant, check_assumptions
from .hinf import GAMMA_TOLERANCE, HinfDesign, OutputController, evaluate, optimal_gamma
from .lmi_tools import controller_from_variables, hinf_lmi, solve, unscale_controller


def h2hinf(P: GeneralizedPlant, *, gamma: float | None = None, gamma_factor: float = 1.2,
           h2_w=None, h2_z=None, hinf_w=None, hinf_z=None) -> HinfDesign:
    """Mixed H2/H∞ controller of the plant's order.

    Parameters
    ----------
    P : GeneralizedPlant
        The plant (D22 = 0).
    gamma : float, optional
        The H∞ bound; ``gamma_factor`` times the optimal H∞ γ when omitted.
    gamma_factor : float
        Factor on the optimal γ (> 1).
    h2_w, h2_z : sequence of int, optional
        The H2 channel's w and z indices; all when omitted.
    hinf_w, hinf_z : sequence of int, optional
        The H∞ channel's w and z indices; all when omitted.

    Returns
    -------
    HinfDesign
        With ``h2_bound`` the LMI's H2 bound and ``h2_norm`` the recomputed one.
    """
    violated = check_assumptions(P, "lmi")
    if violated:
        raise DesignError("H2/H∞: the plant violates " + "; ".join(violated))
    if np.any(P.D22 != 0):
        raise DesignError("H2/H∞: D22 must be zero (u must not reach y directly)")
    w2 = list(range(len(P.w))) if h2_w is None else list(h2_w)
    z2 = list(range(len(P.z))) if h2_z is None else list(h2_z)
    timings: dict[str, float] = {}
    notes = []
    t0 = time.perf_counter()
    # scaled and balanced as for H∞ (see hinf.optimal_gamma); the H2 norm of the
    # frequency-scaled plant is that of P divided by √α
    Pb, alpha, sigma, gam_opt = optimal_gamma(P)
    if gamma is None:
        gamma = gamma_factor * gam_opt
        notes.append(f"H∞ bound = {gamma_factor:g} × the optimal γ {gam_opt:.6g}")
    elif hinf_w is None and hinf_z is None and gamma < gam_opt * (1 - GAMMA_TOLERANCE):
        raise DesignError(f"the H∞ bound {gamma:.6g} is below the optimal γ {gam_opt:.6g} "
                          f"(the mixed H2/H∞ LMIs are infeasible): raise the bound")
    timings["solve_gamma"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    trace_opt, Xo, Yo = _mixed_sdp(Pb, gamma, w2, z2, hinf_w, hinf_z)
    timings["solve_mixed"] = time.perf_counter() - t0
    # as for H∞: at the optimum I - XY is nearly singular, so relax the H2 bound and
    # re-solve for the largest common margin with X and Y bounded, then rebuild and verify
    t0 = time.perf_counter()
    scale = 10.0 * max(1.0, float(np.max(sigma)))
    last = None
    for step in (0.02, 0.05, 0.1, 0.25, 0.5):
        try:
            _, X, Y, Ah, Bh, Ch, Dh = _mixed_sdp(Pb, gamma, w2, z2, hinf_w, hinf_z,
                                                 trace_bound=trace_opt * (1 + step) ** 2,
                                                 bound=scale, full=True)
        except DesignError as exc:
            last = str(exc)
            continue
        Ak, Bk, Ck, Dk = unscale_controller(
            *controller_from_variables(Pb, X, Y, Ah, Bh, Ch, Dh), alpha)
        Dk = np.where(np.abs(Dk) < 1e-12 * max(1.0, np.abs(Dk).max()), 0.0, Dk)
        K = OutputController(Ak, Bk, Ck, Dk, inputs=P.y, outputs=P.u)
        design = evaluate("h2hinf", "lmi", P, K, gamma_bound=gamma,
                          gamma_optimal=gam_opt,
                          h2_channel=(w2, z2),
                          h2_bound=float(np.sqrt(trace_opt * alpha) * (1 + step)),
                          notes=notes + [f"H2 bound relaxed by {step:.0%} from the LMI "
                                         f"optimum {np.sqrt(trace_opt * alpha):.6g} "
                                         f"for a well-conditioned controller"],
                          timings=timings)
        if design.passed:
            timings["conditioned_solve_and_reconstruct"] = time.perf_counter() - t0
            return replace(design, timings=dict(timings))
        last = "; ".join(c.detail for c in design.checks if not c.passed)
    raise DesignError(f"H2/H∞: no controller could be rebuilt that meets both bounds "
                      f"({last})")


def _mixed_sdp(Pb, gamma, w2, z2, hinf_w, hinf_z, *, trace_bound=None, bound=None,
               full=False):
    """The mixed LMIs: minimise trace(W), or (with trace_bound) maximise the margin."""
    import cvxpy as cp

    n, nu, ny = Pb.order, len(Pb.u), len(Pb.y)
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    Ah, Bh = cp.Variable((n, n)), cp.Variable((n, ny))
    Ch, Dh = cp.Variable((nu, n)), cp.Variable((nu, ny))
    W = cp.Variable((len(z2), len(z2)), symmetric=True)
    eps = 1e-7
    alpha = cp.Variable() if trace_bound is not None else None
    Linf = hinf_lmi(Pb, X, Y, Ah, Bh, Ch, Dh, gamma, w=hinf_w, z=hinf_z, form="mixed")
    A, B2, C2 = Pb.A, Pb.B2, Pb.C2
    B1, D21 = Pb.B1[:, w2], Pb.D21[:, w2]
    C1, D12, D11 = Pb.C1[z2], Pb.D12[z2], Pb.D11[np.ix_(z2, w2)]
    AY = A @ Y + B2 @ Ch
    XA = X @ A + Bh @ C2
    A0 = A + B2 @ Dh @ C2
    Bc = B1 + B2 @ Dh @ D21
    XBc = X @ B1 + Bh @ D21
    L2 = cp.bmat([[AY + AY.T, A0 + Ah.T, Bc], [Ah + A0.T, XA + XA.T, XBc],
                  [Bc.T, XBc.T, -np.eye(len(w2))]])
    Cc = cp.hstack([C1 @ Y + D12 @ Ch, C1 + D12 @ Dh @ C2])
    coupling = cp.bmat([[Y, np.eye(n)], [np.eye(n), X]])
    G2 = cp.bmat([[W, Cc], [Cc.T, coupling]])
    cons = [Linf << -eps * np.eye(Linf.shape[0]),
            0.5 * (L2 + L2.T) << -eps * np.eye(L2.shape[0]),
            0.5 * (G2 + G2.T) >> eps * np.eye(G2.shape[0]),
            D11 + D12 @ Dh @ D21 == 0]
    if trace_bound is not None:
        # push I - XY away from singularity: [[X, αI], [αI, Y]] >= 0, α maximised
        far = cp.bmat([[X, alpha * np.eye(n)], [alpha * np.eye(n), Y]])
        cons += [cp.trace(W) <= trace_bound, X << bound * np.eye(n), Y << bound * np.eye(n),
                 0.5 * (far + far.T) >> 0, alpha >= 1]
        # CLARABEL only: SCS takes tens of seconds here, and the next back-off step is
        # cheaper than a slow solve
        solve(cp.Problem(cp.Maximize(alpha), cons), "mixed H2/H∞ LMIs (conditioning)",
              solvers=("CLARABEL",))
    else:
        solve(cp.Problem(cp.Minimize(cp.trace(W)), cons), "mixed H2/H∞ LMIs")
    if full:
        return (float(np.trace(W.value)), X.value, Y.value, Ah.value, Bh.value, Ch.value,
                Dh.value)
    return float(np.trace(W.value)), X.value, Y.value
