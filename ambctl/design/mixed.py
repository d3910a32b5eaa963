"""Mixed H2/H∞ output feedback: minimise ‖T_z2w2‖₂ subject to ‖T_zw‖∞ < γ.

One common Lyapunov matrix for both objectives (Scherer, Gahinet & Chilali 1997, as
MATLAB's ``hinfmix``/``h2hinfsyn``), in the change of variables of ``lmi_tools.py``:

    H∞:  the bounded-real LMI of T_zw at the bound γ, normalised with -I on w and
         -γ²I on z (then it implies the H2 Lyapunov inequality below, and the mixed
         problem is feasible whenever the H∞ bound is),
    H2:  [[sym(AY + B2Ĉ), A + B2D̂C2 + Â', B1 + B2D̂D21],
          [*, sym(XA + B̂C2), XB1 + B̂D21], [*, *, -I]] < 0   (implied, left out),
         [[W, C1Y + D12Ĉ, C1 + D12D̂C2], [*, Y, I], [*, I, X]] > 0,
         D11 + D12 D̂ D21 = 0 on the H2 channel,   trace(W) minimised,

so the H2 bound is sqrt(trace W). γ is a number or a factor times the optimal H∞ γ,
found by the projection SDP (or, ``gamma_search="hamiltonian"``, by the Riccati
bisection of ``hinf``; not the default here, see ``h2hinf``).
Â enters only the H∞ inequality, so it is eliminated from the SDPs and recovered in
closed form; on the order-20 rotor plant the design takes 6 s instead of 22 s.
A plant with D22 ≠ 0 is designed with D22 = 0 and the loop shift undone, as in
``hinf``.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ..errors import DesignError
from ..types import Evaluation
from .generalized import (
    GeneralizedPlant,
    check_assumptions,
    has_feedthrough,
    undo_loop_shift,
    without_feedthrough,
)
from .gamma_search import regular
from .hinf import (
    BOUND_NOTE,
    GAMMA_TOLERANCE,
    LOOP_SHIFT_NOTE,
    evaluate,
    hamiltonian_gamma,
    optimal_gamma,
    with_timings,
)
from .lmi_tools import (
    CONDITIONING_OPTIONS,
    controller_from_variables,
    free_block,
    lyapunov_balance,
    solve,
    split_hinf_lmis,
    unscale_controller,
)


#: the Hamiltonian search balances the plant on the Riccati solutions at this back-off
#: from the optimal γ
BALANCE_MARGIN = 0.02


def h2hinf(P: GeneralizedPlant, *, gamma: float | None = None, gamma_factor: float = 1.2,
           h2_w=None, h2_z=None, gamma_search: str = "lmi",
           progress=None) -> Evaluation:
    """Mixed H2/H∞ controller of the plant's order; a numerical failure (a solver
    error, R and S or X and Y not positive definite, no controller rebuilt) says what to
    change for this plant (``diagnose.advice``).

    Parameters
    ----------
    P : GeneralizedPlant
        The plant (see ``mixed_design``).
    gamma : float, optional
        The H∞ bound.
    gamma_factor : float
        Factor on the optimal γ (> 1).
    h2_w, h2_z : sequence of int, optional
        The H2 channel's w and z indices; all when omitted.
    gamma_search : str
        ``lmi`` or ``hamiltonian`` (see ``mixed_design``).
    progress : callable, optional
        Called with a short line at each step.

    Returns
    -------
    Evaluation
    """
    from .diagnose import Attempts, advice, failure_message

    try:
        return mixed_design(P, gamma=gamma, gamma_factor=gamma_factor, h2_w=h2_w,
                            h2_z=h2_z, gamma_search=gamma_search, progress=progress)
    except DesignError as exc:
        text = str(exc)
        if "What to change" in text or "no controller can cancel" in text or \
                "violates" in text or "below the optimal γ" in text:
            raise           # already actionable, or about the inputs
        tried = Attempts()
        tried.add(f"γ search ({gamma_search}) and the mixed SDPs", text)
        hints = advice(P, method="h2hinf") + [
            "or design the pure H∞ controller (controller.type: hinf)"]
        raise DesignError(failure_message("H2/H∞: no controller", tried, hints)) from None


def mixed_design(P: GeneralizedPlant, *, gamma: float | None = None,
                 gamma_factor: float = 1.2, h2_w=None, h2_z=None, gamma_search: str = "lmi",
                 progress=None) -> Evaluation:
    """Mixed H2/H∞ controller of the plant's order (``h2hinf`` without the advice).

    Parameters
    ----------
    P : GeneralizedPlant
        The plant. With D22 ≠ 0 the design is for the plant with D22 = 0 and the
        controller returned is K = K0 (I + D22 K0)⁻¹, checked on P (as in ``hinf``).
    gamma : float, optional
        The H∞ bound; ``gamma_factor`` times the optimal H∞ γ when omitted.
    gamma_factor : float
        Factor on the optimal γ (> 1).
    h2_w, h2_z : sequence of int, optional
        The H2 channel's w and z indices; all when omitted.
    gamma_search : str
        How the optimal H∞ γ is found: ``lmi`` (the projection SDP, the default: the
        mixed SDP is then solved on the plant balanced on the SDP's R and S) or
        ``hamiltonian`` (the Riccati bisection as in ``hinf.hinf``, the plant balanced on
        the Riccati solutions at ``BALANCE_MARGIN`` above the optimum). Measured with
        ``hamiltonian``: γ_opt 4e-4 (spindle) and 1e-3 (order-20 rotor plant) lower, as
        exact, but the mixed SDP's H2 bound 6 % and 12 % higher (70.4 -> 74.8, 85.9 ->
        96.0 at 1.2 γ_opt) and no faster: CLARABEL's mixed optimum depends on the
        balancing, so the SDP stays the default here.
    progress : callable, optional
        Called with a short line at each step.

    Returns
    -------
    Evaluation
        The controller (its ``design`` a ``hinf.HinfDesign``), its loop and its checks.
        With ``h2_bound`` the LMI's H2 bound and ``h2_norm`` the recomputed one.
    """
    violated = check_assumptions(P, "lmi")
    if violated:
        raise DesignError("H2/H∞: the plant violates " + "; ".join(violated))
    w2 = list(range(len(P.w))) if h2_w is None else list(h2_w)
    z2 = list(range(len(P.z))) if h2_z is None else list(h2_z)
    D11, D12, D21 = P.D11[np.ix_(z2, w2)], P.D12[z2], P.D21[:, w2]
    # D11 + D12 Dk D21 = 0 (a finite H2 norm) is solvable iff D11 lies in the range of
    # D12 and in the row space of D21
    left = D11 - D12 @ np.linalg.pinv(D12) @ D11
    right = D11 - D11 @ np.linalg.pinv(D21) @ D21
    scale = max(1.0, float(np.abs(D11).max(initial=0.0)))
    if max(np.abs(left).max(initial=0.0), np.abs(right).max(initial=0.0)) > 1e-9 * scale:
        raise DesignError(f"H2/H∞: on the H2 channel (w {w2}, z {z2}) no controller can "
                          f"cancel the direct feedthrough D11 (D11 + D12·Dk·D21 = 0 has no "
                          f"solution), so its H2 norm is infinite for every controller; "
                          f"choose controller.h2.w and h2.z where D11 is zero, or "
                          f"reachable through D12 and D21")
    if has_feedthrough(P):
        # the loop shift, as in hinf: K0 for the plant with D22 = 0, whose closed loop is
        # that of P with K = K0 (I + D22 K0)⁻¹; the norms are recomputed on P
        d0 = mixed_design(without_feedthrough(P), gamma=gamma, gamma_factor=gamma_factor,
                          h2_w=w2, h2_z=z2, gamma_search=gamma_search, progress=progress)
        K = undo_loop_shift(d0.controller, P.D22, what="H2/H∞")
        r0 = d0.design
        return evaluate("h2hinf", "lmi", P, K, gamma_bound=r0.gamma_bound,
                        gamma_optimal=r0.gamma_optimal, h2_channel=(w2, z2),
                        h2_bound=r0.h2_bound,
                        notes=[n for n in r0.notes if not n.startswith(BOUND_NOTE)]
                        + [LOOP_SHIFT_NOTE], timings=r0.timings,
                        gamma_search=r0.gamma_search)
    timings: dict[str, float] = {}
    notes = []
    t0 = time.perf_counter()
    # scaled and balanced as for H∞ (see hinf.optimal_gamma); the H2 norm of the
    # frequency-scaled plant is that of P divided by √α
    say = progress if progress is not None else (lambda msg: None)
    opt, search = None, {"requested": gamma_search}
    if gamma_search == "hamiltonian":
        singular = regular(P)
        if singular:
            notes.append("γ search: lmi (projection SDP) instead of hamiltonian: the plant "
                         "is not regular (" + "; ".join(singular) + ")")
        else:
            try:
                # balanced on the Riccati solutions near the optimum (BALANCE_MARGIN)
                opt = hamiltonian_gamma(P, BALANCE_MARGIN, progress=say)
                search.update(opt.search)
            except DesignError as exc:
                notes.append(f"γ search: lmi (projection SDP) instead of hamiltonian: {exc}")
                opt = None
    elif gamma_search != "lmi":
        raise ValueError(f"unknown γ search {gamma_search!r}; valid: hamiltonian, lmi")
    if opt is None:
        say("γ SDP (projection LMIs, CLARABEL)")
        opt = optimal_gamma(P)
        search.update(method="lmi", steps=opt.solves, seconds=time.perf_counter() - t0)
    Pb, alpha, gam_opt = opt.plant, opt.alpha, opt.gamma
    if gamma is None:
        gamma = gamma_factor * gam_opt
        notes.append(f"H∞ bound = {gamma_factor:g} × the optimal γ {gam_opt:.6g}")
    elif gamma < gam_opt * (1 - GAMMA_TOLERANCE):
        raise DesignError(f"the H∞ bound {gamma:.6g} is below the optimal γ {gam_opt:.6g} "
                          f"(the mixed H2/H∞ LMIs are infeasible): raise the bound")
    timings["solve_gamma"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    # z scaled by 1/γ: the bound becomes 1 and the mixed normalisation's -γ²I block -I;
    # and the states by √γ (x = √γ x~), which keeps the solutions balanced: the symmetric
    # LMIs' R = S = diag(σ) become γ diag(σ) and diag(σ)/γ in the z-scaled mixed ones,
    # and equal again after it. Unscaled, plants with γ in the hundreds failed. K (y to
    # u) is unchanged by both; sqrt(trace W) × h2_unit is the H2 bound of P itself
    r = np.sqrt(gamma)
    Pb = replace(Pb, B1=Pb.B1 / r, B2=Pb.B2 / r, C1=Pb.C1 / r, C2=Pb.C2 * r,
                 D11=Pb.D11 / gamma, D12=Pb.D12 / gamma)
    h2_unit = gamma * np.sqrt(alpha)
    say(f"mixed H2/H∞ SDP at γ = {gamma:.6g}")
    try:
        trace_opt, Xo, Yo = _mixed_sdp(Pb, 1.0, w2, z2)
    except DesignError as exc:
        if "infeasible" in str(exc):
            raise
        raise DesignError(f"H2/H∞: {exc}; the pure H∞ design (type: hinf) may still "
                          f"work, or a larger bound (gamma_factor)") from None
    timings["solve_mixed"] = time.perf_counter() - t0
    # as for H∞: at the optimum I - XY is nearly singular, so relax the H2 bound, balance
    # on the optimum's X and Y, re-solve with one of them kept there for the largest
    # margin, then rebuild and verify
    t0 = time.perf_counter()
    bal = lyapunov_balance(Pb, Yo, Xo)
    if not bal.done:
        raise DesignError("H2/H∞: the solver's X and Y are not positive definite (an "
                          "inaccurate solve); no controller can be built from them")
    Pc, sigma_c = bal.plant, bal.sigma
    last = None
    for step in (0.02, 0.05, 0.1, 0.25, 0.5):
        # either side kept fixed: which gives the lower H2 norm differs from plant to
        # plant (spindle: X by 4 %; the order-20 rotor plant: only Y solves)
        passed = []
        for fixed in ("Y", "X"):
            try:
                _, X, Y, Ah, Bh, Ch, Dh = _mixed_sdp(
                    Pc, 1.0, w2, z2, trace_bound=trace_opt * (1 + step) ** 2,
                    sigma=sigma_c, fixed=fixed)
            except DesignError as exc:
                last = str(exc)
                continue
            K = unscale_controller(controller_from_variables(Pc, X, Y, Ah, Bh, Ch, Dh),
                                   alpha)
            K = replace(K, D=np.where(np.abs(K.D) < 1e-12 * max(1.0, np.abs(K.D).max()),
                                      0.0, K.D))
            relaxed = (f"H2 bound relaxed by {step:.0%} from the LMI optimum "
                       f"{np.sqrt(trace_opt) * h2_unit:.6g} for a well-conditioned "
                       f"controller")
            design = evaluate("h2hinf", "lmi", P, K, gamma_bound=gamma,
                              gamma_optimal=gam_opt, h2_channel=(w2, z2),
                              h2_bound=float(np.sqrt(trace_opt) * h2_unit * (1 + step)),
                              notes=[*notes, relaxed],
                              timings=timings, gamma_search=search)
            if design.passed:
                passed.append(design)
            else:
                last = "; ".join(c.detail for c in design.checks if not c.passed)
        if passed:
            timings["conditioned_solve_and_reconstruct"] = time.perf_counter() - t0
            best = min(passed, key=lambda d: d.design.h2_norm)
            return with_timings(best, timings)
    raise DesignError(f"H2/H∞: no controller could be rebuilt that meets both bounds "
                      f"({last})")


def _mixed_sdp(Pb, gamma, w2, z2, *, trace_bound=None, sigma=None, fixed="Y"):
    """The mixed LMIs: minimise trace(W); or, with ``trace_bound`` and ``sigma`` (the
    plant balanced on the mixed optimum's X and Y, both diag(σ)), keep one of them
    (``fixed``) at diag(σ) and maximise a in V ≥ a diag(σ)⁻¹ for the other, V, which
    keeps I - XY away from singularity.

    The H∞ inequality is on the whole of T_zw, in the mixed normalisation (-I on w,
    -γ²I on z); the H2 Lyapunov inequality [[top, Bc], [Bc', -I]] < 0 of the channel
    (w2, z2) is a principal submatrix of it, so it is implied and left out. Â then enters
    only the H∞ inequality's free block, and is eliminated from the SDP
    (``lmi_tools.split_hinf_lmis``) and recovered after (``lmi_tools.free_block``).
    """
    import cvxpy as cp

    n, nu, ny = Pb.order, len(Pb.u), len(Pb.y)
    conditioning = trace_bound is not None
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    if conditioning:
        V = X if fixed == "Y" else Y
        X, Y = (X, np.diag(sigma)) if fixed == "Y" else (np.diag(sigma), Y)
    Bh, Ch, Dh = cp.Variable((n, ny)), cp.Variable((nu, n)), cp.Variable((nu, ny))
    W = cp.Variable((len(z2), len(z2)), symmetric=True)
    eps = 1e-7
    C2 = Pb.C2
    C1, D12, D11 = Pb.C1[z2], Pb.D12[z2], Pb.D11[np.ix_(z2, w2)]
    D21 = Pb.D21[:, w2]
    Cc = cp.hstack([C1 @ Y + D12 @ Ch, C1 + D12 @ Dh @ C2])
    coupling = cp.bmat([[Y, np.eye(n)], [np.eye(n), X]])
    G2 = cp.bmat([[W, Cc], [Cc.T, coupling]])
    cons = [0.5 * (G2 + G2.T) >> eps * np.eye(G2.shape[0]), D11 + D12 @ Dh @ D21 == 0]
    for L in split_hinf_lmis(Pb, X, Y, Bh, Ch, Dh, gamma, form="mixed"):
        cons.append(L << -eps * np.eye(L.shape[0]))
    if conditioning:
        a = cp.Variable()
        beta = 10.0 * max(1.0, float(np.max(sigma)))
        cons += [cp.trace(W) <= trace_bound, V - a * np.diag(1.0 / np.asarray(sigma)) >> 0,
                 a >= 1, cp.trace(V) <= beta * n]
        # CLARABEL only: SCS takes tens of seconds here, and the next back-off step is
        # cheaper than a slow solve
        solve(cp.Problem(cp.Maximize(a), cons), "mixed H2/H∞ LMIs (conditioning)",
              solvers=("CLARABEL",), options=CONDITIONING_OPTIONS)
        Xv = X.value if fixed == "Y" else X
        Yv = Y if fixed == "Y" else Y.value
        Ah = free_block(Pb, Xv, Yv, Bh.value, Ch.value, Dh.value, gamma, form="mixed")
        return float(np.trace(W.value)), Xv, Yv, Ah, Bh.value, Ch.value, Dh.value
    # CLARABEL's default tolerances: at the γ step's looser ones the H2 bound stopped
    # 4 % above the optimum on the order-20 rotor plant (measured). CLARABEL only: where
    # it stopped on a numerical error (random plants with γ in the thousands), SCS
    # returned a negative trace(W) after 20 000 iterations
    solve(cp.Problem(cp.Minimize(cp.trace(W)), cons), "mixed H2/H∞ LMIs",
          solvers=("CLARABEL",))
    return float(np.trace(W.value)), X.value, Y.value
