"""H∞ output feedback: LMI synthesis (Gahinet-Apkarian projection) and a Riccati baseline.

LMI (Sivrioglu et al. eqs. 18-20; Gahinet & Apkarian 1994, theorem 4.3): a controller
of the plant's order with ‖T_zw‖∞ < γ exists iff there are symmetric R, S with

    [N_R 0; 0 I]' [[AR + RA', RC1', B1], [C1R, -γI, D11], [B1', D11', -γI]] [N_R 0; 0 I] < 0,
    [N_S 0; 0 I]' [[A'S + SA, SB1, C1'], [B1'S, -γI, D11'], [C1, D11, -γI]] [N_S 0; 0 I] < 0,
    [[R, I], [I, S]] ≥ 0,

N_R a basis of the null space of [B2', D12'], N_S of [C2, D21]. Only R, S and γ are
variables, which keeps the SDP small. Before γ is minimised (cvxpy, CLARABEL; SCS as
fallback) the plant is scaled for the solver (``optimal_gamma``): diagonal balancing,
frequency scaling to a fastest pole at 1 rad/s, and a contragredient state similarity
that makes the H2 Riccati solutions (stand-ins for R and S) equal and diagonal, as in
balanced realisation. Norms are unchanged by all three. Without them, a weight with a
slow pole (an almost-integrating W1) left the solution's eigenvalues spread over 1e9
and the solver's γ 6 % off the Riccati optimum; with them, within 0.1 % on the plants
tried, from one SDP.

γ is then backed off by ``gamma_margin`` and the change-of-variables LMI of Scherer,
Gahinet & Chilali (1997) solved at that bound for a well-conditioned solution: the
plant is balanced on the γ-optimal R, S (both become diag(σ)), one of X, Y is kept at
diag(σ) and the other solved for with the controller variables, maximising a in
X ≥ a Y⁻¹; Â is eliminated from the SDP and recovered in closed form. This pushes
I - XY away from singularity, where the reconstructed controller's poles would run off
to 1e7-1e9 rad/s. The controller follows from the variables exactly (``lmi_tools.py``)
and is verified on the closed loop; if it misses the bound, γ is backed off further.

A plant whose u reaches y directly (D22 ≠ 0) is designed by the loop shift: K0 for the
plant with D22 = 0, then K = K0 (I + D22 K0)⁻¹ (``generalized.undo_loop_shift``, an
error when I + D22·Dk is near singular), whose closed loop with P is that of K0 with the
shifted plant; K is the controller returned, and its norms are recomputed on P.

The γ search (``gamma_search``): on a regular plant (D12, D21 of full rank, no
imaginary-axis zeros: the assumptions of ``method: riccati``) the optimal γ is found by
bisection on the Riccati conditions (``gamma_search.py``: X∞ ≥ 0, Y∞ ≥ 0 stabilising,
ρ(X∞Y∞) < γ², Parrott's bound on D11) on the balanced, frequency-scaled plant, and the
plant is balanced for the conditioned synthesis on R = γ X∞⁻¹, S = γ Y∞⁻¹ at the
backed-off γ; this replaces the γ-minimising SDP, which was 78 % of the order-20 design
and 95 % at order 40. On singular plants, with ``gamma_search: lmi``, or when the
Riccati route cannot give a controller, the projection SDP is used (with a note).

Riccati baseline: python-control's ``hinfsyn`` (SLICOT SB10AD), run in-process for
plants of at most ``BASELINE_ORDER`` states (``baseline: auto``, the default), skipped
above that with a note unless asked for (``baseline: always``: in a child process with
a time limit, since on large or singular plants SLICOT can take minutes or never
return); ``never`` skips it.

Every design's H∞ norm is recomputed from the closed loop (python-control ``norm``,
SLICOT AB13DD) and compared with the bound; its H2 norm and poles are reported too. A
controller that achieves less than the reported optimal γ shows that the search
stopped above the optimum: the value is then flagged as a bound
(``gamma_optimal_is_bound``) with a note.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import DesignError
from ..linalg import is_stable
from ..loop import close_generalized, lft
from ..types import Check, Controller, Evaluation, _freeze
from .generalized import (
    GeneralizedPlant,
    check_assumptions,
    has_feedthrough,
    undo_loop_shift,
    without_feedthrough,
)
from .diagnose import LIGHT_DAMPING, Attempts, advice, failure_message, light_modes
from .gamma_search import bisect, projection_solutions, regular
from .lmi_tools import (
    GAMMA_TOLERANCES,
    balance,
    conditioned_controller,
    frequency_scale,
    lyapunov_balance,
    riccati_balance,
    solve,
    unscale_controller,
)

#: relative slack allowed between the recomputed H∞ norm and the bound
GAMMA_TOLERANCE = 1e-3
#: how far (relative) the achieved γ may be below the reported optimum before that is
#: reported as a bound: the γ SDP's relative gap tolerance (``GAMMA_TOLERANCES``)
OPTIMUM_TOLERANCE = 1e-5
#: how the note on an optimum that was not one starts
BOUND_NOTE = "the achieved γ is below the reported optimal γ"
RICCATI_TIMEOUT_S = 60.0
#: the γ searches (``controller.hinf.gamma_search``)
GAMMA_SEARCHES = ("hamiltonian", "lmi")
#: the Riccati baseline policies (``controller.hinf.baseline``)
BASELINES = ("auto", "always", "never")
#: the largest plant order for which ``baseline: auto`` runs the Riccati baseline, and
#: below which any Riccati design runs in-process. hinfsyn with BLAS on one thread
#: (median of 3, the benchmark's rotor plants, 2 cores shared with other jobs): order 8
#: 0.10 s, 10 0.19 s, 12 0.29 s, 14 0.41 s, 16 0.60 s, 18 1.2 s, 20 1.6 s; at order 40 no
#: answer within 60 s. Up to 12 it costs about what the design does
BASELINE_ORDER = 12


@dataclass(frozen=True)
class HinfDesign:
    """The design record of an output-feedback controller (``Controller.design``): what
    was asked and what was achieved.

    Parameters
    ----------
    method : str
        ``lmi`` or ``riccati``.
    plant : GeneralizedPlant
        The plant designed for.
    gamma_bound : float
        The H∞ bound the final synthesis step imposed.
    gamma_optimal : float
        The smallest γ found (LMI optimum, or Riccati γ), before any back-off.
    gamma_achieved : float
        ‖T_zw‖∞ recomputed from the closed loop.
    h2_norm : float or None
        ‖T_z2w2‖₂ of the H2 channel, recomputed (inf for a channel with feedthrough).
    h2_bound : float or None
        The H2 bound of a mixed design.
    gamma_riccati : float or None
        γ of the Riccati baseline, when it ran.
    notes : tuple of str
        What was skipped and why.
    timings : dict of str to float
        Wall time of each step [s].
    gamma_optimal_is_bound : bool
        True when ``gamma_achieved`` is below ``gamma_optimal`` (by more than
        ``OPTIMUM_TOLERANCE``): the search stopped above the optimum, so
        ``gamma_optimal`` is only an upper bound on the optimal γ (a note says so).
    gamma_search : dict or None
        How the optimal γ was found: ``method`` (``hamiltonian`` or ``lmi``),
        ``requested``, ``steps`` (Riccati tests of the bisection; SDP solves of the
        projection search), ``seconds``, and for the bisection ``tolerance`` and
        ``lower`` (the largest γ that failed); None for ``method: riccati``.
    baseline : str
        The Riccati baseline: ``ran`` (``in-process`` or ``child process``), ``skipped``
        or ``failed``, with the reason in ``notes``; empty when not asked for.
    """

    method: str
    plant: GeneralizedPlant
    gamma_bound: float
    gamma_optimal: float
    gamma_achieved: float
    h2_norm: float | None
    h2_bound: float | None
    gamma_riccati: float | None
    notes: tuple[str, ...] = ()
    timings: dict = field(default_factory=dict)
    gamma_optimal_is_bound: bool = False
    gamma_search: dict | None = None
    baseline: str = ""

    def __post_init__(self):
        _freeze(self)


def with_timings(ev: Evaluation, timings: dict) -> Evaluation:
    """The evaluation with its design record's step timings replaced.

    Parameters
    ----------
    ev : Evaluation
        An output-feedback design.
    timings : dict of str to float
        Wall time of each step [s].

    Returns
    -------
    Evaluation
    """
    from dataclasses import replace

    ctrl = replace(ev.controller, design=replace(ev.design, timings=dict(timings)))
    return replace(ev, controller=ctrl)


def output_controller(A, B, C, D, P: GeneralizedPlant, *, kind: str = "hinf") -> Controller:
    """An output-feedback ``Controller`` u = K(s) y on the channels of P.

    Parameters
    ----------
    A, B, C, D : ndarray
        The realisation (lower-LFT convention; y = e = r - sensors for mixed
        sensitivity).
    P : GeneralizedPlant
        Gives the input names and units (y) and the output names and units (u).
    kind : str
        The controller type.

    Returns
    -------
    Controller
    """
    return Controller(kind=kind, A=A, B=B, C=C, D=D, inputs=tuple(P.y), outputs=tuple(P.u),
                      input_units=P.y_units, output_units=P.u_units)


def _nullspace(M: np.ndarray) -> np.ndarray:
    import scipy.linalg as sla

    return sla.null_space(M)


@dataclass(frozen=True)
class ProjectionSolution:
    """A solution of the projected H∞ LMIs.

    Parameters
    ----------
    R, S : ndarray
        The two Lyapunov-type matrices (in the plant's states).
    gamma : float
        The minimised bound.
    """

    R: np.ndarray
    S: np.ndarray
    gamma: float

    def __post_init__(self):
        _freeze(self)


def projection_sdp(P: GeneralizedPlant, *, margin: float = 1e-8,
                   options=None) -> ProjectionSolution:
    """Minimise γ subject to the projected H∞ LMIs (18)-(20) in R, S.

    Parameters
    ----------
    P : GeneralizedPlant
        A (balanced) plant.
    margin : float
        Margin of the strict inequalities.
    options : dict of str to dict, optional
        Solver options for this problem (``lmi_tools.solve``).

    Returns
    -------
    ProjectionSolution
    """
    import cvxpy as cp

    n, nw, nz = P.order, len(P.w), len(P.z)
    A, B1, C1, D11 = P.A, P.B1, P.C1, P.D11
    NR = _nullspace(np.hstack([P.B2.T, P.D12.T]))
    NS = _nullspace(np.hstack([P.C2, P.D21]))
    R = cp.Variable((n, n), symmetric=True)
    S = cp.Variable((n, n), symmetric=True)
    g = cp.Variable(nonneg=True)
    I_z, I_w, I_n = np.eye(nz), np.eye(nw), np.eye(n)
    LR = cp.bmat([[A @ R + R @ A.T, R @ C1.T, B1], [C1 @ R, -g * I_z, D11],
                  [B1.T, D11.T, -g * I_w]])
    LS = cp.bmat([[A.T @ S + S @ A, S @ B1, C1.T], [B1.T @ S, -g * I_w, D11.T],
                  [C1, D11, -g * I_z]])
    TR = np.block([[NR, np.zeros((n + nz, nw))], [np.zeros((nw, NR.shape[1])), I_w]])
    TS = np.block([[NS, np.zeros((n + nw, nz))], [np.zeros((nz, NS.shape[1])), I_z]])
    cons = []
    for T, L in ((TR, LR), (TS, LS)):
        if T.shape[1]:
            M = T.T @ L @ T
            cons.append(0.5 * (M + M.T) << -margin * np.eye(T.shape[1]))
    coupling = cp.bmat([[R, I_n], [I_n, S]])
    cons += [0.5 * (coupling + coupling.T) >> 0]
    solve(cp.Problem(cp.Minimize(g), cons), "H∞ (projection) LMIs", options=options)
    return ProjectionSolution(R=np.asarray(R.value), S=np.asarray(S.value),
                              gamma=float(g.value))


def hinf_norm(sys) -> float:
    """The H∞ norm, recomputed (python-control ``norm``, SLICOT AB13DD).

    Parameters
    ----------
    sys : control.StateSpace
        A closed loop.

    Returns
    -------
    float
        ‖sys‖∞; inf when unstable.
    """
    import control as ct

    if not is_stable(np.linalg.eigvals(np.asarray(sys.A))):
        return float("inf")
    return float(ct.norm(sys, p="inf", tol=1e-10, print_warning=False))


def h2_norm(sys) -> float:
    """The H2 norm (python-control ``norm``).

    Parameters
    ----------
    sys : control.StateSpace
        A closed loop.

    Returns
    -------
    float
        ‖sys‖₂; inf with a direct feedthrough (above 1e-9 relative) or when unstable.
    """
    import control as ct

    if not is_stable(np.linalg.eigvals(np.asarray(sys.A))):
        return float("inf")
    D = np.asarray(sys.D)
    scale = max(1.0, float(np.abs(np.asarray(sys.C)).max(initial=0.0)),
                float(np.abs(np.asarray(sys.B)).max(initial=0.0)))
    if np.any(np.abs(D) > 1e-9 * scale):
        return float("inf")
    return float(ct.norm(ct.ss(sys.A, sys.B, sys.C, np.zeros_like(D)), p=2,
                         print_warning=False))


def _riccati_design(P: GeneralizedPlant, margin: float):
    """python-control's hinfsyn γ, then SLICOT's suboptimal controller at γ backed off
    from its optimum: ("ok", (Ak, Bk, Ck, Dk, γ, bound)) or ("error", message)."""
    import control as ct
    from slycot import sb10ad

    try:
        sys = P.statespace()
        _, _, gam, _ = ct.hinfsyn(sys, len(P.y), len(P.u))
        # hinfsyn's own controller is the one at its γ estimate, where the Riccati
        # solutions blow up: on the spindle its poles reached -1.4e14 rad/s and the
        # loop was unstable. SB10AD's suboptimal mode (job 4; python-control has no
        # call for it) at a backed-off γ gives a well-conditioned one
        for step in BACKOFF_STEPS:
            bound = float(gam) * (1 + step * margin)
            Ak, Bk, Ck, Dk = sb10ad(sys.nstates, sys.ninputs, sys.noutputs, len(P.u),
                                    len(P.y), bound, sys.A, sys.B, sys.C, sys.D,
                                    job=4)[1:5]
            K = ct.ss(Ak, Bk, Ck, Dk)
            if hinf_norm(sys.lft(K, nu=len(P.u), ny=len(P.y))) <= \
                    bound * (1 + GAMMA_TOLERANCE):
                break
        return "ok", (np.asarray(Ak), np.asarray(Bk), np.asarray(Ck), np.asarray(Dk),
                      float(gam), bound)
    except Exception as exc:  # slycot's own error types
        return "error", (str(exc).strip().splitlines()[0] if str(exc).strip()
                         else type(exc).__name__)


def _riccati(P: GeneralizedPlant, margin: float):
    """``_riccati_design`` in a forked child with a time limit (``RICCATI_TIMEOUT_S``):
    on large or singular plants SLICOT can take minutes or never return."""
    import multiprocessing as mp

    def work(conn):
        conn.send(_riccati_design(P, margin))
        conn.close()

    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=work, args=(child,), daemon=True)
    proc.start()
    child.close()
    if parent.poll(RICCATI_TIMEOUT_S):
        status, value = parent.recv()
    else:
        status, value = "error", f"no answer within {RICCATI_TIMEOUT_S:g} s"
    proc.join(1.0)
    if proc.is_alive():
        proc.kill()
    return status, value


@dataclass(frozen=True)
class RiccatiBaseline:
    """The Riccati H∞ design, or why there is none.

    Parameters
    ----------
    controller : Controller or None
        The controller; None when skipped or failed.
    gamma : float or None
        Its γ (python-control ``hinfsyn``).
    note : str
        Empty, or why the baseline was skipped or failed.
    gamma_bound : float or None
        The bound the controller was built for.
    where : str
        ``in-process``, ``child process``, ``skipped`` or ``failed``.
    """

    controller: Controller | None
    gamma: float | None
    note: str
    gamma_bound: float | None = None
    where: str = ""


def riccati_baseline(P: GeneralizedPlant, *, gamma_margin: float = 0.02,
                     policy: str = "always") -> RiccatiBaseline:
    """The Riccati H∞ optimum γ and a controller at a backed-off bound, or the reason
    there is none.

    Parameters
    ----------
    P : GeneralizedPlant
        The plant.
    gamma_margin : float
        Relative back-off from the optimal γ for the controller (times 1, 2.5, 5, ...
        while the rebuilt loop misses its bound, as for the LMI method).
    policy : str
        ``always``: run it (in-process up to ``BASELINE_ORDER`` states, above that in a
        child process with a time limit); ``auto``: run it in-process up to
        ``BASELINE_ORDER`` states, skip it above; ``never``: skip it.

    Returns
    -------
    RiccatiBaseline
        ``where`` says how it ran (``in-process``, ``child process``) or ``skipped``.
    """
    if policy not in BASELINES:
        raise ValueError(f"unknown baseline policy {policy!r}; valid: {', '.join(BASELINES)}")
    if policy == "never":
        return RiccatiBaseline(None, None, "Riccati baseline skipped: baseline: never",
                               where="skipped")
    violated = check_assumptions(P, "riccati")
    if violated:
        return RiccatiBaseline(None, None, "Riccati baseline skipped: " + "; ".join(violated),
                               where="skipped")
    # lightly damped modes (ζ < 1e-3): hinfsyn ran 18 minutes in-process on the 8 mm
    # three-disc rig (order 12, ζ = 3e-5) and never returned on random rotor-like plants
    # of order 14 (tests/hard_plants.py): only in a child process with a time limit
    light = light_modes(P.A, count=1)
    small = P.order <= BASELINE_ORDER and not light
    if policy == "auto" and light:
        z, f = light[0]
        return RiccatiBaseline(
            None, None, f"Riccati baseline skipped: the plant has a mode with ζ = {z:.2g} "
                        f"at {f:.4g} Hz (below {LIGHT_DAMPING:g}), where hinfsyn ran for "
                        f"minutes or never returned (measured: 18 min at order 12); "
                        f"controller.hinf.baseline: always runs it in a child process with a "
                        f"{RICCATI_TIMEOUT_S:g} s limit", where="skipped")
    if policy == "auto" and not small:
        return RiccatiBaseline(
            None, None, f"Riccati baseline skipped: the plant has {P.order} states, above "
                        f"the {BASELINE_ORDER} up to which it runs by default "
                        f"(hinfsyn took 1.6 s at order 20 and gave no answer within 60 s at "
                        f"40); controller.hinf.baseline: always runs it", where="skipped")
    status, value = _riccati_design(P, gamma_margin) if small else _riccati(P, gamma_margin)
    where = "in-process" if small else "child process"
    if status != "ok":
        return RiccatiBaseline(None, None, f"Riccati baseline failed: {value}",
                               where="failed")
    A, B, C, D, gam, bound = value
    return RiccatiBaseline(output_controller(A, B, C, D, P), gam, "",
                           gamma_bound=bound, where=where)


def evaluate(kind: str, method: str, P: GeneralizedPlant, K: Controller, *,
             gamma_bound: float, gamma_optimal: float, h2_channel=None,
             h2_bound: float | None = None, gamma_riccati: float | None = None,
             notes=(), timings=None, gamma_search: dict | None = None,
             baseline: str = "") -> Evaluation:
    """Recompute a controller's norms and poles from the closed loop, and check them.

    Parameters
    ----------
    kind, method : str
        What was designed, and how.
    P : GeneralizedPlant
        The plant.
    K : Controller
        The controller.
    gamma_bound : float
        The bound the synthesis imposed.
    gamma_optimal : float
        The optimum found before back-off.
    h2_channel : tuple of (list of int, list of int), optional
        (w indices, z indices) of the H2 channel; all of w and z when omitted.
    h2_bound : float, optional
        The H2 bound of a mixed design.
    gamma_riccati : float, optional
        The Riccati baseline's γ.
    notes : sequence of str
        Notes to carry.
    timings : dict, optional
        Step timings [s].
    gamma_search : dict, optional
        How γ was found (``HinfDesign.gamma_search``).
    baseline : str
        How the Riccati baseline ran (``HinfDesign.baseline``).

    Returns
    -------
    Evaluation
        The controller (of type ``kind``, its ``design`` a ``HinfDesign``), its loop with
        P (``ambctl.loop.close_generalized``), no cost, and the checks.
    """
    from dataclasses import replace

    cl = lft(P, K)
    loop = close_generalized(P, K)
    poles = loop.poles
    stable = is_stable(poles)
    gam = hinf_norm(cl)
    wi, zi = h2_channel if h2_channel is not None else (list(range(len(P.w))),
                                                        list(range(len(P.z))))
    h2 = h2_norm(cl[zi, wi]) if stable else float("inf")
    checks = [Check("closed_loop_stable", stable,
                    f"largest closed-loop real part {float(np.max(poles.real)):.6g} 1/s"),
              Check("hinf_within_bound", stable and gam <= gamma_bound * (1 + GAMMA_TOLERANCE),
                    f"recomputed ‖T_zw‖∞ = {gam:.6g} against the bound {gamma_bound:.6g} "
                    f"(tolerance {GAMMA_TOLERANCE:.0e})")]
    if h2_bound is not None:
        checks.append(Check("h2_within_bound", h2 <= h2_bound * (1 + GAMMA_TOLERANCE),
                            f"recomputed ‖T_z2w2‖₂ = {h2:.6g} against the bound "
                            f"{h2_bound:.6g}"))
    notes = [n for n in notes if n]
    # a stable controller that achieves less than the "optimum" proves it was none
    is_bound = bool(stable and gam < gamma_optimal * (1 - OPTIMUM_TOLERANCE))
    if is_bound:
        source = ("python-control's hinfsyn" if method == "riccati" else
                  "the Hamiltonian γ bisection" if (gamma_search or {}).get("method")
                  == "hamiltonian" else "the LMI γ minimisation")
        notes.append(f"{BOUND_NOTE} ({gam:.6g} < {gamma_optimal:.6g}, "
                     f"{100 * (1 - gam / gamma_optimal):.3g} % lower): {source} stopped above "
                     f"the optimum, so gamma_optimal = {gamma_optimal:.6g} is only an upper "
                     f"bound on the optimal γ, which is at most {gam:.6g} "
                     f"(hinf.gamma_optimal_is_bound in design.json)")
    record = HinfDesign(method=method, plant=P, gamma_bound=float(gamma_bound),
                        gamma_optimal=float(gamma_optimal), gamma_achieved=gam, h2_norm=h2,
                        h2_bound=h2_bound, gamma_riccati=gamma_riccati, notes=tuple(notes),
                        timings=dict(timings or {}), gamma_optimal_is_bound=is_bound,
                        gamma_search=None if gamma_search is None else dict(gamma_search),
                        baseline=baseline)
    return Evaluation(controller=replace(K, kind=kind, design=record), loop=loop, cost=None,
                      checks=tuple(checks))


def _baseline_policy(baseline) -> str:
    """``baseline`` as a policy (``True``/``False`` are ``auto``/``never``)."""
    if baseline is True:
        return "auto"
    if baseline is False:
        return "never"
    if baseline not in BASELINES:
        raise ValueError(f"unknown baseline policy {baseline!r}; valid: "
                         f"{', '.join(BASELINES)}")
    return baseline


def hinf(P: GeneralizedPlant, *, method: str = "lmi", gamma_margin: float = 0.02,
         baseline="auto", gamma_search: str = "hamiltonian",
         progress: Callable[[str], None] | None = None) -> Evaluation:
    """Suboptimal H∞ output-feedback controller of the plant's order.

    Parameters
    ----------
    P : GeneralizedPlant
        The plant. With D22 ≠ 0, ``lmi`` designs K0 for the plant with D22 = 0 and
        returns K = K0 (I + D22 K0)⁻¹ (``generalized.undo_loop_shift``), checked on P;
        ``riccati`` (SLICOT) handles D22 itself.
    method : str
        ``lmi`` (the conditioned change-of-variables LMI, any plant meeting
        stabilisability/detectability) or ``riccati`` (python-control ``hinfsyn``).
    gamma_margin : float
        Relative back-off from the optimal γ before reconstructing (``lmi``).
    baseline : str or bool
        The Riccati design for comparison (``lmi``): ``auto`` (in-process up to
        ``BASELINE_ORDER`` states, skipped above), ``always``, ``never``; True and
        False mean ``auto`` and ``never``. Skipped with a note when its assumptions
        fail.
    gamma_search : str
        ``hamiltonian``: bisection on the Riccati conditions (``gamma_search.py``) where
        the plant is regular, else (with a note) the projection SDP; ``lmi``: the
        projection SDP.
    progress : callable, optional
        Called with a short line at each step (the γ search's tests, the SDPs).

    Returns
    -------
    Evaluation
        The controller (its ``design`` a ``HinfDesign``), its loop and its checks.
    """
    methods = ("lmi", "riccati")
    if method not in methods:
        raise ValueError(f"unknown H∞ method {method!r}; valid: {', '.join(methods)}")
    if gamma_search not in GAMMA_SEARCHES:
        raise ValueError(f"unknown γ search {gamma_search!r}; valid: "
                         f"{', '.join(GAMMA_SEARCHES)}")
    policy = _baseline_policy(baseline)
    violated = check_assumptions(P, method)
    if violated:
        raise DesignError(f"H∞ ({method}): the plant violates " + "; ".join(violated))
    say = progress if progress is not None else (lambda msg: None)
    timings: dict[str, float] = {}
    notes: list[str] = []
    t0 = time.perf_counter()
    if method == "riccati":
        say("Riccati design (python-control hinfsyn, SLICOT)")
        ric = riccati_baseline(P, gamma_margin=gamma_margin, policy="always")
        timings["riccati"] = time.perf_counter() - t0
        if ric.controller is None:
            raise DesignError(ric.note.replace("baseline skipped", "design impossible")
                              .replace("baseline failed", "design failed"))
        return evaluate("hinf", "riccati", P, ric.controller, gamma_bound=ric.gamma_bound,
                        gamma_optimal=ric.gamma, gamma_riccati=ric.gamma, notes=notes,
                        timings=timings)
    if policy != "never":
        say("Riccati baseline (python-control hinfsyn)")
    ric = riccati_baseline(P, gamma_margin=gamma_margin, policy=policy)
    timings["riccati"] = time.perf_counter() - t0
    if policy != "never":
        notes.append(ric.note)
    # u reaching y directly (D22 ≠ 0): design K0 for the plant with D22 = 0, whose
    # closed loop with K0 is that of P with K = K0 (I + D22 K0)⁻¹ (the loop shift)
    shifted = has_feedthrough(P)
    P0 = without_feedthrough(P) if shifted else P
    K = None
    search = {"requested": gamma_search}
    attempts = Attempts()
    singular = regular(P0)
    best_gamma = None           # the smallest γ any search gave, for the advice

    def by_riccati():
        """The Hamiltonian γ search and the controller on its Riccati solutions, or
        None (with the reason in notes and attempts)."""
        nonlocal best_gamma
        t0 = time.perf_counter()
        try:
            opt = hamiltonian_gamma(P0, gamma_margin, progress=say)
        except DesignError as exc:
            notes.append(f"γ search: lmi (projection SDP) instead of hamiltonian: {exc}")
            attempts.add("Hamiltonian γ bisection", str(exc))
            return None
        finally:
            timings["solve_gamma"] = timings.get("solve_gamma", 0.0) + \
                time.perf_counter() - t0
        best_gamma = opt.gamma
        attempts.add("Hamiltonian γ bisection", f"γ_opt = {opt.gamma:.6g} "
                                                f"({opt.search['steps']} Riccati tests)")
        t0 = time.perf_counter()
        say(f"conditioned LMI at γ = {opt.gamma * (1 + gamma_margin):.6g}")
        last = None
        out = None
        for Pb, sigma in ((opt.plant, opt.sigma), *opt.alternatives):
            try:
                Kr, gamma, tried = _reconstruct(P0, Pb, opt.gamma, gamma_margin, sigma,
                                                opt.alpha, steps=2)
                out = (opt, Kr, gamma, tried)
                break
            except DesignError as exc:
                last = exc
        timings["conditioned_solve_and_reconstruct"] = (
            timings.get("conditioned_solve_and_reconstruct", 0.0) + time.perf_counter() - t0)
        if out is None:
            attempts.add(f"conditioned LMI on the Riccati solutions "
                         f"({1 + len(opt.alternatives)} balancing(s))", str(last))
            notes.append(f"γ search: the controller could not be built on the Riccati "
                         f"solutions ({last}); the projection SDP was used instead")
        else:
            attempts.add("conditioned LMI on the Riccati solutions",
                         f"controller at γ = {out[2]:.6g}")
        return out

    def by_sdp():
        """The projection SDP and the controller on its R, S, or raise DesignError."""
        nonlocal best_gamma
        t0 = time.perf_counter()
        say("γ SDP (projection LMIs, CLARABEL)")
        try:
            opt = optimal_gamma(P0)
        except DesignError as exc:
            attempts.add("projection SDP (γ minimisation, CLARABEL then SCS)", str(exc))
            raise
        finally:
            timings["solve_gamma"] = timings.get("solve_gamma", 0.0) + \
                time.perf_counter() - t0
        best_gamma = opt.gamma if best_gamma is None else min(best_gamma, opt.gamma)
        attempts.add("projection SDP", f"γ_opt = {opt.gamma:.6g}")
        t1 = time.perf_counter()
        say(f"conditioned LMI at γ = {opt.gamma * (1 + gamma_margin):.6g}")
        try:
            Kr, gamma, tried = _reconstruct(P0, opt.plant, opt.gamma, gamma_margin,
                                            opt.sigma, opt.alpha)
        except DesignError as exc:
            attempts.add("conditioned LMI on the SDP's R and S (back-offs "
                         f"{', '.join(f'{b * gamma_margin:.0%}' for b in BACKOFF_STEPS)})",
                         str(exc))
            raise
        finally:
            timings["conditioned_solve_and_reconstruct"] = (
                timings.get("conditioned_solve_and_reconstruct", 0.0)
                + time.perf_counter() - t1)
        search.update(method="lmi", steps=opt.solves, seconds=time.perf_counter() - t0)
        return opt, Kr, gamma, tried

    def fail(exc):
        hints = advice(P0, gamma=best_gamma, method="lmi", gamma_search=gamma_search,
                       regular=not singular)
        return DesignError(failure_message(f"H∞ (lmi): no controller ({exc})", attempts,
                                           hints))

    found = None
    if gamma_search == "hamiltonian":
        if singular:
            notes.append("γ search: lmi (projection SDP) instead of hamiltonian: the plant "
                         "is not regular (" + "; ".join(singular) + ")")
        else:
            found = by_riccati()
            if found is not None:
                search.update(found[0].search)
    if found is None:
        try:
            found = by_sdp()
        except DesignError as exc:
            if gamma_search == "lmi" and not singular:
                # the SDP failed: the Riccati route is the other way to the controller
                notes.append(f"the projection SDP failed ({exc}); the Hamiltonian γ "
                             f"search was tried instead")
                found = by_riccati()
                if found is None:
                    raise fail(exc) from None
                search.update(found[0].search)
            else:
                raise fail(exc) from None
    opt, K, gamma, tried = found
    gam_opt = opt.gamma
    if best_gamma is not None and best_gamma < gam_opt * (1 - GAMMA_TOLERANCE):
        # the Riccati bisection found a lower γ than the SDP that built the controller:
        # the SDP's optimum is then above the true one (the closed loop decides)
        notes.append(f"the Hamiltonian γ search found γ_opt = {best_gamma:.6g}, "
                     f"{100 * (gam_opt / best_gamma - 1):.3g} % below the projection SDP's "
                     f"{gam_opt:.6g}, which built the controller: the SDP stopped above "
                     f"the optimum, which is at most {best_gamma:.6g} if the Riccati "
                     f"solutions are accurate")
    if shifted:
        K = undo_loop_shift(K, P.D22, what="H∞ (lmi)")
        notes.append(LOOP_SHIFT_NOTE)
    if tried > 1:
        notes.append(f"the controller was reconstructed at γ = {gamma:.6g}, after "
                     f"{tried - 1} larger back-off(s) from the optimum {gam_opt:.6g}")
    return evaluate("hinf", "lmi", P, K, gamma_bound=gamma, gamma_optimal=gam_opt,
                    gamma_riccati=ric.gamma, notes=notes, timings=timings,
                    gamma_search=search, baseline=ric.where if policy != "never"
                    else "skipped")


@dataclass(frozen=True)
class HamiltonianOptimum:
    """The optimal γ from the Riccati bisection, and the plant balanced for the
    conditioned synthesis (as ``GammaOptimum``).

    Parameters
    ----------
    plant : GeneralizedPlant
        The balanced, frequency-scaled plant, transformed so that R = γ X∞⁻¹ and
        S = γ Y∞⁻¹ at the balancing γ are both diag(σ).
    alpha : float
        The frequency scale [rad/s].
    sigma : ndarray
        The diagonal of the balanced R and S.
    gamma : float
        The optimal γ (upper end of the final bracket).
    search : dict
        ``method`` (``hamiltonian``), ``steps``, ``tolerance``, ``lower``, ``seconds``.
    alternatives : tuple of (GeneralizedPlant, ndarray)
        Further (plant, σ) balanced on other candidate R, S
        (``gamma_search.projection_solutions``), tried when the first gives no
        controller.
    """

    plant: GeneralizedPlant
    alpha: float
    sigma: np.ndarray
    gamma: float
    search: dict
    alternatives: tuple = ()

    def __post_init__(self):
        _freeze(self)


def hamiltonian_gamma(P: GeneralizedPlant, margin: float, *, balance_gamma=None,
                      balance_factor=None,
                      progress: Callable[[str], None] | None = None) -> HamiltonianOptimum:
    """The optimal γ of a regular plant by bisection on the Riccati conditions
    (``gamma_search.bisect``), on the diagonally balanced, frequency-scaled plant, which
    is then balanced on R = γ X∞⁻¹ and S = γ Y∞⁻¹ at ``balance_gamma`` (by default
    γ_opt (1 + margin), where the controller is built).

    Parameters
    ----------
    P : GeneralizedPlant
        A regular plant with D22 = 0.
    margin : float
        The relative back-off of the controller.
    balance_gamma : float, optional
        The γ to balance at (a mixed design's H∞ bound).
    balance_factor : float, optional
        Or the γ to balance at as this factor times the optimum.
    progress : callable, optional
        Called with a line after each Riccati test.

    Returns
    -------
    HamiltonianOptimum

    Raises
    ------
    DesignError
        When the bisection finds no bracket or no R, S can be formed.
    """
    scaled = frequency_scale(balance(P))
    Ps = scaled.plant
    res = bisect(Ps, progress=progress)
    gb = (balance_gamma if balance_gamma is not None else
          res.gamma * balance_factor if balance_factor is not None else
          res.gamma * (1 + margin))
    if not gb > res.gamma:
        # a bound below the optimum: the caller reports it; balance somewhere valid
        gb = res.gamma * (1 + max(margin, 0.02))
    balanced = [b for b in (lyapunov_balance(Ps, R, S)
                             for R, S in projection_solutions(Ps, gb)) if b.done]
    if not balanced:
        raise DesignError(f"no positive definite Riccati solutions at γ = {gb:.6g} to "
                          f"balance the plant on")
    return HamiltonianOptimum(plant=balanced[0].plant, alpha=scaled.alpha,
                              sigma=balanced[0].sigma, gamma=res.gamma,
                              alternatives=tuple((b.plant, b.sigma) for b in balanced[1:]),
                              search={
                                  "method": "hamiltonian", "steps": res.steps,
                                  "tolerance": res.tolerance, "lower": res.lower,
                                  "seconds": res.seconds})


#: the note of a design whose plant has a direct feedthrough D22
LOOP_SHIFT_NOTE = ("D22 ≠ 0: designed for the plant with D22 = 0 (K0), then K = K0 "
                   "(I + D22 K0)⁻¹, the controller stored; its norms are recomputed on the "
                   "plant with D22")


@dataclass(frozen=True)
class GammaOptimum:
    """The smallest γ of the projection LMIs, and the plant scaled for the solver.

    Parameters
    ----------
    plant : GeneralizedPlant
        The plant, scaled (frequency) and transformed (states) so that the optimum's R
        and S are both diag(σ); the same K(s) serves it and the original plant once
        ``lmi_tools.unscale_controller`` has undone the frequency scale.
    alpha : float
        The frequency scale [rad/s]: the plant is P(α s).
    sigma : ndarray
        The diagonal of the balanced R and S.
    gamma : float
        The optimal γ (the H∞ norm is unchanged by the scalings).
    solves : int
        SDPs solved (1, or 2 when a first one had to give the scaling).
    """

    plant: GeneralizedPlant
    alpha: float
    sigma: np.ndarray
    gamma: float
    solves: int = 1

    def __post_init__(self):
        _freeze(self)


def optimal_gamma(P: GeneralizedPlant) -> GammaOptimum:
    """The smallest γ of the projection LMIs, on a plant scaled for the solver.

    Steps (each a state similarity or a frequency scaling, so the H∞ norm is
    unchanged): diagonal balancing; frequency scaling so that the fastest pole is at
    1 rad/s; balancing on the H2 Riccati solutions (a cheap estimate of R and S; without
    it the first solve on an AMB rotor plant stopped 30 % above the optimum, and a
    second solve was needed); the γ-minimising SDP; and a last balancing on its own R
    and S, so that the synthesis that follows sees R = S = diag(σ).

    Parameters
    ----------
    P : GeneralizedPlant
        The plant.

    Returns
    -------
    GammaOptimum
    """
    scaled = frequency_scale(balance(P))    # K (from y to u) is unchanged by the states
    est = riccati_balance(scaled.plant)
    Pb = est.plant
    solves = 1
    if not est.done:
        solves = 2
        # no stabilising Riccati solution: a first SDP gives the scaling instead
        first = projection_sdp(Pb, options=GAMMA_TOLERANCES)
        Pb = lyapunov_balance(Pb, first.R, first.S).plant
    sol = projection_sdp(Pb, options=GAMMA_TOLERANCES)
    bal = lyapunov_balance(Pb, sol.R, sol.S)
    if not bal.done:
        raise DesignError(f"H∞ (lmi): the solver's R and S at γ = {sol.gamma:.6g} are not "
                          f"positive definite (an inaccurate solve); no controller can be "
                          f"built from them")
    return GammaOptimum(plant=bal.plant, alpha=scaled.alpha, sigma=bal.sigma,
                        gamma=sol.gamma, solves=solves)


#: back-off factors (times gamma_margin) tried in turn until a controller checks out
BACKOFF_STEPS = (1.0, 2.5, 5.0, 10.0, 25.0)


def _reconstruct(P, Pb, gam_opt, margin, sigma, alpha, steps=None):
    """Relax γ, solve the change-of-variables LMI for a well-conditioned solution, rebuild
    K and verify it on the closed loop; back off further while it fails the check (the
    first ``steps`` of ``BACKOFF_STEPS``, all by default)."""
    last = None
    for k, step in enumerate(BACKOFF_STEPS[:steps], start=1):
        gamma = gam_opt * (1 + step * margin)
        for fixed in ("Y", "X"):
            try:
                K = unscale_controller(conditioned_controller(Pb, gamma, sigma,
                                                              fixed=fixed), alpha)
            except DesignError as exc:
                last = str(exc)
                continue
            if hinf_norm(lft(P, K)) <= gamma * (1 + GAMMA_TOLERANCE):
                return K, gamma, k
            last = f"the rebuilt controller missed the bound {gamma:.6g}"
    singular = [v for v in check_assumptions(P, "riccati") if "rank" in v]
    hint = ("; the plant is singular, and its optimum may be approached only by controllers "
            "whose gain grows without bound: " + "; ".join(singular)) if singular else ""
    raise DesignError(f"H∞ (lmi): no controller could be rebuilt within "
                      f"{BACKOFF_STEPS[:steps][-1] * margin:.0%} of the optimum {gam_opt:.6g} "
                      f"({last}){hint}")


def summary(ev: Evaluation) -> dict:
    """The output-feedback part of design.json: the controller's matrices, the norms,
    the notes and the generalised plant's channels.

    Parameters
    ----------
    ev : Evaluation
        An H∞ or mixed H2/H∞ design.

    Returns
    -------
    dict
        ``controller`` (type, method, order, inputs, input_units, outputs,
        output_units, convention, A, B, C, D),
        ``hinf`` (γ achieved, bound, optimal, Riccati; ``gamma_search``, ``baseline``),
        ``h2``, ``notes``, ``timings_s``, ``generalized_plant``.
    """
    K, d = ev.controller, ev.design

    def matrix(a):
        return np.asarray(a, dtype=float).tolist()

    return {
        "controller": {"type": K.kind, "method": d.method, "order": K.order,
                       "inputs": list(K.inputs), "input_units": list(K.input_units),
                       "outputs": list(K.outputs), "output_units": list(K.output_units),
                       "convention": "u = K(s) y, lower LFT (as hinfsyn); y = r - sensors",
                       "A": matrix(K.A), "B": matrix(K.B), "C": matrix(K.C),
                       "D": matrix(K.D)},
        "hinf": {"gamma": d.gamma_achieved, "gamma_bound": d.gamma_bound,
                 "gamma_optimal": d.gamma_optimal,
                 # true: the controller achieves less than gamma_optimal, which is then
                 # only an upper bound on the optimal γ (see notes)
                 "gamma_optimal_is_bound": d.gamma_optimal_is_bound,
                 "gamma_riccati": d.gamma_riccati,
                 # how gamma_optimal was found: method (hamiltonian: Riccati bisection;
                 # lmi: projection SDP), requested, steps, seconds (tolerance, lower)
                 "gamma_search": d.gamma_search,
                 # the Riccati baseline: in-process, child process, skipped, failed
                 "baseline": d.baseline or None},
        "h2": {"norm": d.h2_norm, "bound": d.h2_bound},
        "notes": list(d.notes),
        "timings_s": dict(d.timings),
        "generalized_plant": {"order": d.plant.order, "w": list(d.plant.w),
                              "u": list(d.plant.u), "z": list(d.plant.z),
                              "y": list(d.plant.y)},
    }
