"""The poles of a closed loop as modes of the rotor: frequency, damping ratio, logarithmic
decrement, whirl, and the station where the plant part of the eigenvector is largest.

A closed loop's state holds the rotor's plant state x = [q; q'] (from ``offset`` on: after
the controller's states in ``loop.close``, first in ``discretise.sampled_loop``) beside
the controller's and the delay's states. Each eigenpair (λ, v) is read on the plant part
q = v[offset : offset + ndof] of its eigenvector.

Continuous loops: s = λ. Sampled loops: λ = z, and z = exp(sT) fixes s only up to a
multiple of 2πj/T; the principal value ln z / T (``discretise.z_damping``) is the alias
of any mode above the Nyquist frequency. The branch s = (ln z + 2πjk)/T taken here is
the one nearest the mode's own rate on the plant states: at the samples the plant part
is x = [q; q'], and for a mode of the rotor q' = s q, so

    s_est = q^H M q' / q^H M q,    k = round((Im s_est - Im(ln z)/T) T / 2π),

M the rotor's mass matrix (the estimate need only be within half the sample rate of the
true s). The branch is taken only where s_est lies within a quarter of the branch
spacing (π/2T) of it; elsewhere (a pole of the controller whose plant part does not
move at its rate) the principal value stays. The real part ln|z|/T is the same on every branch: the damping ratio and the
log decrement are the mode's at its own frequency, not its alias's (whose damping ratio
is scaled by f/f_alias). A pole whose plant part is zero keeps the principal branch;
z = 0 (a delay sample's deadbeat state) is no mode and is left out.

One pole of each conjugate pair is kept (Im s >= 0 after the branch). A pole is a real
(non-oscillating) root by the open-loop rule of ``model.modes`` (|Im s| <= 1e-9 max|s|,
or |ζ| >= 0.99). Whirl as for the open loop (``model.modes.whirl_index``), ``planar`` for
a planar model, for |h| < 0.05, and for a repeated pole (its eigenvectors are any basis
of a two-dimensional space, e.g. a standstill x-y pair). The station is the node whose
translation sqrt(|X|² + |Y|²) is largest in q; its place, a bearing, actuator or sensor
at that node.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .types import _freeze

#: DOF names of a rotor's plant states
_DOF = re.compile(r"^n\d+\.(x|y|tx|ty)$")

#: a real root's text names its turning frequency only above |Im s| = this × |s|
#: (``model.modes``' rule for a real root, on the pole's own modulus)
REAL_ROOT_IMAG = 1e-9


@dataclass(frozen=True)
class RotorStates:
    """Where a rotor's DOFs sit in a plant's state x = [q; q'].

    Parameters
    ----------
    dofs : tuple of str
        The ndof DOF names ``n<node>.<x|y|tx|ty>`` of q.
    positions : (ndof,) ndarray
        Each DOF's node position [m].
    mass : (ndof, ndof) ndarray
        The mass matrix [kg] (weighs shapes: MAC, the sampled branch estimate).
    places : tuple of (float, str)
        Named positions [m]: ``bearing <name>``, ``actuator <name>``, ``sensor <name>``.
    """

    dofs: tuple[str, ...]
    positions: np.ndarray
    mass: np.ndarray
    places: tuple[tuple[float, str], ...] = ()

    def __post_init__(self):
        _freeze(self)

    @property
    def n_dofs(self) -> int:
        return len(self.dofs)

    @property
    def planar(self) -> bool:
        """No y DOFs (a planar model)."""
        return not any(d.endswith(".y") for d in self.dofs)

    @cached_property
    def pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """The x and y indices of each node (``model.modes.xy_pairs``)."""
        from .model.modes import xy_pairs

        return xy_pairs(self.dofs)


def places(model) -> tuple[tuple[float, str], ...]:
    """The named positions of a rotor model: its bearings, actuators and sensors.

    Parameters
    ----------
    model : RotorModel
        The FE model (its input and output names and positions).

    Returns
    -------
    tuple of (float, str)
        (position [m], ``bearing <name>`` / ``actuator <name>`` / ``sensor <name>``), each
        device once, in model order.
    """
    from .signals import device

    out: list[tuple[float, str]] = []
    named = [(n, at, "bearing" if n.startswith("i_") else "actuator")
             for n, at in zip(model.inputs, model.input_positions if
                              model.input_positions is not None else ())]
    named += [(n, at, "sensor") for n, at in zip(model.outputs, model.output_positions if
                                                  model.output_positions is not None
                                                  else ())]
    for name, at, what in named:
        entry = (float(at), f"{what} {device(name, model.planar)[0]}")
        if entry not in out:
            out.append(entry)
    return tuple(out)


def rotor_states(plant, model=None) -> RotorStates | None:
    """The rotor DOFs of a plant x = [q; q'], or None when its states are not a rotor's.

    Parameters
    ----------
    plant : Plant
        A rotor's plant (``model.rotor.rotor_plant``, a reduction's ``full``).
    model : RotorModel, optional
        The FE model, for the names of the places (``places``).

    Returns
    -------
    RotorStates or None
        None for a plant without a second-order form, node positions or DOF names (an
        explicit, modal or balanced plant).
    """
    if plant.M is None or plant.state_positions is None:
        return None
    nd = plant.M.shape[0]
    dofs = tuple(plant.states[:nd])
    if plant.n_states != 2 * nd or not all(_DOF.match(d) for d in dofs):
        return None
    return RotorStates(dofs=dofs, positions=np.asarray(plant.state_positions[:nd], float),
                       mass=np.asarray(plant.M, float),
                       places=places(model) if model is not None else ())


@dataclass(frozen=True)
class LoopPole:
    """One closed-loop pole read as a mode of the rotor.

    Parameters
    ----------
    eigenvalue : complex
        s [rad/s] (Im s >= 0; for a sampled loop on the branch of the mode's own
        frequency, see the module docstring).
    z : complex or None
        The sampled loop's pole z (None for a continuous loop).
    frequency_hz : float
        Damped natural frequency Im s / 2π [Hz].
    damping_ratio : float
        ζ = -Re s / |s| [-] (negative: unstable).
    log_decrement : float
        δ = 2π ζ / sqrt(1 - ζ²) = -2π Re s / Im s [-], the amplitude's log ratio over one
        period; NaN for a real root.
    oscillating : bool
        False for a real (non-oscillating) root.
    whirl : str or None
        ``forward``, ``backward`` or ``planar``; None without rotor states.
    whirl_index : float
        h in [-1, 1] (``model.modes.whirl_index``).
    station_m : float or None
        Position [m] of the node with the largest translation in the plant part.
    place : str or None
        The bearing, actuator or sensor at that node (``places``), if any.
    shape : (ndof,) ndarray of complex
        The plant part q, largest entry 1 (empty without rotor states).
    """

    eigenvalue: complex
    z: complex | None
    frequency_hz: float
    damping_ratio: float
    log_decrement: float
    oscillating: bool
    whirl: str | None
    whirl_index: float
    station_m: float | None
    place: str | None
    shape: np.ndarray

    def __post_init__(self):
        _freeze(self)

    @property
    def natural_frequency_hz(self) -> float:
        """|s| / 2π [Hz] (the undamped natural frequency of the pole)."""
        return abs(self.eigenvalue) / (2 * math.pi)

    def text(self) -> str:
        """The pole in words: which mode, its damping, where it is largest."""
        s = self.eigenvalue
        if self.oscillating:
            whirl = f" {self.whirl}-whirl" if self.whirl in ("forward", "backward") else (
                f" {self.whirl}" if self.whirl else "")
            out = f"the {self.frequency_hz:.5g} Hz{whirl} mode (ζ = {self.damping_ratio:.4g})"
        else:
            out = (f"a real root (Re s = {s.real:+.4g} 1/s"
                   # an overdamped pair turns; a real root's Im s at rounding does not
                   # (the half-size complex problem of an isotropic loop leaves ~1e-13 |s|)
                   + (f", turning at {self.frequency_hz:.3g} Hz"
                      if s.imag > REAL_ROOT_IMAG * abs(s) else "")
                   + ")")
        if self.station_m is not None:
            out += f", largest at {self.station_m:.4g} m"
            if self.place:
                out += f" ({self.place})"
        return out


@dataclass(frozen=True)
class LoopSpectrum:
    """Every pole of a closed loop, one of each conjugate pair, with its plant part.

    Parameters
    ----------
    s : (N,) ndarray of complex
        Poles s [rad/s], Im s >= 0 (sampled: on the mode's own branch).
    z : (N,) ndarray of complex or None
        The sampled loop's poles z (None for a continuous loop).
    damping : (N,) ndarray
        ζ = -Re s / |s| [-].
    real : (N,) ndarray of bool
        Real (non-oscillating) roots.
    repeated : (N,) ndarray of bool
        Poles with another within 1e-6 of their modulus (their whirl is ``planar``).
    shapes : (ndof, N) ndarray of complex
        The plant part q of each eigenvector (ndof = 0 without rotor states).
    stable : bool
        Every pole inside the stability region: ``linalg.is_stable`` of all eigenvalues
        (continuous), |z| < 1 for all (sampled).
    margin : float
        The largest Re s [1/s] (sampled: ln max|z| / T).
    dt : float or None
        Sample time [s]; None for a continuous loop.
    """

    s: np.ndarray
    z: np.ndarray | None
    damping: np.ndarray
    real: np.ndarray
    repeated: np.ndarray
    shapes: np.ndarray
    stable: bool
    margin: float
    dt: float | None

    def __post_init__(self):
        _freeze(self)

    @property
    def oscillating(self) -> np.ndarray:
        """Indices of the oscillating poles, by ascending frequency."""
        idx = np.nonzero(~self.real)[0]
        return idx[np.argsort(self.s[idx].imag, kind="stable")]

    @property
    def least_damped(self) -> int:
        """Index of the pole with the least damping ratio."""
        return int(np.argmin(self.damping))

    @property
    def most_unstable(self) -> int:
        """Index of the pole with the largest real part."""
        return int(np.argmax(self.s.real))

    @property
    def unstable(self) -> np.ndarray:
        """Indices of the poles outside the stability region, most unstable first."""
        bad = self.s.real > 0 if self.z is None else np.abs(self.z) >= 1.0
        idx = np.nonzero(bad)[0]
        return idx[np.argsort(-self.s[idx].real, kind="stable")]

    def pole(self, i: int, states: RotorStates | None) -> LoopPole:
        """The pole ``i`` read as a mode (whirl, station, shape).

        Parameters
        ----------
        i : int
            Its index.
        states : RotorStates or None
            The rotor's DOFs (as given to ``spectrum``); None: no whirl or station.

        Returns
        -------
        LoopPole
        """
        from .model.modes import whirl_index, whirl_label

        s = complex(self.s[i])
        zeta = float(self.damping[i])
        osc = not bool(self.real[i])
        logdec = (2 * math.pi * zeta / math.sqrt(1 - zeta ** 2)
                  if osc and abs(zeta) < 1 else float("nan"))
        whirl, h, station, place, shape = None, 0.0, None, None, np.zeros(0, complex)
        if states is not None and self.shapes.shape[0]:
            q = np.asarray(self.shapes[:, i])
            big = int(np.argmax(np.abs(q)))
            shape = q / q[big] if q[big] != 0 else q
            pairs = states.pairs
            h = whirl_index(shape, pairs) if not states.planar else 0.0
            whirl = whirl_label(h, planar=states.planar or bool(self.repeated[i]))
            station, place = _station(states, shape, pairs)
        return LoopPole(eigenvalue=s, z=None if self.z is None else complex(self.z[i]),
                        frequency_hz=s.imag / (2 * math.pi), damping_ratio=zeta,
                        log_decrement=logdec, oscillating=osc, whirl=whirl,
                        whirl_index=float(h), station_m=station, place=place, shape=shape)


def _station(states: RotorStates, q: np.ndarray, pairs) -> tuple[float | None, str | None]:
    """The node with the largest translation, and the place there."""
    from .model.rotor import NODE_TOLERANCE

    if states.planar:
        ix = np.array([k for k, d in enumerate(states.dofs) if d.endswith(".x")], int)
        amp = np.abs(q[ix]) if ix.size else np.zeros(0)
    else:
        ix = pairs[0]
        amp = np.sqrt(np.abs(q[pairs[0]]) ** 2 + np.abs(q[pairs[1]]) ** 2)
    if not amp.size or not np.any(amp > 0):
        return None, None
    at = float(states.positions[ix[int(np.argmax(amp))]])
    named = [name for pos, name in states.places if abs(pos - at) <= NODE_TOLERANCE]
    return at, (", ".join(named) or None)


#: a loop is split into its forward and backward halves (``isotropic_eig``) when its
#: matrix commutes with the quarter turn J to within this, relative to ‖A‖_F
ISOTROPY_TOL = 1e-11


@dataclass(frozen=True)
class QuarterTurn:
    """The quarter turn J about the shaft on a loop's state, and the +j eigenspace of J.

    On the plant part x = [q; q'] J maps each node's x to y and y to -x (tx to ty, ty to
    -tx); on the other states (controller, delay) it is J_k. A loop matrix that commutes
    with J (an isotropic rotor and controller) leaves V = {v: J v = j v} invariant: with
    the orthonormal basis U of V (plant part (e_a - j e_b)/√2), C = U^H A U holds half the
    spectrum and its conjugate the other half (complex coordinates x + j y of an
    isotropic rotor, forward and backward whirl apart: e.g. G. Genta, *Dynamics of
    Rotating Systems*, Springer 2005, ch. 4).

    Parameters
    ----------
    a, b : (h,) ndarray of int
        The loop states paired by J (J e_a = e_b, J e_b = -e_a): x with y, tx with ty.
    k : (nk,) ndarray of int
        The other states.
    Jk : (nk, nk) ndarray
        J on them (J_k² = -I).
    Uk : (nk, nk/2) ndarray of complex
        An orthonormal basis of their +j eigenspace.
    """

    a: np.ndarray
    b: np.ndarray
    k: np.ndarray
    Jk: np.ndarray
    Uk: np.ndarray

    def __post_init__(self):
        _freeze(self)

    @property
    def half(self) -> int:
        """The half problem's size."""
        return self.a.size + self.Uk.shape[1]

    def _index(self, idx: np.ndarray):
        """A slice for an evenly spaced index array (a view, no copy), else the array."""
        if idx.size > 1:
            step = int(idx[1] - idx[0])
            if step > 0 and np.array_equal(idx, idx[0] + step * np.arange(idx.size)):
                return slice(int(idx[0]), int(idx[-1]) + 1, step)
        return idx

    def _blocks(self, A: np.ndarray):
        """The blocks A_rc of A (..., N, N), r, c in (a, b, k)."""
        ids = {"a": self._index(self.a), "b": self._index(self.b), "k": self.k}
        return lambda r, c: A[..., ids[r], :][..., :, ids[c]]

    def commutator(self, A: np.ndarray) -> np.ndarray:
        """‖A J - J A‖_F / ‖A‖_F of A (..., N, N), per matrix."""
        A = np.asarray(A)
        blk = self._blocks(A)

        def sq(X):
            return np.sum(X * X if np.isrealobj(X) else np.abs(X) ** 2, axis=(-2, -1))
        # on the plant: (AJ - JA)_aa = A_ab + A_ba = -(AJ - JA)_bb, _ab = A_bb - A_aa = _ba
        out = 2 * sq(blk("a", "b") + blk("b", "a")) + 2 * sq(blk("b", "b") - blk("a", "a"))
        if self.k.size:
            Jk = self.Jk
            out = out + sq(blk("a", "k") @ Jk + blk("b", "k")) \
                + sq(blk("b", "k") @ Jk - blk("a", "k")) \
                + sq(blk("k", "b") - Jk @ blk("k", "a")) \
                + sq(-blk("k", "a") - Jk @ blk("k", "b")) \
                + sq(blk("k", "k") @ Jk - Jk @ blk("k", "k"))
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.sqrt(out) / np.sqrt(sq(A))

    def compress(self, A: np.ndarray) -> np.ndarray:
        """C = U^H A U (..., N/2, N/2), complex: A on the +j eigenspace."""
        A = np.asarray(A)
        blk, ha, Uk = self._blocks(A), self.a.size, self.Uk
        C = np.empty(A.shape[:-2] + (self.half, self.half), complex)
        C[..., :ha, :ha] = 0.5 * (blk("a", "a") + blk("b", "b")) \
            + 0.5j * (blk("b", "a") - blk("a", "b"))
        if self.k.size:
            h = 1.0 / math.sqrt(2.0)
            C[..., :ha, ha:] = h * (blk("a", "k") + 1j * blk("b", "k")) @ Uk
            C[..., ha:, :ha] = Uk.conj().T @ (h * (blk("k", "a") - 1j * blk("k", "b")))
            C[..., ha:, ha:] = Uk.conj().T @ blk("k", "k") @ Uk
        return C

    def expm(self, M: np.ndarray) -> np.ndarray:
        """exp(M) of real matrices M (..., N, N) that commute with J, from the complex
        exponentials of their halves: exp(M) = 2 Re(U exp(C) R), R = U^H (I - jJ)/2 the
        coordinates on V along the -j eigenspace (exp(M) commutes with J, and
        exp(M) = U e^C R + its conjugate on V and its conjugate space)."""
        import scipy.linalg as sla

        M = np.asarray(M, dtype=float)
        E = sla.expm(self.compress(M))          # (..., h, h) complex
        a, b, k, Uk, Jk = self._index(self.a), self._index(self.b), self.k, self.Uk, self.Jk
        ha, h = self.a.size, 1.0 / math.sqrt(2.0)
        # rows: Y = U E (plant rows a: E/√2, b: -j E/√2; extra rows Uk E)
        # columns: Y R (plant columns a: Y/√2, b: j Y/√2; extra columns Y Uk^H (I-jJk)/2)
        N = M.shape[-1]
        out = np.empty(M.shape[:-2] + (N, N))
        top, low = E[..., :ha, :], E[..., ha:, :]
        Rk = Uk.conj().T @ (np.eye(k.size) - 1j * Jk) / 2 if k.size else None
        for rows, Y in ((a, top * h), (b, -1j * h * top)) + (
                ((k, Uk @ low),) if k.size else ()):
            blockrow = out[..., rows, :]
            blockrow[..., :, a] = 2 * (Y[..., :, :ha] * h).real
            blockrow[..., :, b] = 2 * (1j * h * Y[..., :, :ha]).real
            if k.size:
                blockrow[..., :, k] = 2 * (Y[..., :, ha:] @ Rk).real
            out[..., rows, :] = blockrow
        return out

    def restrict(self, g: np.ndarray) -> np.ndarray:
        """U^H g of vectors g (..., N): the +j component's coordinates (J-projection
        (I - jJ)/2 first, so that the -j component drops out when J is not orthogonal)."""
        a, b, k, h = self.a, self.b, self.k, 1.0 / math.sqrt(2.0)
        out = np.empty(g.shape[:-1] + (self.half,), complex)
        Jg = np.empty_like(g, dtype=complex)
        Jg[..., a], Jg[..., b] = -g[..., b], g[..., a]
        if k.size:
            Jg[..., k] = g[..., k] @ self.Jk.T
        gp = (g - 1j * Jg) / 2
        out[..., :a.size] = (gp[..., a] + 1j * gp[..., b]) * h
        if k.size:
            out[..., a.size:] = gp[..., k] @ self.Uk.conj()
        return out

    def expand(self, W: np.ndarray) -> np.ndarray:
        """U W: vectors of the +j eigenspace (N, ...) from their coordinates (N/2, ...)."""
        a, b, k, h = self.a, self.b, self.k, 1.0 / math.sqrt(2.0)
        V = np.empty((a.size + b.size + k.size,) + W.shape[1:], complex)
        V[a] = W[:a.size] * h
        V[b] = -1j * W[:a.size] * h
        if k.size:
            V[k] = np.tensordot(self.Uk, W[a.size:], axes=1)
        return V


def quarter_turn(A: np.ndarray, dofs, *, offset: int) -> QuarterTurn | None:
    """The quarter turn J with which a loop matrix commutes, or None.

    Parameters
    ----------
    A : (N, N) ndarray
        The loop matrix, plant state x = [q; q'] from ``offset`` on.
    dofs : sequence of str
        The names of q (``n<node>.<x|y|tx|ty>``).
    offset : int
        Index of x in the loop's state.

    Returns
    -------
    QuarterTurn or None
        None when a DOF has no partner, the other states have no J_k (solved in the
        least-squares sense from A_pk A_kk^i J_k = J_p A_pk A_kk^i, i < n_k, which J_k
        must satisfy), or ‖A J - J A‖_F > ``ISOTROPY_TOL`` ‖A‖_F.
    """
    A = np.asarray(A, dtype=float)
    N, nd = A.shape[0], len(dofs)
    index = {d: i for i, d in enumerate(dofs)}
    a_q, b_q = [], []
    for d, i in index.items():
        node, _, what = d.partition(".")
        if what in ("x", "tx"):
            j = index.get(f"{node}.{'y' if what == 'x' else 'ty'}")
            if j is None:
                return None
            a_q.append(i)
            b_q.append(j)
    if 2 * len(a_q) != nd or N < offset + 2 * nd:
        return None
    a_q, b_q = np.array(a_q, int), np.array(b_q, int)
    ar, br = np.concatenate([a_q, nd + a_q]), np.concatenate([b_q, nd + b_q])
    k = np.r_[0:offset, offset + 2 * nd:N].astype(int)
    nk = k.size
    norm = float(np.linalg.norm(A))
    if nk % 2 or not (np.isfinite(norm) and norm > 0):
        return None
    Jk, Uk = np.zeros((0, 0)), np.zeros((0, 0), complex)
    if nk:
        X, Akk = A[offset:offset + 2 * nd][:, k], A[np.ix_(k, k)]
        lhs, rhs = [], []
        for _ in range(nk):
            s = float(np.linalg.norm(X))
            if not (np.isfinite(s) and s > 0):
                break
            X = X / s
            JX = np.empty_like(X)
            JX[ar], JX[br] = -X[br], X[ar]
            lhs.append(X)
            rhs.append(JX)
            X = X @ Akk
        if not lhs:
            return None
        Jk, _, rank, _ = np.linalg.lstsq(np.vstack(lhs), np.vstack(rhs), rcond=None)
        size = max(1.0, float(np.linalg.norm(Jk)) ** 2)
        if rank < nk or not np.linalg.norm(Jk @ Jk + np.eye(nk)) <= 1e-9 * size:
            return None
        Uk = np.linalg.svd(np.eye(nk) - 1j * Jk)[0][:, :nk // 2]
    turn = QuarterTurn(a=offset + ar, b=offset + br, k=k, Jk=Jk, Uk=Uk)
    return turn if turn.commutator(A) <= ISOTROPY_TOL else None


def isotropic_eig(A: np.ndarray, states: RotorStates | None, *,
                  offset: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The eigenvalues and eigenvectors of an isotropic loop from the problem of half its
    size (``QuarterTurn``), or None when the loop is not isotropic.

    Parameters
    ----------
    A : (N, N) ndarray
        The loop matrix, continuous [1/s] or per sample.
    states : RotorStates or None
        The rotor's DOFs in the plant part (None or planar: not split).
    offset : int
        Index of the plant state x = [q; q'] in the loop's state.

    Returns
    -------
    tuple of (N,) ndarray and (N, N) ndarray, or None
        (λ, V) as ``numpy.linalg.eig`` returns them, in another order: the half
        problem's eigenpairs (λ, U w), then their conjugates; an eigenvalue with
        |Im λ| <= 16 eps max|λ| is made exactly real, as the real ``geev`` returns it.
        None when A does not commute with J (``quarter_turn``).
    """
    if states is None or states.planar:
        return None
    turn = quarter_turn(A, states.dofs, offset=offset)
    return None if turn is None else _split_eig(A, turn)


def _split_eig(A: np.ndarray, turn: QuarterTurn, path=None,
               at: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``isotropic_eig`` on a quarter turn with which A commutes (the half problem's
    eigen-decomposition from ``path``, an ``eigen_path.EigenPath``, at ``at`` if given)."""
    C = turn.compress(np.asarray(A, dtype=float))
    lam, W = np.linalg.eig(C) if path is None else path.eig(C, at)
    V = turn.expand(W)
    scale = float(np.abs(lam).max()) if lam.size else 0.0
    real = np.abs(lam.imag) <= 16 * np.finfo(float).eps * scale
    lam[real] = lam[real].real
    return np.concatenate([lam, lam.conj()]), np.hstack([V, V.conj()])


def split_eigvals(A: np.ndarray, turn: QuarterTurn) -> np.ndarray:
    """The eigenvalues of a loop that commutes with a quarter turn, from the problem of
    half its size, without eigenvectors.

    The half problem is C = U^H A U (``QuarterTurn.compress``); A's eigenvalues are C's
    and their conjugates. When the two planes are uncoupled as well (an isotropic rotor
    at standstill under a controller that does not couple x and y), C is real up to
    rounding: where ‖D⁻¹ (Im C) D‖_F <= N eps ‖D⁻¹ (Re C) D‖_F, D the diagonal scaling
    that balances Re C (``scipy.linalg.matrix_balance``, as the eigenvalue solver does:
    the bound is the order of the solver's own backward error there), Re C is solved as a
    real problem (about a quarter of the complex one's work), and each of its eigenvalues
    is A's twice (once per plane).

    Parameters
    ----------
    A : (N, N) ndarray
        The loop matrix, continuous [1/s] or per sample; it must commute with ``turn``
        (``quarter_turn`` checked it).
    turn : QuarterTurn
        The quarter turn.

    Returns
    -------
    (N,) ndarray of complex
        The eigenvalues, in no particular order (the half problem's, then their
        conjugates, or Re C's twice).
    """
    import scipy.linalg as sla

    A = np.asarray(A, dtype=float)
    C = turn.compress(A)
    R = np.ascontiguousarray(C.real)
    if R.size:
        # on the diagonal scaling D the solver balances Re C with (a similarity): the
        # imaginary part must be below its backward error there, entry by entry
        Rb, d = sla.matrix_balance(R, permute=False, separate=True)
        d = d[0]
        Ib = C.imag * (d[None, :] / d[:, None])
        if float(np.linalg.norm(Ib)) <= A.shape[0] * np.finfo(float).eps * float(
                np.linalg.norm(Rb)):
            lam = np.linalg.eigvals(R).astype(complex)
            return np.concatenate([lam, lam])
    lam = np.linalg.eigvals(C)
    return np.concatenate([lam, lam.conj()])


def spectrum(A: np.ndarray, states: RotorStates | None, *, offset: int,
             dt: float | None = None, isotropic: bool = False,
             turn: QuarterTurn | None = None, path=None,
             at: float = 0.0) -> LoopSpectrum:
    """The poles of a closed loop with the plant parts of their eigenvectors.

    Parameters
    ----------
    A : (nz, nz) ndarray
        Closed-loop state matrix: continuous [1/s], or per sample (``dt`` given).
    states : RotorStates or None
        The rotor's DOFs in the plant part; None: no shapes (and the principal branch).
    offset : int
        Index of the plant state x = [q; q'] in the loop's state (the controller's
        order for ``loop.close``, 0 for ``discretise.sampled_loop``).
    dt : float, optional
        Sample time T [s] of a sampled loop; None for a continuous one.
    isotropic : bool
        Try the half-size problem of an isotropic loop first (``isotropic_eig``; the
        full ``numpy.linalg.eig`` when the loop is not isotropic). The poles are the
        same to rounding; the eigenvectors of a repeated pole are another basis of its
        eigenspace.
    turn : QuarterTurn, optional
        With ``isotropic``: the quarter turn of an earlier loop of the same design (at
        another speed), tried first (its commutator checked on A; ``quarter_turn``
        solved anew when it does not hold).
    path : EigenPath, optional
        With ``isotropic``: the half problem's eigen-decomposition followed from the
        earlier loops of the same design (``eigen_path``: Newton's iteration from their
        eigenvectors, ``numpy.linalg.eig`` where it does not converge); the same poles
        and vectors to rounding.
    at : float
        The loop's parameter on ``path`` (its speed [rad/s]).

    Returns
    -------
    LoopSpectrum
        One pole of each conjugate pair (z = 0 left out), see the module docstring.
    """
    from .linalg import is_stable
    from .model.modes import _REPEATED, _is_real_root

    A = np.asarray(A, dtype=float)
    split = None
    if isotropic and states is not None and not states.planar:
        if turn is None or not turn.commutator(A) <= ISOTROPY_TOL:
            turn = quarter_turn(A, states.dofs, offset=offset)
        split = None if turn is None else _split_eig(A, turn, path, at)
    lam, V = split if split is not None else (
        np.linalg.eig(A) if states is not None else (np.linalg.eigvals(A), None))
    stable = (is_stable(lam) if dt is None
              else bool(lam.size == 0 or np.abs(lam).max() < 1.0))
    keep = lam.imag >= 0
    if dt is not None:
        keep &= lam != 0
    lam = lam[keep]
    nd = states.n_dofs if states is not None else 0
    Q = V[offset:offset + nd][:, keep] if V is not None else np.zeros((0, lam.size), complex)
    if dt is None:
        s = lam.astype(complex)
    else:
        s = np.log(lam.astype(complex)) / dt
        if V is not None and nd:
            P = V[offset + nd:offset + 2 * nd][:, keep]
            MQ = states.mass @ Q
            num = np.einsum("ij,ij->j", MQ.conj(), P)
            den = np.real(np.einsum("ij,ij->j", Q.conj(), MQ))
            with np.errstate(divide="ignore", invalid="ignore"):
                est = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)
            k = np.where(np.isfinite(est), np.round((est.imag - s.imag) * dt / (2 * np.pi)),
                         0.0)
            # a branch only where the estimate is near it (a plant part that moves at
            # the pole's rate); else (a controller's pole, a plant part at rounding
            # level) the principal value
            near = np.abs(est - (s + 2j * np.pi * k / dt)) < np.pi / (2 * dt)
            s = s + 2j * np.pi * np.where(near, k, 0.0) / dt
        flip = s.imag < 0
        s[flip] = s[flip].conj()
        Q[:, flip] = Q[:, flip].conj()
    mag = np.abs(s)
    damping = np.where(mag > 0, -s.real / np.where(mag > 0, mag, 1.0), 0.0)
    scale = max(1.0, float(mag.max())) if mag.size else 1.0
    real = _is_real_root(s, 1e-9 * scale)
    near = np.abs(s[:, None] - s[None, :]) <= _REPEATED * np.maximum(mag, 1.0)[:, None]
    repeated = near.sum(axis=1) > 1
    margin = float(s.real.max()) if s.size else -math.inf
    return LoopSpectrum(s=s, z=None if dt is None else lam, damping=damping, real=real,
                        repeated=repeated, shapes=Q, stable=stable, margin=margin, dt=dt)


def instability_text(spec: LoopSpectrum, states: RotorStates | None) -> str:
    """Which mode makes a loop unstable, in words (empty for a stable loop).

    Parameters
    ----------
    spec : LoopSpectrum
        The loop's poles (``spectrum``).
    states : RotorStates or None
        The rotor's DOFs, as given to ``spectrum``.

    Returns
    -------
    str
        ``unstable: <the most unstable pole>`` (``LoopPole.text``), with the number of
        further unstable ones (a conjugate pair counted once); empty when the loop is
        stable.
    """
    if spec.stable:
        return ""
    bad = spec.unstable
    i = int(bad[0]) if bad.size else spec.most_unstable
    text = f"unstable: {spec.pole(i, states).text()}"
    if bad.size > 1:
        text += f" (and {bad.size - 1} more unstable mode{'s' if bad.size > 2 else ''})"
    return text
