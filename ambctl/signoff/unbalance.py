"""The steady-state unbalance response over speed: every design's closed loop on the full
rotor model, at every speed of ``analysis.unbalance``, forced by its unbalances.

An unbalance m e at a node, at the angle φ from the rotor's 0 mark (+x at t = 0), turning
with the spin Ω (from +x to +y, ``model/elements.py``) pushes the node with m e Ω²
[cos(Ωt + φ), sin(Ωt + φ)] (a planar rotor: the x part), as the ``unbalance`` scenario
does (``simulate/scenarios.py``). All unbalances turn together, so the force is
Re(f̂ e^{jΩt}) with the one complex vector f̂ = Ω² Σ m e e^{jφ} (b_x - j b_y), b the unit
vectors of the node's DOFs: y lags x by 90° (forward whirl). Each signal's steady state
is Re(ẑ e^{jΩt}); ``phase_deg`` is the angle of ẑ, i.e. z(t) = |ẑ| cos(Ωt + phase). An
unbalance at φ = 0 gives the force on x the phase 0; a response lags it, by 90° at a
lightly damped resonance (phase -90°). Phases are unwrapped along the speed, and taken
from ẑ/Ω² (the response per unit Ω²), so that they are defined at Ω = 0 too.

The continuous loop (no ``discretise:``)
----------------------------------------
The plant at speed Ω is M q'' + (C + ΩG) q' + K q = F u + f (``model/rotor.py``), the
controller xk' = Ak xk + Bk e, u = Ck xk + Dk e, reading e = M_e x = Mq q + Mv q' (-Cy for
output feedback, the projection x_r = P x for state feedback: ``loop.measurement``).
With q = Re(q̂ e^{st}), s = jΩ, the loop's steady state solves the closed loop's dynamic
stiffness, one linear system of the DOFs and the controller's states:

    [ s²M + s(C + ΩG) + K - F Dk (Mq + s Mv)   -F Ck   ] [q̂ ]   [f̂]
    [ -Bk (Mq + s Mv)                          sI - Ak ] [x̂k] = [0 ],

singular only at the closed loop's poles (its determinant is det M det(sI - A_cl)). This
is the state-space solve (sI - A_cl)⁻¹ b with the velocities eliminated: half the size,
an eighth of the work. The matrix depends on Ω through the gyroscopic term, so each
speed needs its own factorisation (one O(n³) solve per speed). A transform made once
would not pay: A_cl(Ω) = A_0 + Ω A_1 is affine in Ω, so (jΩ - A_cl) = Ω (jI - A_1) - A_0
has one generalised Schur form (complex QZ) for all speeds and O(n²) per speed after,
but the QZ of the 2n-state pencil (Houlston example 2: 0.4-0.9 s) costs more than 200
of these half-size solves (0.1-0.3 s). A loop without gyroscopic terms (planar, or
G = 0) is the same at every speed: it is evaluated from one eigendecomposition of its
balanced state matrix, O(n) per speed and output, when that agrees with direct solves
(``_modal_solves``), else by the solves.

The sampled loop (``discretise:``)
----------------------------------
The DSP samples e[k] = M_e x(kT) and holds u[k] over [kT, (k+1)T) after its delay
(``DiscreteController.with_delay()``: Ak, Bk, Ck, Dk per sample). The force is the
exosystem w' = S w, S = [[0, -Ω], [Ω, 0]], w = [cos Ωt, sin Ωt], entering x' = A x + B u +
E w, E = [0; M⁻¹ [Re f̂, -Im f̂]]; over one sample the plant and the exosystem are exact
together (one matrix exponential of [[A, B, E], [0, 0, 0], [0, 0, S]] T, balanced as
``zoh_plant``):

    x[k+1] = Φ x[k] + Γ u[k] + Γ_w w[k],   w[k+1] = Φ_w w[k],   Φ_w = e^{ST}.

With ξ = [x; xk] the loop is ξ[k+1] = A_cl ξ[k] + [Γ_w; 0] w[k]. Its periodic steady state
is ξ[k] = X w[k], and X Φ_w = A_cl X + [Γ_w; 0] (a discrete Sylvester equation). Φ_w has
the eigenvector v = [1, -j] with eigenvalue z = e^{jΩT}, and w[k] = Re(v z^k), so
ξ[k] = Re(X v z^k) with

    (zI - A_cl) (X v) = [Γ_w v; 0],

one solve per speed, unique while no closed-loop pole is at z (a stable loop has none).
What is reported is that sampled steady state: at the sample instants each signal is a
sampled sinusoid at Ω (aliased onto the band |Ω| < π/T if Ω is above the Nyquist
frequency), amplitude |ẑ| and phase arg ẑ. Between the samples the held current adds
the hold's harmonics (at Ω ± 2πk/T, filtered by the rotor's mass); the current and the
bearing force are those at the samples. Here the exosystem turns at Ω (and the plant
depends on Ω through the gyroscopics), so Φ, Γ and Γ_w are the blocks of a matrix
exponential at each speed, shared by every design; each costs O(n³) with the constant of
scaling and squaring (13 matrix products for Houlston example 2 at 8 kHz), and no
transform made once removes it, as Ω is inside the exponential. But the exponent is
affine in Ω, so the exponential is an entire function of Ω: it is interpolated along the
speed from a few exponentials (``speed_expm``: 17 Chebyshev points and one check for
Houlston example 2's 200 speeds), accurate to the exponentials' own rounding, and one per
speed only where the interpolant does not converge.

The orbit
---------
On a 4-DOF rotor a station's (x, y) steady state is an ellipse: x + jy = r_f e^{jΩt}
e^{jα} + r_b e^{-jΩt} e^{jβ} with the forward and backward radii
r_f = |x̂ + j ŷ|/2 and r_b = |x̂ - j ŷ|/2; its major semi-axis r_f + r_b is the largest
radial displacement, the figure compared with the air gap and the backup clearance. A
planar rotor's amplitude is |x̂|.

Each design's loop is checked stable at the lowest and the highest speed of the grid
(``checked_rpm``, ``unstable_rpm``: its poles from the same matrices); the stability in
between is the speed-range part's.

References
----------
.. [1] M. I. Friswell, J. E. T. Penny, S. D. Garvey, A. W. Lees, Dynamics of Rotating
   Machines, Cambridge University Press, 2010, ch. 3 and 6 (the unbalance response, the
   forward and backward whirl components of an elliptical orbit).
.. [2] K. J. Åström and B. Wittenmark, Computer-Controlled Systems, 3rd ed., 1997,
   ch. 2 (sampling with a ZOH; a disturbance generated by an exosystem).
.. [3] G. Schweitzer, E. H. Maslen (eds.), Magnetic Bearings, Springer, 2009, ch. 12
   (unbalance response of an AMB rotor; the air gap and the backup bearing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, Problem
from ..types import _freeze

#: size [bytes] of one batch of stacked per-speed matrices (complex), a few of which are
#: alive at once
BATCH_BYTES = 16 * 2 ** 20
RPM = 2 * math.pi / 60
#: the modal evaluation of a loop that is the same at every speed is used when its
#: balanced eigenvectors' condition number is at most this, and it agrees with direct
#: solves to MODAL_RTOL (on the scale of the largest entry)
MODAL_CONDITION_LIMIT = 1e8
MODAL_RTOL = 1e-10

PHASE_NOTE = ("phase_deg: z(t) = amplitude cos(Ωt + phase), t = 0 when the rotor's 0 mark "
              "is at +x; an unbalance at phase_deg φ forces x with the phase φ, and a "
              "response lags it (by 90° at a lightly damped resonance); unwrapped along "
              "the speed")
SAMPLED_NOTE = ("the sampled loop's periodic steady state at the sample instants: each "
                "signal is a sampled sinusoid at Ω (aliased above the Nyquist frequency); "
                "the held current's harmonics between samples are not included")


# ------------------------------------------------------------------------------- results

@dataclass(frozen=True)
class UnbalanceLoad:
    """One unbalance, on the model.

    Parameters
    ----------
    where : str
        Where it is, for reports (``0.166 m`` or ``disc 1 (0.3 m)``).
    node : int
        Its node.
    at : float
        Its position [m].
    mass_eccentricity : float
        m e [kg m].
    phase : float
        Its angle φ [rad] from the rotor's 0 mark, towards +y.
    """

    where: str
    node: int
    at: float
    mass_eccentricity: float
    phase: float


@dataclass(frozen=True)
class Harmonic:
    """Steady-state harmonic signals over speed.

    Parameters
    ----------
    names : tuple of str
        The k signals.
    units : tuple of str
        Their units (``m``, ``A``, ``N``).
    values : (k, N) ndarray of complex
        Complex amplitude ẑ at each of the N speeds [unit]: z(t) = Re(ẑ e^{jΩt}).
    phase_deg : (k, N) ndarray
        arg ẑ [deg], from ẑ/Ω² (defined at Ω = 0 too), unwrapped along the speed.
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    values: np.ndarray
    phase_deg: np.ndarray

    def __post_init__(self):
        _freeze(self)

    @property
    def amplitude(self) -> np.ndarray:
        """|ẑ| [unit], (k, N)."""
        return np.abs(self.values)


@dataclass(frozen=True)
class Orbit:
    """A station's elliptical orbit over speed (4-DOF rotor).

    Parameters
    ----------
    name : str
        The sensor or bearing.
    forward : (N,) ndarray
        Forward whirl radius r_f = |x̂ + j ŷ|/2 [m].
    backward : (N,) ndarray
        Backward whirl radius r_b = |x̂ - j ŷ|/2 [m].
    """

    name: str
    forward: np.ndarray
    backward: np.ndarray

    def __post_init__(self):
        _freeze(self)

    @property
    def major(self) -> np.ndarray:
        """Major semi-axis r_f + r_b [m]: the largest radial displacement."""
        return self.forward + self.backward

    @property
    def minor(self) -> np.ndarray:
        """Minor semi-axis |r_f - r_b| [m]."""
        return np.abs(self.forward - self.backward)


@dataclass(frozen=True)
class UnbalanceResponse:
    """One design's unbalance response over speed.

    Parameters
    ----------
    kind : str
        The controller type.
    speeds_rpm : (N,) ndarray
        The speeds [rpm].
    loads : tuple of UnbalanceLoad
        The unbalances.
    sensors : Harmonic
        Displacement [m] each sensor signal stands for (y / gain), per sensor axis.
    bearings : Harmonic
        Rotor displacement [m] at each bearing axis.
    inputs : Harmonic
        Each plant input: a bearing axis's control current [A], an actuator's force [N].
    bearing_forces : Harmonic
        Force [N] of each bearing axis on the rotor, k_i i - k_s x.
    sensor_orbits, bearing_orbits : tuple of Orbit
        Each station's orbit (empty on a planar rotor).
    planar : bool
        One plane (amplitudes |x̂|) or two (orbits).
    gaps : dict of str to float or None
        Air gap bias.gap [m] of each bearing (None when given by k_i, k_s).
    clearances : dict of str to float or None
        Backup clearance [m] of each bearing (None when not given).
    sample_time : float or None
        T [s] of the sampled loop; None for the continuous loop.
    delay_samples : int
        The controller's computation delay [samples] (sampled loop).
    checked_rpm : tuple of float
        Speeds [rpm] at which the loop was checked stable.
    unstable_rpm : tuple of float
        Those of them at which it is not (its response there is no steady state).
    """

    kind: str
    speeds_rpm: np.ndarray
    loads: tuple[UnbalanceLoad, ...]
    sensors: Harmonic
    bearings: Harmonic
    inputs: Harmonic
    bearing_forces: Harmonic
    sensor_orbits: tuple[Orbit, ...]
    bearing_orbits: tuple[Orbit, ...]
    planar: bool
    gaps: dict
    clearances: dict
    sample_time: float | None
    delay_samples: int
    checked_rpm: tuple[float, ...]
    unstable_rpm: tuple[float, ...]

    def __post_init__(self):
        _freeze(self)

    def stations(self, group: str) -> dict[str, np.ndarray]:
        """Each station's peak radial amplitude over speed [m].

        Parameters
        ----------
        group : str
            ``sensors`` or ``bearings``.

        Returns
        -------
        dict of str to (N,) ndarray
            The orbit's major semi-axis (4-DOF), or |x̂| of each axis (planar), by name.
        """
        if not self.planar:
            orbits = self.sensor_orbits if group == "sensors" else self.bearing_orbits
            return {o.name: o.major for o in orbits}
        h = getattr(self, group)
        return {_station(name, True): a for name, a in zip(h.names, h.amplitude)}


# ------------------------------------------------------------------------------ the input

def speed_grid(cfg) -> np.ndarray:
    """The speeds of ``analysis.unbalance`` [rpm].

    Parameters
    ----------
    cfg : Config
        A validated config with ``analysis.unbalance``.

    Returns
    -------
    (points,) ndarray
        Evenly spaced from min_rpm to max_rpm (default: the largest of
        ``analysis.speeds_rpm`` and ``rotor.speed_rpm``).
    """
    ub = cfg.analysis.unbalance
    top = ub.max_rpm if ub.max_rpm is not None else max(max(cfg.analysis.speeds_rpm),
                                                         cfg.rotor.speed_rpm)
    return np.linspace(ub.min_rpm, top, ub.points)


def unbalance_loads(cfg, model) -> tuple[UnbalanceLoad, ...]:
    """The configured unbalances on the model.

    Parameters
    ----------
    cfg : Config
        A validated config with ``analysis.unbalance`` (positions on nodes, discs that
        exist: the loader checked them).
    model : RotorModel
        Its FE model.

    Returns
    -------
    tuple of UnbalanceLoad

    Raises
    ------
    ConfigError
        For an unbalance on a node whose displacement has no mass (condensed out
        statically), at its field path.
    """
    from ..simulate.scenarios import node_at

    dofs = set(model.dofs)
    axes = ("x",) if model.planar else ("x", "y")
    out, problems = [], []
    for i, u in enumerate(cfg.analysis.unbalance.unbalances):
        at = u.at if u.at is not None else cfg.rotor.discs[u.disc].at
        key = "at" if u.at is not None else "disc"
        node = node_at(model, at)
        lost = [f"n{node}.{d}" for d in axes if f"n{node}.{d}" not in dofs]
        if lost:
            problems.append(Problem(f"analysis.unbalance.unbalances[{i}].{key}", (
                f"at a node without mass ({model.nodes[node]:g} m: {lost[0]} is condensed "
                f"out statically): the force needs a mass to act on; move it to a node "
                f"with a mass or a disc")))
            continue
        where = f"{at:g} m" if u.at is not None else f"disc {u.disc} ({at:g} m)"
        out.append(UnbalanceLoad(where=where, node=node, at=float(model.nodes[node]),
                                 mass_eccentricity=float(u.unbalance),
                                 phase=math.radians(u.phase_deg)))
    if problems:
        raise ConfigError(cfg.source, problems)
    return tuple(out)


def unbalance_forcing(model, loads) -> np.ndarray:
    """The unbalances' force per unit Ω² as one complex vector on the DOFs.

    Parameters
    ----------
    model : RotorModel
        The FE model.
    loads : sequence of UnbalanceLoad
        The unbalances (on DOFs of the model).

    Returns
    -------
    (ndof,) ndarray of complex
        f̂/Ω² = Σ m e e^{jφ} (b_x - j b_y) [kg m]; the force is Re(f̂ e^{jΩt}) [N]
        (planar: b_x alone).
    """
    index = {name: i for i, name in enumerate(model.dofs)}
    f = np.zeros(model.n_dofs, dtype=complex)
    for load in loads:
        c = load.mass_eccentricity * np.exp(1j * load.phase)
        f[index[f"n{load.node}.x"]] += c
        if not model.planar:
            f[index[f"n{load.node}.y"]] += -1j * c
    return f


# --------------------------------------------------------------------------- the numerics

def _batches(count: int, size: int):
    """Slices of at most BATCH_BYTES of stacked (size, size) complex matrices."""
    step = max(1, int(BATCH_BYTES // (16 * size * size)))
    return [slice(k, min(k + step, count)) for k in range(0, count, step)]


def _scale(Z: np.ndarray) -> np.ndarray:
    """The diagonal d of a balancing similarity D⁻¹ Z D (powers of 2, so exact).

    Each speed's matrix is solved as D⁻¹ Z D (D⁻¹ x): a rotor's translations, tilts,
    velocities and controller states differ by many orders of magnitude, and LU with
    partial pivoting is accurate relative to the balanced matrix. One D (of the top
    speed's matrix) serves every speed: it depends on the magnitudes alone.
    """
    import scipy.linalg as sla

    _, (d, _) = sla.matrix_balance(Z, permute=False, separate=True)
    return d


def _similar(X: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """The block of D⁻¹ Z D at (rows, cols): X_ij d_j / d_i."""
    return X * (cols[None, :] / rows[:, None])


@dataclass(frozen=True)
class LoopPhasors:
    """A loop's steady state per unit Ω² (the force m e Ω² divided by Ω²).

    Parameters
    ----------
    x : (n, N) ndarray of complex
        Plant state [q; q'] [m, rad; m/s, rad/s per (rad/s)²].
    u : (m, N) ndarray of complex
        Plant input [A or N per (rad/s)²].
    poles : tuple of ndarray
        The closed loop's poles at each speed asked for (s [rad/s] for the continuous
        loop, z for the sampled one), in the order asked.
    """

    x: np.ndarray
    u: np.ndarray
    poles: tuple = ()

    def __post_init__(self):
        _freeze(self)


def continuous_response(model, controller, *, measurement, forcing, speeds,
                        poles_at=()) -> LoopPhasors:
    """The continuous loop's steady state per unit Ω², at each speed on the full model.

    Parameters
    ----------
    model : RotorModel
        The FE model (M, C, G, K, B).
    controller : Controller
        The continuous controller xk' = Ak xk + Bk e, u = Ck xk + Dk e.
    measurement : (p, 2 ndof) ndarray
        e = measurement @ [q; q'] (``loop.measurement``: -Cy, or the projection).
    forcing : (ndof,) ndarray of complex
        f̂/Ω² (``unbalance_forcing``) [kg m].
    speeds : (N,) ndarray
        Ω [rad/s].
    poles_at : sequence of int
        Indices into ``speeds`` at which to compute the closed loop's poles.

    Returns
    -------
    LoopPhasors
        x̂/Ω² and û/Ω² at each speed: the closed loop's dynamic stiffness solved (module
        docstring), one factorisation per speed; a loop without gyroscopic terms (planar,
        or G = 0) is the same at every speed, and is evaluated from one eigen-
        decomposition of its state matrix when that is accurate (``_modal_solves``); the
        poles [rad/s] asked for.
    """
    import scipy.linalg as sla

    nd, nk = model.n_dofs, controller.order
    M, C, G, K = (A.toarray() for A in (model.M, model.C, model.G, model.K))
    F = np.asarray(model.B, dtype=float)
    Me = np.asarray(measurement, dtype=float)
    Mq, Mv = Me[:, :nd], Me[:, nd:]
    Ak, Bk, Ck, Dk = controller.A, controller.B, controller.C, controller.D
    K0, C0 = K - F @ Dk @ Mq, C - F @ Dk @ Mv
    W = np.asarray(speeds, dtype=float)
    lu = sla.lu_factor(M)

    def state_matrix(w):
        """The closed loop's state matrix at Ω = w, states [q; q'; xk]."""
        return np.block([[np.zeros((nd, nd)), np.eye(nd), np.zeros((nd, nk))],
                         [-sla.lu_solve(lu, K0), -sla.lu_solve(lu, C0 + w * G),
                          sla.lu_solve(lu, F @ Ck)],
                         [Bk @ Mq, Bk @ Mv, Ak]])

    if model.G.nnz == 0:                  # the loop is the same at every speed
        Acl = state_matrix(0.0)
        b = np.concatenate([np.zeros(nd), sla.lu_solve(lu, forcing), np.zeros(nk)])
        modal = _modal_solves(Acl, b, W)
        if modal is not None:
            Z, lam = modal
            q, v, xk = Z[:nd], Z[nd:2 * nd], Z[2 * nd:]
            return LoopPhasors(x=np.vstack([q, v]), u=Ck @ xk + Dk @ (Mq @ q + Mv @ v),
                               poles=tuple(lam for _ in poles_at))
    N = nd + nk
    # the balancing of the top speed's matrix, applied to the blocks once
    w = W[-1]
    top = np.block([[K0 - w * w * M + 1j * w * (C0 + w * G), -F @ Ck],
                    [-(Bk @ Mq) - 1j * w * (Bk @ Mv), 1j * w * np.eye(nk) - Ak]])
    d = _scale(top)
    dq, dk = d[:nd], d[nd:]
    K0s, C0s, Gs, Ms = (_similar(X, dq, dq) for X in (K0, C0, G, M))
    FCk = _similar(-F @ Ck, dq, dk)
    BMq, BMv = _similar(-(Bk @ Mq), dk, dq), _similar(-(Bk @ Mv), dk, dq)
    Aks = _similar(-Ak, dk, dk)
    rhs = np.concatenate([forcing, np.zeros(nk)]) / d
    X = np.empty((2 * nd, W.size), dtype=complex)
    U = np.empty((F.shape[1], W.size), dtype=complex)
    for b in _batches(W.size, N):
        w = W[b][:, None, None]
        Z = np.empty((w.size, N, N), dtype=complex)
        qq = Z[:, :nd, :nd]
        np.multiply(-w * w, Ms, out=qq.real)          # K0 - Ω²M + jΩ(C0 + ΩG)
        qq.real += K0s
        np.multiply(w, Gs, out=qq.imag)
        qq.imag += C0s
        qq.imag *= w
        Z[:, :nd, nd:] = FCk
        Z[:, nd:, :nd] = BMq + 1j * w * BMv
        Z[:, nd:, nd:] = Aks
        Z[:, nd:, nd:] += 1j * w * np.eye(nk)
        sol = np.linalg.solve(Z, np.broadcast_to(rhs, (w.size, N))[..., None])[..., 0]
        sol *= d
        q, xk = sol[:, :nd].T, sol[:, nd:].T
        v = q * (1j * W[b])
        X[:nd, b], X[nd:, b] = q, v
        U[:, b] = Ck @ xk + Dk @ (Mq @ q + Mv @ v)
    poles = tuple(np.linalg.eigvals(state_matrix(W[i])) for i in poles_at)
    return LoopPhasors(x=X, u=U, poles=poles)


def _modal_solves(A: np.ndarray, b: np.ndarray, speeds: np.ndarray):
    """(jΩ I - A)⁻¹ b at every speed from one eigendecomposition of the balanced A, and
    A's eigenvalues; None when that is not accurate (checked against direct solves).

    With D⁻¹ A D = V Λ V⁻¹: x(Ω) = D V (jΩ - Λ)⁻¹ V⁻¹ D⁻¹ b, O(n) per speed and entry. It
    is refused when cond(V) exceeds ``MODAL_CONDITION_LIMIT`` (a defective or nearly
    defective loop), or when it misses the direct solve by more than ``MODAL_RTOL`` (on
    the scale of the largest entry) at the grid's ends and at the speed closest to the
    least damped pole's frequency.
    """
    import scipy.linalg as sla

    Ab, (d, _) = sla.matrix_balance(A, permute=False, separate=True)
    lam, V = np.linalg.eig(Ab)
    if not np.linalg.cond(V) <= MODAL_CONDITION_LIMIT:
        return None
    c = np.linalg.solve(V, b / d)
    X = (d[:, None] * V) @ (c[:, None] / (1j * speeds[None, :] - lam[:, None]))
    osc = lam[lam.imag > 0]
    probes = {0, speeds.size - 1}
    if osc.size:
        least = osc[np.argmin(-osc.real / np.abs(osc))]
        probes.add(int(np.argmin(np.abs(speeds - least.imag))))
    for i in probes:
        direct = np.linalg.solve((1j * speeds[i] * np.eye(A.shape[0]) - Ab), b / d) * d
        if np.abs(X[:, i] - direct).max() > MODAL_RTOL * np.abs(direct).max():
            return None
    return X, lam


@dataclass(frozen=True)
class SampledDesign:
    """What a design's sampled loop needs.

    Parameters
    ----------
    controller : DiscreteStateSpace
        The per-sample controller with its delay (``DiscreteController.with_delay()``).
    measurement : (p, n) ndarray
        e[k] = measurement @ x(kT) (the sign included: -Cy, or the projection).
    """

    controller: object
    measurement: np.ndarray

    def __post_init__(self):
        _freeze(self)


def sampled_responses(model, designs: dict, *, forcing, speeds, dt: float,
                      poles_at=()) -> dict[str, LoopPhasors]:
    """The sampled loops' periodic steady states per unit Ω², at each speed.

    Parameters
    ----------
    model : RotorModel
        The FE model.
    designs : dict of str to SampledDesign
        Each design's delayed controller and measurement.
    forcing : (ndof,) ndarray of complex
        f̂/Ω² (``unbalance_forcing``) [kg m].
    speeds : (N,) ndarray
        Ω [rad/s].
    dt : float
        Sample time T [s] (every controller's).
    poles_at : sequence of int
        Indices into ``speeds`` at which to compute each loop's poles z.

    Returns
    -------
    dict of str to LoopPhasors
        By design: x̂/Ω² and û/Ω², the complex amplitudes of the sampled steady state at
        Ω (module docstring), from the balanced matrix exponential at each speed (shared
        by the designs; interpolated along the speed, ``speed_expm``) and one solve per
        speed and design; the poles z asked for.
    """
    import scipy.sparse.linalg as spla

    from ..loop_modes import ISOTROPY_TOL, quarter_turn
    from .speed_expm import expm_along, isotropic_turn

    nd = model.n_dofs
    n, m = 2 * nd, model.B.shape[1]
    lu = spla.splu(model.M.tocsc())

    def m_inv(X):
        return lu.solve(np.asarray(X.toarray() if hasattr(X, "toarray") else X,
                                   dtype=float))

    A0 = np.zeros((n, n))
    A0[:nd, nd:] = np.eye(nd)
    A0[nd:, :nd], A0[nd:, nd:] = -m_inv(model.K), -m_inv(model.C)
    A1 = -m_inv(model.G)
    Bs = m_inv(model.B)
    Ew = m_inv(np.column_stack([forcing.real, -forcing.imag]))
    na = n + m + 2
    W = np.asarray(speeds, dtype=float)

    def augmented(d):
        """[[A, B, E], [0, 0, 0], [0, 0, S]] T = M0 + Ω M1, as D⁻¹ (.) D: (M0, M1)."""
        M0, M1 = np.zeros((na, na)), np.zeros((na, na))
        M0[:n, :n] = A0s
        M1[nd:n, nd:n] = A1s
        M0[nd:n, n:n + m] = Bss
        M0[nd:n, n + m:] = Ews
        M1[n + m, n + m + 1] = -dt * d[n + m + 1] / d[n + m]
        M1[n + m + 1, n + m] = dt * d[n + m] / d[n + m + 1]
        return M0, M1

    top = np.zeros((na, na))
    top[:n, :n] = A0
    top[nd:n, nd:n] += W[-1] * A1
    top[nd:n, n:n + m], top[nd:n, n + m:] = Bs, Ew
    top[n + m, n + m + 1], top[n + m + 1, n + m] = -W[-1], W[-1]
    da = _scale(top * dt)
    dx, dw = da[:n], da[n:]
    A0s, A1s = _similar(A0 * dt, dx, dx), _similar(A1 * dt, dx[nd:], dx[nd:])
    Bss, Ews = _similar(Bs * dt, dx[nd:], dw[:m]), _similar(Ew * dt, dx[nd:], dw[m:])
    v = np.array([1.0, -1.0j]) / dw[m:]           # w_b = D_w⁻¹ w: Γ_w v in x_b units
    out = {k: (np.empty((n, W.size), dtype=complex),
               np.empty((m, W.size), dtype=complex), {}) for k in designs}
    scales: dict[str, tuple] = {}
    nk_max = max((des.controller.A.shape[0] for des in designs.values()), default=0)
    wanted = set(int(i) for i in poles_at)
    batches = _batches(W.size, na + nk_max)
    # balanced: E_b = D⁻¹ e^{M T} D, interpolated along the speed where that is exact to
    # rounding (``speed_expm``)
    M0, M1 = augmented(da)
    # an isotropic rotor and a forward unbalance: each exponential from its half
    exp_at = expm_along(M0, M1, W, batch=batches[0].stop - batches[0].start,
                        turn=isotropic_turn(M0, M1, model.dofs, float(W.max())))
    for b in batches:
        w = W[b]
        E = exp_at(b)
        Phi_b, Gam_b, g_b = E[:, :n, :n], E[:, :n, n:n + m], E[:, :n, n + m:] @ v
        z = np.exp(1j * w * dt)
        for kind, des in designs.items():
            Kd = des.controller
            nk = Kd.A.shape[0]
            if kind not in scales:                 # the loop in the exponential's x units
                Cm = des.measurement * dx[None, :]
                Gu = Gam_b[-1] / dw[None, :m]      # x_b per physical input
                probe = np.block([[Phi_b[-1] + Gu @ (Kd.D @ Cm), Gu @ Kd.C],
                                  [Kd.B @ Cm, Kd.A]])
                dc = _scale(probe)
                # an isotropic loop: the solve on the forward and backward halves
                # (``loop_modes.QuarterTurn``), checked at every speed below
                turn = quarter_turn(probe * (dc[None, :] / dc[:, None]), model.dofs,
                                    offset=0)
                scales[kind] = (Cm, dc, turn)
            Cm, dc, turn = scales[kind]
            dcx, dck = dc[:n], dc[n:]
            Gu = Gam_b / dw[None, None, :m]        # Γ in x_b per physical input
            Acl = np.empty((w.size, n + nk, n + nk))
            Acl[:, :n, :n] = Phi_b + Gu @ (Kd.D @ Cm)
            Acl[:, :n, n:] = Gu @ Kd.C
            Acl[:, n:, :n] = Kd.B @ Cm
            Acl[:, n:, n:] = Kd.A
            As = Acl * (dc[None, None, :] / dc[None, :, None])
            # isotropic at the batch's ends (the exponentials between are combinations
            # of the interpolation's, with the controller's blocks the same at every
            # speed: they commute with J where those do)
            split = turn is not None and bool(np.all(
                turn.commutator(As[[0, -1]]) <= ISOTROPY_TOL))
            for i in wanted & set(range(b.start, b.stop)):
                if split:                          # the half problem and its conjugate
                    lam = np.linalg.eigvals(turn.compress(As[i - b.start]))
                    out[kind][2][i] = np.concatenate([lam, lam.conj()])
                else:
                    out[kind][2][i] = np.linalg.eigvals(Acl[i - b.start])
            rhs = np.zeros((w.size, n + nk), dtype=complex)
            rhs[:, :n] = g_b / dcx[None, :]
            if split:
                # (zI - A) x = g on V (C = U^H A U) and on its conjugate (conj C); a
                # forward unbalance drives V alone: where g's backward part is at the
                # rounding of g (below 16 eps of its forward part) it is left out, an
                # error of the solve's own size (cond(zI - A) eps)
                C = turn.compress(As)
                h = turn.half
                gp, gm = turn.restrict(rhs), turn.restrict(rhs.conj()).conj()
                both = bool(np.any(np.abs(gm).max(axis=1)
                                   > 16 * np.finfo(float).eps * np.abs(gp).max(axis=1)))
                Z = np.concatenate([-C, -C.conj()]) if both else -C
                zz = np.concatenate([z, z]) if both else z
                Z[:, np.arange(h), np.arange(h)] += zz[:, None]
                g2 = np.concatenate([gp, gm]) if both else gp
                y = np.linalg.solve(Z, g2[..., None])[..., 0]
                x_v = turn.expand(y[:w.size].T)
                if both:
                    x_v = x_v + turn.expand(y[w.size:].T.conj()).conj()
                xi = x_v.T * dc[None, :]
            else:
                Z = -As.astype(complex)
                Z[:, np.arange(n + nk), np.arange(n + nk)] += z[:, None]
                xi = np.linalg.solve(Z, rhs[..., None])[..., 0] * dc[None, :]
            xb, xk = xi[:, :n].T, xi[:, n:].T      # x in the exponential's units
            X, U, _ = out[kind]
            X[:, b] = xb * dx[:, None]
            U[:, b] = (Kd.D @ Cm) @ xb + Kd.C @ xk
    return {k: LoopPhasors(x=X, u=U, poles=tuple(P[int(i)] for i in poles_at))
            for k, (X, U, P) in out.items()}


def _unwrapped_deg(z: np.ndarray) -> np.ndarray:
    """arg z [deg] of each row, unwrapped along it (as numpy's unwrap, for all rows in
    one pass)."""
    a = np.angle(z)
    if a.shape[1] > 1:
        d = np.diff(a, axis=1)
        jumps = np.round(d / (2 * np.pi)) * (2 * np.pi)
        a[:, 1:] -= np.cumsum(jumps, axis=1)
    return np.degrees(a)


def _station(name: str, planar: bool) -> str:
    """A signal's station: the sensor or bearing (``y_left_x`` -> ``left``)."""
    stem = name[2:] if name.startswith("y_") else name
    return stem if planar else stem.rpartition("_")[0]


def _orbits(h: Harmonic) -> tuple[Orbit, ...]:
    """Each station's orbit from its x and y rows (``<station>_x``, ``<station>_y``)."""
    rows = {name: i for i, name in enumerate(h.names)}
    out = []
    for name, i in rows.items():
        # a rotated sensor's (u, v) = Rᵀ (x, y): u + jv = e^{-jθ}(x + jy), so the forward
        # and backward magnitudes are the same from either pair
        second = {"_x": "_y", "_u": "_v"}.get(name[-2:])
        if second is None or f"{name[:-2]}{second}" not in rows:
            continue
        x, y = h.values[i], h.values[rows[f"{name[:-2]}{second}"]]
        out.append(Orbit(name=_station(name, False), forward=np.abs(x + 1j * y) / 2,
                         backward=np.abs(x - 1j * y) / 2))
    return tuple(out)


def response_of(kind: str, phasors: LoopPhasors, *, model, rotor, loads, speeds_rpm,
                sample_time=None, delay_samples: int = 0, checked_rpm=(),
                unstable_rpm=()) -> UnbalanceResponse:
    """A loop's steady state as the signals an engineer reads.

    Parameters
    ----------
    kind : str
        The controller type.
    phasors : LoopPhasors
        Its steady state per unit Ω² (``continuous_response``, ``sampled_responses``).
    model : RotorModel
        The FE model.
    rotor : RotorSection
        Its validated config section (bearings' gaps and clearances, sensor gains).
    loads : tuple of UnbalanceLoad
        The unbalances.
    speeds_rpm : (N,) ndarray
        The speeds [rpm].
    sample_time : float, optional
        T [s] of a sampled loop.
    delay_samples : int
        Its computation delay [samples].
    checked_rpm, unstable_rpm : sequence of float
        Where the loop was checked stable, and where it is not [rpm].

    Returns
    -------
    UnbalanceResponse
    """
    from ..simulate.hardware import physical_outputs

    W = np.asarray(speeds_rpm, dtype=float) * RPM
    phys = physical_outputs(model, rotor)
    x, u = phasors.x, phasors.u
    maps = (phys.sensor_displacement, phys.bearing_displacement, None,
            phys.bearing_force)
    rows = [u if om is None else om.C @ x + om.D @ u for om in maps]
    stacked = np.vstack(rows)                 # every signal per unit Ω², one pass below
    phase = _unwrapped_deg(stacked)
    values = stacked * W[None, :] ** 2
    groups, k = [], 0
    for om, r in zip(maps, rows):
        names, units = (model.inputs, model.input_units) if om is None else (om.names,
                                                                              om.units)
        groups.append(Harmonic(names=tuple(names), units=tuple(units),
                               values=values[k:k + r.shape[0]],
                               phase_deg=phase[k:k + r.shape[0]]))
        k += r.shape[0]
    sensors, bearings, inputs, forces = groups
    planar = bool(model.planar)
    return UnbalanceResponse(
        kind=kind, speeds_rpm=np.asarray(speeds_rpm, dtype=float), loads=tuple(loads),
        sensors=sensors, bearings=bearings, inputs=inputs, bearing_forces=forces,
        sensor_orbits=() if planar else _orbits(sensors),
        bearing_orbits=() if planar else _orbits(bearings), planar=planar,
        gaps={b.name: (b.bias.gap if b.bias is not None else None) for b in rotor.bearings},
        clearances={b.name: b.backup_clearance for b in rotor.bearings},
        sample_time=sample_time, delay_samples=int(delay_samples),
        checked_rpm=tuple(float(r) for r in checked_rpm),
        unstable_rpm=tuple(float(r) for r in unstable_rpm))


# ----------------------------------------------------------------------- the sign-off part

def applies(inp) -> bool:
    """Whether the part runs: a rotor with ``analysis.unbalance``.

    Parameters
    ----------
    inp : AnalysisInput
        What the earlier stages made.

    Returns
    -------
    bool
    """
    a = inp.config.analysis
    return inp.rotor is not None and a is not None and a.unbalance is not None


def run(inp) -> dict[str, UnbalanceResponse]:
    """Every design's unbalance response over the speeds of ``analysis.unbalance``.

    Parameters
    ----------
    inp : AnalysisInput
        What the earlier stages made: the rotor, the designs and, with ``discretise:``,
        their discrete controllers (a design that could not be discretised has none and
        is left out).

    Returns
    -------
    dict of str to UnbalanceResponse
        By controller type; each loop checked stable at the lowest and the highest speed.

    Raises
    ------
    ConfigError
        For an unbalance on a massless DOF (``unbalance_loads``).
    """
    from ..design.registry import STATE_FEEDBACK, get
    from ..linalg import is_stable
    from ..loop import measurement

    cfg, model = inp.config, inp.rotor
    grid = speed_grid(cfg)
    loads = unbalance_loads(cfg, model)
    forcing = unbalance_forcing(model, loads)
    W = grid * RPM
    ends = (0, grid.size - 1)
    checked = (float(grid[0]), float(grid[-1]))

    def meas(K):
        P = inp.projection if get(K.kind).family == STATE_FEEDBACK else None
        return measurement(K, inp.full_plant, P)

    def unstable(poles, stable):
        return [rpm for rpm, p in zip(checked, poles) if not stable(p)]

    common = dict(model=model, rotor=cfg.rotor, loads=loads, speeds_rpm=grid,
                  checked_rpm=checked)
    out = {}
    if cfg.discretise is None:
        for kind, ev in inp.designs.items():
            K = ev.controller
            ph = continuous_response(model, K, measurement=meas(K), forcing=forcing,
                                     speeds=W, poles_at=ends)
            out[kind] = response_of(kind, ph, **common,
                                    unstable_rpm=unstable(ph.poles, is_stable))
        return out
    designs = {kind: SampledDesign(controller=Kd.with_delay(),
                                   measurement=meas(inp.designs[kind].controller))
               for kind, Kd in inp.discrete.items()}
    T = 1.0 / cfg.discretise.rate_hz
    phasors = sampled_responses(model, designs, forcing=forcing, speeds=W, dt=T,
                                poles_at=ends)
    for kind, ph in phasors.items():
        out[kind] = response_of(
            kind, ph, **common, sample_time=T,
            delay_samples=inp.discrete[kind].delay_samples,
            unstable_rpm=unstable(ph.poles, lambda z: bool(np.all(np.abs(z) < 1.0))))
    return out


def _peak(curves: dict[str, np.ndarray], rpm: np.ndarray):
    """(name, value, speed [rpm]) of the largest value over named curves (None if none)."""
    best = None
    for name, c in curves.items():
        if c.size:
            i = int(np.argmax(c))
            if best is None or c[i] > best[1]:
                best = (name, float(c[i]), float(rpm[i]))
    return best


def _um(a) -> list[float]:
    return [float(v) for v in 1e6 * np.asarray(a)]


def _list(a) -> list[float]:
    return [float(v) for v in np.asarray(a)]


def bearing_peaks(r: UnbalanceResponse) -> list[dict]:
    """Each bearing's peak amplitude over speed against its air gap and clearance.

    Parameters
    ----------
    r : UnbalanceResponse
        One design's response.

    Returns
    -------
    list of dict
        name, peak_um, at_rpm, gap_um, fraction_of_gap, clearance_um,
        fraction_of_clearance (None where the bearing has no gap or clearance).
    """
    out = []
    for name, curve in r.stations("bearings").items():
        i = int(np.argmax(curve))
        peak = float(curve[i])
        gap, clr = r.gaps.get(name), r.clearances.get(name)
        out.append({"name": name, "peak_um": 1e6 * peak, "at_rpm": float(r.speeds_rpm[i]),
                    "gap_um": None if gap is None else 1e6 * gap,
                    "fraction_of_gap": None if gap is None else peak / gap,
                    "clearance_um": None if clr is None else 1e6 * clr,
                    "fraction_of_clearance": None if clr is None else peak / clr})
    return out


def _largest(rows: list[dict], key: str):
    rows = [b for b in rows if b[key] is not None]
    return max(rows, key=lambda b: b[key]) if rows else None


def summary(result: UnbalanceResponse) -> dict:
    """One design's ``analysis.unbalance`` in design.json.

    Parameters
    ----------
    result : UnbalanceResponse
        Its response.

    Returns
    -------
    dict
        ``max_amplitude_um`` (the largest over every sensor and bearing, the orbit's
        major semi-axis on a 4-DOF rotor), ``at_rpm``, ``where``; ``fraction_of_gap`` and
        ``fraction_of_clearance`` (the largest over the bearings, with the bearing);
        peak current [A] and bearing force [N] (actuator force [N]); each bearing's
        peaks; the speeds and, per signal, amplitude and phase lists.
    """
    r = result
    rpm = r.speeds_rpm
    curves = {f"sensor {k}": v for k, v in r.stations("sensors").items()}
    curves.update({f"bearing {k}": v for k, v in r.stations("bearings").items()})
    top = _peak(curves, rpm)
    rows = bearing_peaks(r)
    gap, clr = _largest(rows, "fraction_of_gap"), _largest(rows, "fraction_of_clearance")

    def peak_of(h: Harmonic, unit: str):
        p = _peak({n: a for n, u, a in zip(h.names, h.units, h.amplitude) if u == unit},
                  rpm)
        return None if p is None else {"value": p[1], "where": p[0], "at_rpm": p[2]}

    def signals(h: Harmonic, scale: float, key: str) -> dict:
        return {n: {key: _list(scale * a), "phase_deg": _list(p)}
                for n, a, p in zip(h.names, h.amplitude, h.phase_deg)}

    current = peak_of(r.inputs, "A")
    force = peak_of(r.bearing_forces, "N")
    actuator = peak_of(r.inputs, "N")
    out = {
        "loop": "continuous" if r.sample_time is None else "sampled",
        "rate_hz": None if r.sample_time is None else 1.0 / r.sample_time,
        "delay_samples": None if r.sample_time is None else r.delay_samples,
        "unbalances": [{"where": ld.where, "at_m": ld.at,
                        "mass_eccentricity_kg_m": ld.mass_eccentricity,
                        "phase_deg": math.degrees(ld.phase)} for ld in r.loads],
        "max_amplitude_um": None if top is None else 1e6 * top[1],
        "at_rpm": None if top is None else top[2],
        "where": None if top is None else top[0],
        "fraction_of_gap": None if gap is None else gap["fraction_of_gap"],
        "fraction_of_gap_bearing": None if gap is None else gap["name"],
        "fraction_of_clearance": None if clr is None else clr["fraction_of_clearance"],
        "fraction_of_clearance_bearing": None if clr is None else clr["name"],
        "peak_current_a": None if current is None else current["value"],
        "peak_current": current,
        "peak_force_n": None if force is None else force["value"],
        "peak_force": force,
        "peak_actuator_force_n": None if actuator is None else actuator["value"],
        "bearings": rows,
        "checked_stable_rpm": list(r.checked_rpm),
        "unstable_rpm": list(r.unstable_rpm),
        "speeds_rpm": _list(rpm),
        "sensors": signals(r.sensors, 1e6, "amplitude_um"),
        "bearing_displacement": signals(r.bearings, 1e6, "amplitude_um"),
        "inputs": {n: {"unit": u, "amplitude": _list(a), "phase_deg": _list(p)}
                   for n, u, a, p in zip(r.inputs.names, r.inputs.units, r.inputs.amplitude,
                                         r.inputs.phase_deg)},
        "bearing_forces": signals(r.bearing_forces, 1.0, "amplitude_n"),
        "notes": [PHASE_NOTE] + ([SAMPLED_NOTE] if r.sample_time is not None else []),
    }
    if not r.planar:
        out["orbits"] = {f"{group} {o.name}": {"major_um": _um(o.major),
                                               "forward_um": _um(o.forward),
                                               "backward_um": _um(o.backward)}
                         for group, orbits in (("sensor", r.sensor_orbits),
                                               ("bearing", r.bearing_orbits))
                         for o in orbits}
    return out


def lines(results: dict[str, UnbalanceResponse]) -> list[str]:
    """One terminal line per design: its peak amplitude, where and at what speed, against
    the air gap and the clearance, and its peak current and force.

    Parameters
    ----------
    results : dict of str to UnbalanceResponse
        By controller type.

    Returns
    -------
    list of str
    """
    out = []
    for kind, r in results.items():
        s = summary(r)
        if s["max_amplitude_um"] is None:
            continue
        loop = ("continuous loop" if r.sample_time is None
                else f"sampled at {1 / r.sample_time:g} Hz")
        text = (f"unbalance ({kind}): peak {s['max_amplitude_um']:.3g} µm at {s['where']}, "
                f"{s['at_rpm']:.0f} rpm")
        limits = []
        if s["fraction_of_gap"] is not None:
            limits.append(f"{100 * s['fraction_of_gap']:.3g} % of the air gap")
        if s["fraction_of_clearance"] is not None:
            limits.append(f"{100 * s['fraction_of_clearance']:.3g} % of the backup "
                          f"clearance")
        if limits:
            text += f" ({', '.join(limits)})"
        if s["peak_current_a"] is not None:
            text += f"; current {s['peak_current_a']:.3g} A"
        if s["peak_force_n"] is not None:
            text += f", force {s['peak_force_n']:.3g} N"
        if s["peak_actuator_force_n"] is not None:
            text += f"; actuator force {s['peak_actuator_force_n']:.3g} N"
        text += f" ({loop}, {r.speeds_rpm[0]:g}-{r.speeds_rpm[-1]:g} rpm)"
        out.append(text)
        if r.unstable_rpm:
            out.append(f"unbalance ({kind}): the loop is UNSTABLE at "
                       f"{', '.join(f'{x:g}' for x in r.unstable_rpm)} rpm: no steady "
                       f"state there")
    return out


def plot_data(results: dict[str, UnbalanceResponse], inp) -> dict:
    """What ``plots.unbalance_plots`` draws, per design.

    Parameters
    ----------
    results : dict of str to UnbalanceResponse
        By controller type.
    inp : AnalysisInput
        The run (not used: the responses carry everything).

    Returns
    -------
    dict of str to dict
        By controller type: speeds [rpm], each station's amplitude [µm], each axis's
        phase [deg], each input's amplitude (with its unit) and each bearing force [N],
        the air gaps and clearances [µm], labels and a title.
    """
    out = {}
    for kind, r in results.items():
        s = summary(r)
        loop = ("continuous loop" if r.sample_time is None
                else f"sampled loop, {1 / r.sample_time:g} Hz, {r.delay_samples} sample "
                     f"delay")
        what = "orbit's major semi-axis" if not r.planar else "amplitude"
        out[kind] = {
            "file_name": kind,
            "rpm": _list(r.speeds_rpm),
            "amplitude_um": {**{f"sensor {k}": _um(v)
                                for k, v in r.stations("sensors").items()},
                             **{f"bearing {k}": _um(v)
                                for k, v in r.stations("bearings").items()}},
            "phase_deg": {**{f"sensor {_station(n, r.planar)}"
                             + ("" if r.planar else f" {n[-1]}"): _list(p)
                             for n, p in zip(r.sensors.names, r.sensors.phase_deg)},
                          **{f"bearing {n}": _list(p)
                             for n, p in zip(r.bearings.names, r.bearings.phase_deg)}},
            "inputs": {n: _list(a) for n, a in zip(r.inputs.names, r.inputs.amplitude)},
            "input_label": _input_label(r.inputs.units),
            "forces": {n: _list(a) for n, a in zip(r.bearing_forces.names,
                                                    r.bearing_forces.amplitude)},
            "limits_um": _levels("air gap", r.gaps) + _levels("backup clearance",
                                                               r.clearances),
            "amplitude_label": f"{what} [µm]",
            "title": (f"{kind}: unbalance response ({loop}); peak "
                      f"{s['max_amplitude_um']:.3g} µm at {s['where']}, "
                      f"{s['at_rpm']:.0f} rpm; "
                      + ", ".join(f"{ld.mass_eccentricity:g} kg m at {ld.where}, "
                                  f"{math.degrees(ld.phase):g}°" for ld in r.loads)),
        }
    return out


def _levels(what: str, values: dict) -> list[tuple[str, float]]:
    """One (label, level [µm]) per distinct level, naming the bearings that have it."""
    by_level: dict[float, list[str]] = {}
    for name, v in values.items():
        if v is not None:
            by_level.setdefault(1e6 * v, []).append(name)
    return [(f"{what} ({', '.join(names)})", level) for level, names in by_level.items()]


def _input_label(units) -> str:
    units = set(units)
    if units == {"A"}:
        return "control current amplitude [A]"
    if units == {"N"}:
        return "actuator force amplitude [N]"
    return "control input amplitude [A, N]"


def headline(result: UnbalanceResponse) -> list:
    """The figures signed off: the peak amplitude [µm], where and at what speed, and the
    largest fraction of a bearing's air gap and backup clearance (the numbers of
    design.json's ``analysis.unbalance``).

    Parameters
    ----------
    result : UnbalanceResponse
        One design's response.

    Returns
    -------
    list of Headline
    """
    from . import Headline

    s = summary(result)
    if s["max_amplitude_um"] is None:
        return []
    rows = [Headline("max unbalance amplitude", s["max_amplitude_um"], "µm",
                     f"{s['max_amplitude_um']:.3g} µm at {s['where']}, "
                     f"{s['at_rpm']:.0f} rpm",
                     gate="max_unbalance_amplitude_um")]
    for key, what in (("fraction_of_gap", "air gap"),
                      ("fraction_of_clearance", "backup clearance")):
        if s[key] is not None:
            rows.append(Headline(f"bearing peak / {what}", s[key], "-",
                                 f"{100 * s[key]:.3g} % ({s[key + '_bearing']})"))
    return rows
