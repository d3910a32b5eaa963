"""Reduce stage: RotorModel -> ReducedModel (Guyan, modal truncation, balanced truncation).

- ``guyan``: static condensation onto master DOFs, T = [I; -K_ss⁻¹ K_sm]; exact at zero
  frequency. The reduced states are the masters' displacements and velocities.
- ``modal``: the lowest N undamped modes of (M, K), K with the bearings' negative
  stiffness (as Sivrioglu et al. eqs. 31-35: the unstable rigid modes come first); the
  retained modes' frequencies are kept exactly. States [ξ; ξ'], ξ = Ψ'M q.
- ``balanced``: balanced truncation of the coil-to-sensor state space at the design speed
  (SLICOT AB09MD through slycot, as python-control's ``balred``), on the diagonally
  balanced state space: the unstable part (Re λ ≥ -1e-12 · max |λ|, ``is_stable``'s
  boundary: rigid-body roots, undamped modes) is kept whole and the stable part
  truncated; the error of the stable part is bounded by twice the sum of its discarded
  Hankel singular values.

Every reduction reports its error: the retained natural frequencies against the full
model's, one to one (``frequency_matches``), the full-model modes it skipped below its
highest retained one (``not_retained``), and the peak error of the frequency response
from inputs to sensors up to a stated frequency; ``notes`` say what deserves a look
(skipped modes, a response error above 10 %, SLICOT's warnings).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from .errors import ModelError
from .model.plant import second_order_to_state_space
from .model.rotor import NODE_TOLERANCE, RotorModel, rotor_plant
from .signals import rate_unit
from .types import Plant, _freeze

METHODS = ("guyan", "modal", "balanced")

#: a response error above this (relative) is noted in the reduction's report [-]
RESPONSE_ERROR_NOTE = 0.10


@dataclass(frozen=True)
class FrequencyMatch:
    """A retained natural frequency against the nearest one of the full model."""

    reduced_hz: float
    full_hz: float
    error_percent: float


@dataclass(frozen=True)
class ReducedModel:
    """A reduced rotor model with its error against the full model.

    Parameters
    ----------
    plant : Plant
        The reduced plant (second-order form for guyan and modal), with the full
        model's input and output names and units; its states have units for guyan
        (the masters' [m], [rad] and rates) and none for modal and balanced coordinates.
    method : str
        ``guyan``, ``modal`` or ``balanced``.
    full : Plant
        The full model's plant at the same speed.
    projection : (r, n) ndarray or None
        x_r = projection @ x_full; None for balanced truncation (its states are not
        functions of the full state that a sensor could measure).
    hankel_sv : (k,) ndarray
        Hankel singular values of the stable part, descending (balanced only).
    n_unstable : int
        Balanced only (0 otherwise): the states kept whole, one per eigenvalue of the
        full A with Re λ ≥ -``stability_tol``.
    frequencies : tuple of FrequencyMatch
        Retained natural frequencies against the full model's (empty when the errors
        were not measured, ``reduce(..., errors=False)``).
    response_error : float or None
        max over ω ≤ 2π·f_max of σ̄(G_full - G_red)(jω) / max σ̄(G_full)(jω) [-];
        None without sensors or inputs, or when not measured.
    response_error_up_to_hz : float
        f_max [Hz] (nan when not measured and not given).
    source : RotorModel
        The full model.
    not_retained_hz : tuple of float
        Full-model natural frequencies [Hz] up to the highest retained one that no
        retained frequency is matched to (``not_retained``).
    stability_tol : float
        Balanced only: Re λ ≥ -stability_tol [1/s] counts as unstable (nan otherwise).
    notes : tuple of str
        What the reduction found worth saying: SLICOT's warnings, a response error above
        ``RESPONSE_ERROR_NOTE``, skipped modes.
    error_grid_hz : (N,) ndarray or None
        The frequencies [Hz] the response error was measured at (``frequency_grid``);
        None when not measured.
    sigma_full, sigma_reduced : (N,) ndarray or None
        σ̄ of the full and the reduced model's input-to-sensor response at
        ``error_grid_hz`` (``max_singular_values``: inf at an undamped pole), kept from
        the error's responses for the reduction plot; None when not measured.
    """

    plant: Plant
    method: str
    full: Plant
    projection: np.ndarray | None
    hankel_sv: np.ndarray
    n_unstable: int
    frequencies: tuple[FrequencyMatch, ...]
    response_error: float | None
    response_error_up_to_hz: float
    source: RotorModel = field(repr=False)
    not_retained_hz: tuple[float, ...] = ()
    stability_tol: float = float("nan")
    notes: tuple[str, ...] = ()
    error_grid_hz: np.ndarray | None = None
    sigma_full: np.ndarray | None = None
    sigma_reduced: np.ndarray | None = None

    def __post_init__(self):
        _freeze(self)

    @property
    def kept_states(self) -> int:
        return self.plant.n_states


def master_dofs(model: RotorModel, masters) -> list[int]:
    """Indices of the model DOFs named by ``reduce.masters`` entries (position, dofs).

    Parameters
    ----------
    model : RotorModel
        The FE model.
    masters : sequence of ambctl.config.sections.Master
        Each with a position ``at`` [m] and DOF directions.

    Returns
    -------
    list of int
        DOF indices, in the order given.
    """
    index = {name: i for i, name in enumerate(model.dofs)}
    out = []
    for k, master in enumerate(masters):
        node = int(np.argmin(np.abs(model.nodes - master.at)))
        if abs(model.nodes[node] - master.at) > NODE_TOLERANCE:
            raise ModelError(f"{master.at:g} m is not on a node", path=f"reduce.masters[{k}].at")
        dirs = [d for d in master.dofs if not (model.planar and d in ("y", "ty"))]
        found = [index[f"n{node}.{d}"] for d in dirs if f"n{node}.{d}" in index]
        if not found:
            raise ModelError(f"no free DOF at {master.at:g} m (held by a support, or "
                             f"condensed)", path=f"reduce.masters[{k}]")
        out.extend(i for i in found if i not in out)
    return out


def _second_order(model_full: Plant, T: np.ndarray, states, positions, units,
                  proj: np.ndarray, model: RotorModel) -> tuple[Plant, np.ndarray]:
    """The reduced second-order plant q = T q_r, with the full plant's inputs and
    outputs (names and units); ``units`` are those of q_r (empty for modal ones)."""
    M = T.T @ model_full.M @ T
    D = T.T @ model_full.C @ T
    K = T.T @ model_full.K @ T
    F = T.T @ model_full.F
    M, K = 0.5 * (M + M.T), K
    A, B = second_order_to_state_space(M, K, F, D)
    n = model.n_dofs
    Cy = model_full.Cy[:, :n] @ T
    names = tuple(states) + tuple(f"{s}_dot" for s in states)
    units = tuple(units)
    plant = Plant(A=A, B=B, states=names, inputs=model_full.inputs, M=M, C=D, K=K, F=F,
                  state_positions=np.concatenate([positions, positions]),
                  Cy=np.hstack([Cy, np.zeros_like(Cy)]), outputs=model_full.outputs,
                  input_units=model_full.input_units,
                  output_units=model_full.output_units,
                  state_units=units + tuple(rate_unit(u) for u in units))
    return plant, sla.block_diag(proj, proj)


def guyan(model: RotorModel, masters: list[int], *, speed: float | None = None):
    """Guyan (static) reduction onto master DOFs.

    Parameters
    ----------
    model : RotorModel
        The FE model.
    masters : list of int
        Master DOF indices.
    speed : float, optional
        Spin speed [rad/s] of the gyroscopic terms; the design speed when omitted.

    Returns
    -------
    tuple
        (reduced Plant, projection (2nm, 2n), full Plant).
    """
    full = rotor_plant(model, speed)
    n = model.n_dofs
    m_idx = np.asarray(masters)
    s_idx = np.setdiff1d(np.arange(n), m_idx)
    K = full.K
    T = np.zeros((n, m_idx.size))
    T[m_idx, np.arange(m_idx.size)] = 1.0
    if s_idx.size:
        try:
            T[s_idx] = -np.linalg.solve(K[np.ix_(s_idx, s_idx)], K[np.ix_(s_idx, m_idx)])
        except np.linalg.LinAlgError as exc:
            raise ModelError("Guyan reduction: the slave stiffness is singular (a part of the "
                             "rotor is held by no master or support)") from exc
    S = np.zeros((m_idx.size, n))
    S[np.arange(m_idx.size), m_idx] = 1.0
    names = [model.dofs[i] for i in m_idx]
    plant, proj = _second_order(full, T, names, model.dof_positions[m_idx],
                                [model.dof_units[i] for i in m_idx], S, model)
    return plant, proj, full


def modal(model: RotorModel, n_modes: int, *, speed: float | None = None):
    """Modal truncation to the lowest undamped modes of (M, K).

    Parameters
    ----------
    model : RotorModel
        The FE model.
    n_modes : int
        Modes kept.
    speed : float, optional
        Spin speed [rad/s]; the design speed when omitted.

    Returns
    -------
    tuple
        (reduced Plant, projection, full Plant).
    """
    full = rotor_plant(model, speed)
    if n_modes > model.n_dofs:
        raise ModelError(f"the model has only {model.n_dofs} modes", path="reduce.modes")
    w2, Psi = sla.eigh(full.K, full.M, subset_by_index=[0, n_modes - 1])
    names = [f"mode{i + 1}" for i in range(n_modes)]
    plant, proj = _second_order(full, Psi, names, np.full(n_modes, np.nan),
                                [""] * n_modes, Psi.T @ full.M, model)
    return plant, proj, full


@dataclass(frozen=True)
class BalancedTruncation:
    """What ``balanced`` returns: the reduced plant and how the full one was split.

    Parameters
    ----------
    plant : Plant
        The reduced plant; its first ``n_unstable`` states are the unstable part (upper
        real Schur form), the rest the truncated balanced stable part.
    full : Plant
        The full model's plant.
    hankel_sv : (ns,) ndarray
        Hankel singular values of the full model's stable part, descending.
    n_unstable : int
        Eigenvalues of the full A with Re λ ≥ -``stability_tol`` (kept whole).
    stability_tol : float
        The boundary [1/s]: ``STABILITY_TOLERANCE`` · max(1, max |λ|), as ``is_stable``.
    notes : tuple of str
        SLICOT's warnings, as sentences (e.g. the order lowered to a minimal one).
    """

    plant: Plant
    full: Plant
    hankel_sv: np.ndarray
    n_unstable: int
    stability_tol: float
    notes: tuple[str, ...] = ()

    def __post_init__(self):
        _freeze(self)


def balanced(model: RotorModel, order: int, *, speed: float | None = None
             ) -> BalancedTruncation:
    """Balanced truncation of the input-to-sensor state space, unstable part kept whole.

    The state space is diagonally balanced first (``scipy.linalg.matrix_balance``, an
    exact change of state coordinates, so the Hankel singular values are unchanged).
    Unbalanced, a rotor's displacement and velocity states differ in scale by 1e10
    (‖A‖ = 6.5e13 against max |λ| = 1.7e6 rad/s for Houlston example 2), and SLICOT's
    Schur form, which AB09MD does not balance, put 38 of its lightly damped modes
    (Re λ = -5.5 1/s, ζ = 0.002) on the unstable side of Re λ = 0.

    The boundary passed to AB09MD is α = -``STABILITY_TOLERANCE`` · max(1, max |λ|)
    (1e-12 · max |λ|, ``linalg.is_stable``'s): an eigenvalue with Re λ ≥ α is unstable
    (kept whole: the rigid-body roots of an AMB rotor, and undamped modes whose real
    part is rounding), every other one is in the balanced, truncated stable part.
    The split SLICOT made is checked against that count of the eigenvalues of the
    balanced A.

    Parameters
    ----------
    model : RotorModel
        The FE model; needs inputs and sensors.
    order : int
        Order of the reduced model (at least the number of unstable states).
    speed : float, optional
        Spin speed [rad/s]; the design speed when omitted.

    Returns
    -------
    BalancedTruncation
        The reduced plant, the Hankel singular values of the stable part, the number of
        unstable states and SLICOT's notes.

    Raises
    ------
    ModelError
        Without inputs or sensors; when ``order`` is below the number of unstable
        states; when SLICOT fails or splits the model other than its eigenvalues say.

    References
    ----------
    .. [1] K. Glover, "All optimal Hankel-norm approximations of linear multivariable
       systems and their L∞-error bounds", Int. J. Control 39(6), 1984.
    .. [2] SLICOT Library, routine AB09MD.
    """
    import warnings

    from slycot import ab09md
    from slycot.exceptions import SlycotWarning

    from .linalg import STABILITY_TOLERANCE

    full = rotor_plant(model, speed)
    if not full.outputs or not full.inputs:
        raise ModelError("balanced truncation needs bearings or actuators and sensors")
    n, m, p = full.n_states, full.n_inputs, len(full.outputs)
    _, (d, _) = sla.matrix_balance(full.A, permute=False, separate=True)
    A, B, C = full.A / d[:, None] * d[None, :], full.B / d[:, None], full.Cy * d[None, :]
    lam = np.linalg.eigvals(A)
    tol = STABILITY_TOLERANCE * max(1.0, float(np.max(np.abs(lam)))) if n else 0.0
    unstable = lam[lam.real >= -tol]
    n_unstable = int(unstable.size)
    if order < n_unstable:
        shown = ", ".join(f"{x:.4g}" for x in sorted(unstable, key=lambda x: -x.real)[:8])
        raise ModelError(f"{order} is less than the {n_unstable} unstable "
                         f"states (eigenvalues with Re λ ≥ -{tol:.3g} 1/s: {shown}"
                         f"{', ...' if n_unstable > 8 else ''}), which are kept whole",
                         path="reduce.order")
    # at order = n_unstable AB09MD returns no Hankel singular values (zeros): ask for one
    # stable state more and keep the leading (unstable, block-diagonal) part below
    asked = order + 1 if order == n_unstable < n else order
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SlycotWarning)
        try:
            nr, Ar, Br, Cr, ns, hsv = ab09md("C", "B", "N", n, m, p, A.copy(), B.copy(),
                                             C.copy(), alpha=-tol, nr=asked, tol=0.0)
        except Exception as exc:  # slycot raises its own error types
            raise ModelError(f"balanced truncation (SLICOT AB09MD) failed: "
                             f"{' '.join(str(exc).split())}") from exc
    notes = []
    for w in caught:
        if not issubclass(w.category, SlycotWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        elif nr < asked and asked > order:   # iwarn 1 on the extra state: nothing lost
            continue
        elif nr < order:      # iwarn 1: above the order of a minimal realisation
            notes.append(f"reduce.order: {order} asked, {nr} kept: the stable part has a "
                         f"minimal realisation of order {nr - n_unstable} (Hankel singular "
                         f"values above {ns} eps σ₁, SLICOT AB09MD)")
        else:
            notes.append("SLICOT AB09MD: " + " ".join(str(w.message).split()))
    if n - ns != n_unstable:
        raise ModelError(f"balanced truncation: SLICOT AB09MD kept {n - ns} states as "
                         f"unstable, the eigenvalues say {n_unstable} (Re λ ≥ -{tol:.3g} "
                         f"1/s); an eigenvalue is too near the boundary to split the model")
    nr = min(nr, order)
    Ar, Br, Cr = Ar[:nr, :nr], Br[:nr, :m], Cr[:p, :nr]
    plant = Plant(A=Ar, B=Br, states=tuple(f"z{i + 1}" for i in range(nr)),
                  inputs=full.inputs, Cy=Cr, outputs=full.outputs,
                  state_positions=np.full(nr, np.nan), input_units=full.input_units,
                  output_units=full.output_units)
    return BalancedTruncation(plant=plant, full=full, hankel_sv=np.asarray(hsv[:ns]),
                              n_unstable=n_unstable, stability_tol=float(tol),
                              notes=tuple(notes))


def _natural_frequencies(A: np.ndarray) -> np.ndarray:
    lam = np.linalg.eigvals(A)
    return np.sort(np.abs(lam[lam.imag >= -1e-9 * max(1.0, np.max(np.abs(lam)))])) / (2 * np.pi)


def frequency_matches(reduced: Plant, full: Plant, *, reduced_hz: np.ndarray | None = None,
                      full_hz: np.ndarray | None = None) -> tuple[FrequencyMatch, ...]:
    """Each retained natural frequency |λ|/2π against a full-model one, one to one.

    Pairs are taken in order of their relative distance |f_r - f_f| / f_f, nearest
    first, and each full-model frequency (each plane's, at a repeated one) serves one
    reduced frequency only: a reduced model that skips modes then shows large errors
    instead of every retained frequency finding a near neighbour among the many
    full-model modes. The full-model frequencies left over are ``not_retained``'s.

    Parameters
    ----------
    reduced, full : Plant
        The reduced and the full plant.
    reduced_hz, full_hz : ndarray, optional
        Their natural frequencies [Hz] (``_natural_frequencies``), when already known.

    Returns
    -------
    tuple of FrequencyMatch
        In ascending order of the reduced frequencies.
    """
    fr = _natural_frequencies(reduced.A) if reduced_hz is None else reduced_hz
    ff = _natural_frequencies(full.A) if full_hz is None else full_hz
    if not fr.size or not ff.size:
        return ()
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.abs(fr[:, None] - ff[None, :]) / ff[None, :]
    rel[np.isnan(rel)] = 0.0                      # 0 Hz against 0 Hz
    pairs = np.dstack(np.unravel_index(np.argsort(rel, axis=None, kind="stable"),
                                       rel.shape))[0]
    partner = np.full(fr.size, -1)
    used = np.zeros(ff.size, dtype=bool)
    for i, j in pairs:
        if partner[i] < 0 and not used[j]:
            partner[i], used[j] = j, True
    out = []
    for f, j in zip(fr, partner):
        if j < 0:                                # more reduced than full frequencies
            j = int(np.argmin(np.abs(ff - f)))
        g = ff[j]
        err = 100.0 * (f - g) / g if g > 0 else (0.0 if f == 0 else float("inf"))
        out.append(FrequencyMatch(float(f), float(g), float(err)))
    return tuple(out)


def not_retained(matches: tuple[FrequencyMatch, ...], full: Plant, *,
                 full_hz: np.ndarray | None = None) -> tuple[float, ...]:
    """Full-model natural frequencies up to the highest retained one that no retained
    frequency is matched to (``frequency_matches``): the modes the reduction skipped.

    Parameters
    ----------
    matches : tuple of FrequencyMatch
        The retained frequencies' matches.
    full : Plant
        The full plant.
    full_hz : ndarray, optional
        Its natural frequencies [Hz], when already known.

    Returns
    -------
    tuple of float
        Frequencies [Hz], ascending; each plane's once at a repeated frequency.
    """
    if not matches:
        return ()
    ff = _natural_frequencies(full.A) if full_hz is None else full_hz
    top = max(m.reduced_hz for m in matches)
    left = list(ff[ff <= top])
    for m in matches:              # each match takes its full-model frequency (the nearest)
        if left:
            k = int(np.argmin(np.abs(np.asarray(left) - m.full_hz)))
            if abs(left[k] - m.full_hz) <= 1e-9 * max(m.full_hz, 1e-300):
                del left[k]
    return tuple(float(g) for g in left)


def hz_list(freqs, *, limit: int = 8) -> str:
    """Frequencies as text, a repeated one (two planes) once with its count.

    Parameters
    ----------
    freqs : sequence of float
        Frequencies [Hz], ascending.
    limit : int
        Distinct values shown; the rest as "...".

    Returns
    -------
    str
        E.g. ``"5484 (x2), 2.149e+04 (x2) Hz"``.
    """
    groups: list[list[float]] = []
    for f in freqs:
        if groups and abs(f - groups[-1][0]) <= 1e-6 * max(abs(f), 1e-300):
            groups[-1].append(f)
        else:
            groups.append([f])
    text = [f"{g[0]:.4g}" + (f" (x{len(g)})" if len(g) > 1 else "") for g in groups[:limit]]
    return ", ".join(text) + (", ..." if len(groups) > limit else "") + " Hz"


def frequency_grid(reduced: Plant, full: Plant, f_max: float, n: int = 400, *,
                   reduced_hz: np.ndarray | None = None,
                   full_hz: np.ndarray | None = None) -> np.ndarray:
    """Frequencies for response comparisons.

    Parameters
    ----------
    reduced, full : Plant
        The two plants compared.
    f_max : float
        Highest frequency [Hz].
    n : int
        Points of the logarithmic part.
    reduced_hz, full_hz : ndarray, optional
        Their natural frequencies [Hz], when already known.

    Returns
    -------
    ndarray
        A log grid from f_max/1e4 to f_max [Hz], plus both models' natural frequencies in
        range (where the peaks are), sorted.
    """
    ff = _natural_frequencies(full.A) if full_hz is None else full_hz
    fr = _natural_frequencies(reduced.A) if reduced_hz is None else reduced_hz
    f = np.concatenate([np.logspace(np.log10(f_max) - 4, np.log10(f_max), n), ff, fr])
    return np.unique(f[(f > 0) & (f <= f_max)])


def frequency_response(plant: Plant, f: np.ndarray) -> np.ndarray:
    """Input-to-sensor frequency response, shape (len(f), p, m).

    The state space is diagonally balanced (``scipy.linalg.matrix_balance``) and
    diagonalised once (``ambctl.signoff.freqresp.transfer``, the sign-off's evaluator):
    each frequency is then one product with the modal residues, O(n m p) instead of a
    Hessenberg solve. The modal form is used only when the backward error of its
    solutions of (jωI - A) X = B at a few check frequencies (some of the grid's, and the
    least damped poles') is below ``freqresp.MODAL_RTOL``; otherwise (a defective or
    nearly defective A) the response is Laub's method, SLICOT TB05AD (one Hessenberg
    reduction of A, then a Hessenberg solve per frequency), called directly so that the
    model stage does not import python-control. Balancing matters: unbalanced,
    python-control's evaluation of a stiff rotor model was found wrong by up to 50 % at a
    resonance of the Houlston example-2 model (1e-9 after balancing, against a direct
    solve of (jωI - A) x = B). At a frequency that TB05AD finds too near an eigenvalue of
    A the response is a direct solve (python-control's fallback), infinite if jωI - A is
    singular.

    Parameters
    ----------
    plant : Plant
        A plant with sensor outputs.
    f : (N,) ndarray
        Frequencies [Hz].

    Returns
    -------
    (N, p, m) ndarray of complex
        G(j 2π f) [V per input unit].

    References
    ----------
    .. [1] A. J. Laub, "Efficient multivariable frequency response computations", IEEE
       Trans. Automatic Control 26(2), 1981.
    """
    from .signoff.freqresp import transfer

    f = np.atleast_1d(np.asarray(f, dtype=float))
    check = f[np.unique(np.linspace(0, f.size - 1, min(f.size, 8)).astype(int))] \
        if f.size else None
    tr = transfer(plant.A, plant.B, plant.Cy, check_hz=check)
    if tr.method == "modal":
        return tr(f)
    return _hessenberg_response(plant, f)


def _hessenberg_response(plant: Plant, f: np.ndarray) -> np.ndarray:
    """``frequency_response`` by SLICOT TB05AD on the balanced Hessenberg form."""
    from slycot import tb05ad
    from slycot.exceptions import SlycotArithmeticError

    f = np.atleast_1d(np.asarray(f, dtype=float))
    _, (d, _) = sla.matrix_balance(plant.A, permute=False, separate=True)
    A, B, C = plant.A / d[:, None] * d[None, :], plant.B / d[:, None], plant.Cy * d[None, :]
    (n, m), p = B.shape, C.shape[0]
    H, Q = sla.hessenberg(A, calc_q=True)
    Bh, Ch = Q.T @ B, C @ Q
    out = np.empty((f.size, p, m), dtype=complex)
    for k, s in enumerate(2j * np.pi * f):
        try:
            out[k] = tb05ad(n, m, p, s, H, Bh, Ch, job="NH")[0]
        except SlycotArithmeticError:          # s too near an eigenvalue of A
            try:
                out[k] = Ch @ sla.solve(s * np.eye(n) - H, Bh)
            except sla.LinAlgError:
                out[k] = complex(np.inf, np.nan)
    return out


def max_singular_values(plant: Plant, f: np.ndarray) -> np.ndarray:
    """Largest singular value of the input-to-sensor frequency response at each f.

    Parameters
    ----------
    plant : Plant
        A plant with sensor outputs.
    f : (N,) ndarray
        Frequencies [Hz].

    Returns
    -------
    (N,) ndarray
        σ̄(G(j 2π f)) [V per input unit] (``frequency_response``).
    """
    return _sigma_of(frequency_response(plant, f))


def _sigma_of(G: np.ndarray) -> np.ndarray:
    """σ̄ at each frequency of a response (N, p, m); inf where it is not finite."""
    from .signoff.freqresp import sigma_max

    ok = np.isfinite(G).all(axis=(1, 2))
    out = np.full(G.shape[0], np.inf)      # infinite at an undamped pole
    if ok.any():
        out[ok] = sigma_max(G[ok])
    return out


def response_error(reduced: Plant, full: Plant, f_max: float) -> float | None:
    """Peak relative error of the input-to-sensor frequency response up to f_max.

    Parameters
    ----------
    reduced, full : Plant
        Plants with the same inputs and sensor outputs.
    f_max : float
        Highest frequency [Hz] (grid: ``frequency_grid``).

    Returns
    -------
    float or None
        max σ̄(G_full - G_red) / max σ̄(G_full) over the grid; None without sensors.
    """
    if full.Cy is None or reduced.Cy is None or not full.outputs or not full.inputs:
        return None
    f = frequency_grid(reduced, full, f_max)
    Gf, Gr = frequency_response(full, f), frequency_response(reduced, f)
    return relative_peak_error(Gf, Gr)


def relative_peak_error(Gf: np.ndarray, Gr: np.ndarray) -> float | None:
    """max σ̄(Gf - Gr) / max σ̄(Gf) over the frequencies where both are finite.

    An undamped mode's pole on the imaginary axis makes the response infinite at its
    frequency, which the grid (refined at the natural frequencies) can hit exactly on
    some BLAS kernels; the error is defined between such points.

    Parameters
    ----------
    Gf, Gr : (N, p, m) ndarray of complex
        The full and the reduced model's responses on one grid.

    Returns
    -------
    float or None
        The relative error; None when no frequency is finite or Gf is zero.
    """
    from .signoff.freqresp import sigma_max

    ok = np.isfinite(Gf).all(axis=(1, 2)) & np.isfinite(Gr).all(axis=(1, 2))
    if not ok.any():
        return None
    num = float(np.max(sigma_max(Gf[ok] - Gr[ok])))
    den = float(np.max(sigma_max(Gf[ok])))
    return float(num / den) if den > 0 else None


def reduce(model: RotorModel, *, method: str, masters=(), modes: int | None = None,
           order: int | None = None, error_up_to_hz: float | None = None,
           speed: float | None = None, errors: bool = True) -> ReducedModel:
    """Reduce a rotor model and measure the reduction's error.

    Parameters
    ----------
    model : RotorModel
        The full FE model.
    method : str
        ``guyan``, ``modal`` or ``balanced``.
    masters : sequence of Master
        Master DOFs (guyan).
    modes : int, optional
        Modes kept (modal).
    order : int, optional
        Reduced order (balanced).
    error_up_to_hz : float, optional
        f_max of the response error [Hz]; 1.5 × the highest retained natural frequency
        when omitted.
    speed : float, optional
        Spin speed [rad/s]; the design speed when omitted.
    errors : bool
        Measure the reduction's error: the full model's eigenvalues and its frequency
        response at each grid point (seconds for a few hundred states). False leaves
        ``frequencies`` empty and ``response_error`` None, for checks that need only the
        reduced plant (``ambctl validate``).

    Returns
    -------
    ReducedModel
    """
    if method not in METHODS:
        raise ValueError(f"unknown reduction {method!r}; valid: {', '.join(METHODS)}")
    hsv, n_unstable, proj, tol, notes = np.zeros(0), 0, None, float("nan"), []
    if method == "guyan":
        plant, proj, full = guyan(model, master_dofs(model, masters), speed=speed)
    elif method == "modal":
        plant, proj, full = modal(model, modes, speed=speed)
    else:
        bt = balanced(model, order, speed=speed)
        plant, full, hsv, n_unstable = bt.plant, bt.full, bt.hankel_sv, bt.n_unstable
        tol, notes = bt.stability_tol, list(bt.notes)
    common = dict(plant=plant, method=method, full=full, projection=proj, hankel_sv=hsv,
                  n_unstable=n_unstable, source=model, stability_tol=tol)
    if not errors:
        return ReducedModel(**common, frequencies=(), response_error=None,
                            response_error_up_to_hz=float(error_up_to_hz or np.nan),
                            notes=tuple(notes))
    # each model's eigenvalues and responses once: the error, its notes and the
    # reduction plot (report.reduction_plot_data) all use them
    fr, ff = _natural_frequencies(plant.A), _natural_frequencies(full.A)
    matches = frequency_matches(plant, full, reduced_hz=fr, full_hz=ff)
    skipped = not_retained(matches, full, full_hz=ff)
    f_max = error_up_to_hz or 1.5 * max((m.reduced_hz for m in matches), default=1.0)
    err = grid = sig_f = sig_r = None
    if full.Cy is not None and plant.Cy is not None and full.outputs and full.inputs:
        grid = frequency_grid(plant, full, f_max, reduced_hz=fr, full_hz=ff)
        Gf, Gr = frequency_response(full, grid), frequency_response(plant, grid)
        err = relative_peak_error(Gf, Gr)        # = response_error(plant, full, f_max)
        sig_f, sig_r = _sigma_of(Gf), _sigma_of(Gr)
    if skipped:
        notes.append(f"{len(skipped)} full-model natural frequencies below the highest "
                     f"retained one ({max(m.reduced_hz for m in matches):.4g} Hz) are not "
                     f"retained: {hz_list(skipped)}")
    if err is not None and err > RESPONSE_ERROR_NOTE:
        notes.append(f"the response error is {100 * err:.3g} % up to {f_max:g} Hz, above "
                     f"{100 * RESPONSE_ERROR_NOTE:g} %: the reduced model misses part of the "
                     f"input-to-sensor response in that range")
    return ReducedModel(**common, frequencies=matches, response_error=err,
                        response_error_up_to_hz=float(f_max), not_retained_hz=skipped,
                        notes=tuple(notes), error_grid_hz=grid, sigma_full=sig_f,
                        sigma_reduced=sig_r)
