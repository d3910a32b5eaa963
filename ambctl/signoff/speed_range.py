"""Over the speed range: each design's fixed controller on the full rotor model, with the
model's gyroscopic coupling, at every analysis speed.

At each speed Ω of ``analysis.speeds_rpm`` (or ``analysis.speed_range``) the full model
M q'' + (C + ΩG) q' + K q = B u is closed through the design's controller as the
pipeline closes it at the design speed: sampled (the discrete controller with its delay
around the exact ZOH plant, ``discretise.loop_matrix``) when ``discretise:`` is given,
else continuous (``loop.close``). Every pole of the loop is read as a mode of the rotor
(``ambctl.loop_modes``: frequency, damping ratio, log decrement, whirl, the station with
the largest amplitude; a sampled pole z on the branch s = (ln z + 2πjk)/T of its own
frequency), and

- the lowest oscillating modes are tracked across the speeds by shape (``model.modes.track``: the mass-weighted MAC of the plant part of the
  eigenvectors at consecutive speeds, Hungarian assignment, frequency as tie-breaker),
  forward, backward or planar: the closed-loop Campbell diagram, with the damping. The
  lowest ``analysis.modes`` (default 12) plus one for each controller and delay state
  are reported (a controller's state adds at most one pole of its own: a conjugate pair
  per two states, a real z < 0, at the Nyquist frequency, per one), so that the rotor's
  lowest modes are among them whatever the controller adds below them;
- the least damping ratio over the range, of every pole, with its mode and speed;
- the check ``speed_range_stable``: the loop is stable at every speed (``linalg.is_stable``
  of the continuous poles, |z| < 1 of the sampled ones, the rules of ``full_model_stable``
  and ``sampled_loop_stable``); when it is not, the lowest unstable speed and which mode
  is unstable there (frequency, whirl, station). A failed check fails the run
  (``RunResult.failures``).

The gyroscopic term is linear in the speed: A(Ω) = A(0) + Ω A_G, A_G = [[0, 0],
[0, -M⁻¹G]], so the plant is not rebuilt at each speed; a continuous loop's matrix is
the standstill loop's plus Ω A_G in its plant block; a sampled loop's ZOH plant (the
matrix exponential of [[A(Ω), B], [0, 0]] T, affine in Ω) is shared by every design and
interpolated along the speed from a few exponentials where that is exact to their
rounding (``speed_expm``; else one per speed); a model without gyroscopic
terms (a planar one) has the same loop at every speed, computed once. An isotropic loop
(every node with x and y, a controller that treats them alike: the loop commutes with
the quarter turn about the shaft, checked at each speed to ``loop_modes.ISOTROPY_TOL``)
is decomposed on its forward and backward halves, a complex problem of half the size
(``loop_modes.QuarterTurn``; its ZOH exponentials likewise): the same poles to
rounding, and a pole pair degenerate at standstill may be numbered in the other order.
The half problem's eigen-decomposition of each design is followed along the speed
(``eigen_path.EigenPath``: Newton's iteration for the whole decomposition from the last
speeds' eigenvectors, ``numpy.linalg.eig`` at the first speed and wherever it does not
converge): the same poles and vectors to rounding, in about a quarter of the time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..types import Check, _freeze

#: oscillating modes tracked at each speed without ``analysis.modes``
DEFAULT_MODES = 12
#: modes tracked beyond those reported, so that a mode at the edge of the window keeps
#: its track when another one crosses it
SPARE_MODES = 4


@dataclass(frozen=True)
class LoopSpec:
    """One design as it is closed on the full model at every speed.

    Parameters
    ----------
    kind : str
        The controller type.
    controller : Controller
        The continuous design.
    projection : (r, n) ndarray or None
        x_r = P x of a state feedback designed on a reduced model (None: the identity;
        unused by output feedback, which measures -Cy x).
    discrete : DiscreteController or None
        The discrete controller (with its delay) of a sampled loop; None: continuous.
    """

    kind: str
    controller: object
    projection: np.ndarray | None = None
    discrete: object = None

    def __post_init__(self):
        _freeze(self)


@dataclass(frozen=True)
class SpeedPoint:
    """The closed loop at one speed.

    Parameters
    ----------
    speed_rpm : float
        The speed [rpm].
    stable : bool
        Every pole in the stability region.
    margin : float
        The largest Re s [1/s] (a sampled loop's ln max|z| / T).
    modes : tuple of LoopPole
        The lowest oscillating modes (``analysis.modes`` + ``SPARE_MODES``), by frequency.
    tracks : (k,) ndarray of int
        The track of each of ``modes``.
    least_damped : LoopPole
        The pole with the least damping ratio, of every pole.
    unstable : LoopPole or None
        The most unstable pole (None when stable).
    n_unstable : int
        Unstable poles (a conjugate pair counted once).
    """

    speed_rpm: float
    stable: bool
    margin: float
    modes: tuple
    tracks: np.ndarray
    least_damped: object
    unstable: object
    n_unstable: int

    def __post_init__(self):
        _freeze(self)


@dataclass(frozen=True)
class TrackedMode:
    """One closed-loop mode followed across the speeds.

    Parameters
    ----------
    track : int
        Its number (``model.modes.track``).
    whirl : str
        ``forward``, ``backward`` or ``planar``: its whirl at the highest speed where it
        whirls, else ``planar``.
    frequency_hz : (S,) ndarray
        Damped natural frequency at each speed [Hz], NaN where it is not among the
        tracked modes.
    damping_ratio : (S,) ndarray
        ζ at each speed [-] (NaN likewise).
    log_decrement : (S,) ndarray
        δ = 2π ζ / sqrt(1 - ζ²) at each speed [-] (NaN likewise).
    whirl_per_speed : tuple of str or None
        Its whirl at each speed (None where absent).
    """

    track: int
    whirl: str
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    log_decrement: np.ndarray
    whirl_per_speed: tuple

    def __post_init__(self):
        _freeze(self)


@dataclass(frozen=True)
class SpeedPole:
    """A pole at a speed, with its track when it is a tracked mode.

    Parameters
    ----------
    speed_rpm : float
        The speed [rpm].
    pole : LoopPole
        The pole.
    track : int or None
        Its track among the reported modes (None when it is not one of them).
    """

    speed_rpm: float
    pole: object
    track: int | None


@dataclass(frozen=True)
class SpeedRange:
    """One design's closed loop over the speed range.

    Parameters
    ----------
    kind : str
        The controller type.
    speeds_rpm : (S,) ndarray
        The speeds [rpm], ascending.
    sampled : bool
        The sampled-data loop (else the continuous one).
    rate_hz : float or None
        The sample rate [Hz] of a sampled loop.
    delay_samples : int or None
        Its computation delay [samples].
    n_states : int
        The closed loop's states.
    gyroscopic : bool
        The model has gyroscopic terms (else the loop is the same at every speed).
    points : tuple of SpeedPoint
        The loop at each speed.
    modes : tuple of TrackedMode
        The tracked modes reported: those among the lowest (``analysis.modes`` plus the
        controller's and delay's states) at some speed, and the least damped or first
        unstable one when it is tracked; ordered by frequency where each first appears.
    least_damping : SpeedPole
        The least damping ratio over the range, of every pole.
    first_unstable : SpeedPole or None
        The most unstable pole at the lowest speed where the loop is unstable.
    stable_up_to_rpm : float or None
        The highest speed below that one (every speed up to it is stable).
    unstable_speeds_rpm : (u,) ndarray
        Every speed where the loop is unstable [rpm].
    checks : tuple of Check
        ``speed_range_stable``.
    """

    kind: str
    speeds_rpm: np.ndarray
    sampled: bool
    rate_hz: float | None
    delay_samples: int | None
    n_states: int
    gyroscopic: bool
    points: tuple
    modes: tuple
    least_damping: SpeedPole
    first_unstable: SpeedPole | None
    stable_up_to_rpm: float | None
    unstable_speeds_rpm: np.ndarray
    checks: tuple

    def __post_init__(self):
        _freeze(self)

    @property
    def stable(self) -> bool:
        """Stable at every speed."""
        return self.first_unstable is None


def _plant_terms(model):
    """A(0), A_G (A(Ω) = A(0) + Ω A_G), the standstill plant and whether G is non-zero."""
    import scipy.linalg as sla

    from ..model.rotor import rotor_plant

    plant0 = rotor_plant(model, 0.0)
    nd = model.n_dofs
    G = model.G.toarray()
    AG = np.zeros_like(plant0.A)
    gyroscopic = bool(np.any(G))
    if gyroscopic:
        AG[nd:, nd:] = -sla.cho_solve(sla.cho_factor(model.M.toarray()), G)
    return plant0, AG, gyroscopic


def _zoh_along(plant0, AG, dt: float, W: np.ndarray, dofs=None):
    """The ZOH plants at the speeds W [rad/s]: ``at(j)``, a DiscreteStateSpace (Φ, Γ, no
    outputs) at W[j], as ``zoh_plant`` of A(0) + W[j] A_G, on one balancing (the top
    speed's, which depends on the magnitudes alone) and ``speed_expm.expm_along``."""
    import scipy.linalg as sla

    from ..discretise.realise import DiscreteStateSpace
    from .speed_expm import expm_along, isotropic_turn

    n, m = plant0.B.shape
    M0, M1 = np.zeros((n + m, n + m)), np.zeros((n + m, n + m))
    M0[:n, :n], M0[:n, n:] = plant0.A * dt, plant0.B * dt
    M1[:n, :n] = AG * dt
    _, (d, _) = sla.matrix_balance(M0 + W.max() * M1, permute=False, separate=True)
    ratio = d[None, :] / d[:, None]
    M0, M1 = M0 * ratio, M1 * ratio
    # an isotropic rotor: each exponential from its half (inputs paired as the DOFs)
    turn = isotropic_turn(M0, M1, dofs, float(W.max())) if dofs is not None else None
    exp_at = expm_along(M0, M1, W, turn=turn)

    def at(j: int):
        E = exp_at(np.array([j]))[0] / ratio
        return DiscreteStateSpace(E[:n, :n], E[:n, n:], np.zeros((0, n)),
                                  np.zeros((0, m)), dt)
    return at


def speed_range(model, loops, *, speeds_rpm, n_modes: int = DEFAULT_MODES) -> dict:
    """Each design's closed loop on the full model at every speed.

    Parameters
    ----------
    model : RotorModel
        The full FE model (its gyroscopic matrix G at 1 rad/s).
    loops : sequence of LoopSpec
        The designs.
    speeds_rpm : sequence of float
        The speeds [rpm] (sorted, each once).
    n_modes : int
        Oscillating modes reported at each speed (``analysis.modes``), plus one for each
        state of the controller and its delay.

    Returns
    -------
    dict of str to SpeedRange
        By controller type.

    Raises
    ------
    DesignError
        When a sampled loop cannot be closed (an ill-posed algebraic loop).
    """
    from dataclasses import replace

    from ..discretise import loop_matrix, zoh_plant
    from ..discretise.realise import DiscreteStateSpace
    from ..eigen_path import EigenPath
    from ..loop import close, measurement
    from ..loop_modes import quarter_turn, rotor_states, spectrum
    from ..model.rotor import RPM

    speeds = np.array(sorted(set(float(s) for s in speeds_rpm)))
    plant0, AG, gyroscopic = _plant_terms(model)
    states = rotor_states(plant0, model)
    n = plant0.n_states
    # what does not change with the speed: a continuous loop's standstill matrix (its
    # plant block at the controller's order), a sampled loop's measurement and delayed
    # controller
    standstill, measured, delayed, extra = {}, {}, {}, {}
    for spec in loops:
        K = spec.controller
        if spec.discrete is None:
            standstill[spec.kind] = close(K, plant0, projection=spec.projection).A
            extra[spec.kind] = K.order
        else:
            measured[spec.kind] = measurement(K, plant0, spec.projection)
            delayed[spec.kind] = spec.discrete.with_delay()
            extra[spec.kind] = delayed[spec.kind].A.shape[0]
    # the lowest n_modes, and one for each state the controller (and delay) adds
    reported = {kind: n_modes + k for kind, k in extra.items()}
    raw: dict[str, list] = {spec.kind: [] for spec in loops}
    # a sampled loop's ZOH plant at every speed: exp([[A(Ω), B], [0, 0]] T), interpolated
    # along the speed where that is exact to rounding (``speed_expm``), by sample time
    along = {dt: _zoh_along(plant0, AG, dt, speeds * RPM,
                            dofs=None if states is None else states.dofs) for dt in
             {spec.discrete.dt for spec in loops if spec.discrete is not None}} \
        if gyroscopic else {}
    # an isotropic loop's poles from its half (``loop_modes.QuarterTurn``): the quarter
    # turn of each design found once (its controller's J_k is the same at every speed)
    # and checked on the loop at each
    turns: dict = {}
    # and its half problem's eigen-decomposition followed along the speed from the
    # earlier speeds' eigenvectors (``eigen_path``)
    paths = {spec.kind: EigenPath() for spec in loops}

    def iso(kind, Acl, offset, W) -> dict:
        if kind not in turns:
            turns[kind] = (quarter_turn(Acl, states.dofs, offset=offset)
                           if states is not None and not states.planar else None)
        return {"isotropic": turns[kind] is not None, "turn": turns[kind],
                "path": paths[kind], "at": W}

    for j, rpm in enumerate(speeds):
        if not gyroscopic and raw and next(iter(raw.values())):
            for kind in raw:                       # the same loop at every speed
                point, index = raw[kind][0]
                raw[kind].append((replace(point, speed_rpm=float(rpm)), index))
            continue
        W = rpm * RPM
        zoh = {}                                   # by sample time: shared by the designs
        for spec in loops:
            kind = spec.kind
            if spec.discrete is None:
                Acl = standstill[kind].copy()
                Acl[extra[kind]:, extra[kind]:] += W * AG
                poles = spectrum(Acl, states, offset=extra[kind], **iso(kind, Acl,
                                                                           extra[kind], W))
            else:
                dt = spec.discrete.dt
                if dt not in zoh:
                    zoh[dt] = (along[dt](j) if dt in along else
                               zoh_plant(plant0.A + W * AG, plant0.B, np.zeros((0, n)),
                                         dt=dt))
                M = measured[kind]
                P = DiscreteStateSpace(zoh[dt].A, zoh[dt].B, M,
                                       np.zeros((M.shape[0], plant0.B.shape[1])), dt)
                Acl = loop_matrix(P, delayed[kind], measurement_sign=1.0)
                poles = spectrum(Acl, states, offset=0, dt=dt, **iso(kind, Acl, 0, W))
            raw[kind].append(_point(poles, states, float(rpm), reported[kind] + SPARE_MODES))
    return {spec.kind: _result(spec, speeds, raw[spec.kind], states, reported[spec.kind],
                               n + extra[spec.kind], gyroscopic) for spec in loops}


def _point(spec, states, rpm: float, window: int) -> tuple:
    """What the loop at one speed keeps: its lowest modes, least damped and unstable pole;
    and where the last two are among the modes (their positions, or None)."""
    osc = spec.oscillating[:window]
    modes = tuple(spec.pole(int(i), states) for i in osc)
    ld = spec.least_damped
    bad = spec.unstable
    worst = int(bad[0]) if bad.size else (None if spec.stable else spec.most_unstable)
    where = {int(i): k for k, i in enumerate(osc)}
    least = modes[where[ld]] if ld in where else spec.pole(ld, states)
    unstable = None if worst is None else (modes[where[worst]] if worst in where
                                           else spec.pole(worst, states))
    point = SpeedPoint(speed_rpm=rpm, stable=spec.stable, margin=spec.margin, modes=modes,
                       tracks=np.full(len(modes), -1, dtype=int), least_damped=least,
                       unstable=unstable, n_unstable=int(bad.size))
    return point, (where.get(ld), None if worst is None else where.get(worst))


def _result(spec: LoopSpec, speeds: np.ndarray, raw: list, states, n_modes: int,
            n_states: int, gyroscopic: bool) -> SpeedRange:
    """Track the modes, find the least damping and the first instability, check."""
    from dataclasses import replace

    from ..model.modes import track

    points = [p for p, _ in raw]
    indices = [i for _, i in raw]
    nd = states.n_dofs
    shapes = [np.array([m.shape for m in p.modes]).T.reshape(nd, -1) for p in points]
    lams = [np.array([m.eigenvalue for m in p.modes], dtype=complex) for p in points]
    ids = track(shapes, lams, weight=states.mass)
    points = [replace(p, tracks=i) for p, i in zip(points, ids)]
    S = len(points)
    # the least damping of every pole over the range, and the lowest unstable speed
    k_ld = int(np.argmin([p.least_damped.damping_ratio for p in points]))
    ld_track = _track_of(ids[k_ld], indices[k_ld][0])
    unstable_at = [k for k, p in enumerate(points) if not p.stable]
    k_un = unstable_at[0] if unstable_at else None
    un_track = None if k_un is None else _track_of(ids[k_un], indices[k_un][1])
    # the reported tracks: among the lowest n_modes somewhere, and the critical ones
    shown = {int(t) for i in ids for t in i[:n_modes]}
    shown |= {t for t in (ld_track, un_track) if t is not None}
    first: dict[int, tuple] = {}
    for k, (p, i) in enumerate(zip(points, ids)):
        for m, t in zip(p.modes, i):
            if int(t) in shown and int(t) not in first:
                first[int(t)] = (k, m.frequency_hz)
    modes = []
    for t in sorted(shown, key=lambda t: (first[t][0], first[t][1])):
        f, z, d = np.full(S, np.nan), np.full(S, np.nan), np.full(S, np.nan)
        w: list = [None] * S
        for k, (p, i) in enumerate(zip(points, ids)):
            hit = np.nonzero(i == t)[0]
            if hit.size:
                m = p.modes[int(hit[0])]
                f[k], z[k], d[k], w[k] = (m.frequency_hz, m.damping_ratio, m.log_decrement,
                                          m.whirl)
        whirling = [x for x in w if x in ("forward", "backward")]
        modes.append(TrackedMode(track=t, whirl=whirling[-1] if whirling else "planar",
                                 frequency_hz=f, damping_ratio=z, log_decrement=d,
                                 whirl_per_speed=tuple(w)))
    least = SpeedPole(float(speeds[k_ld]), points[k_ld].least_damped,
                      ld_track if ld_track in shown else None)
    first_unstable = (None if k_un is None else
                      SpeedPole(float(speeds[k_un]), points[k_un].unstable,
                                un_track if un_track in shown else None))
    up_to = float(speeds[k_un - 1]) if k_un else None
    d = spec.discrete
    result = SpeedRange(
        kind=spec.kind, speeds_rpm=speeds, sampled=d is not None,
        rate_hz=None if d is None else 1.0 / d.dt,
        delay_samples=None if d is None else d.delay_samples, n_states=n_states,
        gyroscopic=gyroscopic,
        points=tuple(points), modes=tuple(modes), least_damping=least,
        first_unstable=first_unstable, stable_up_to_rpm=up_to,
        unstable_speeds_rpm=speeds[unstable_at] if unstable_at else np.zeros(0),
        checks=())
    return replace(result, checks=(_check(result),))


def _track_of(ids: np.ndarray, index: int | None) -> int | None:
    return None if index is None else int(ids[index])


def _rpm(x: float) -> str:
    return f"{x:.6g}"


def _where(r: SpeedRange) -> str:
    span = (f"{_rpm(r.speeds_rpm[0])}-{_rpm(r.speeds_rpm[-1])} rpm"
            if r.speeds_rpm.size > 1 else f"{_rpm(r.speeds_rpm[0])} rpm")
    if not r.gyroscopic:
        span += " (no gyroscopic terms: the same loop at every speed)"
    loop = (f"sampled at {r.rate_hz:g} Hz with {r.delay_samples} sample"
            f"{'s' if r.delay_samples != 1 else ''} of delay" if r.sampled else "continuous")
    return f"{r.speeds_rpm.size} speed{'s' if r.speeds_rpm.size != 1 else ''}, {span}, {loop}"


def _track_text(t: int | None) -> str:
    return f" (track {t})" if t is not None else ""


def _stable_below(r: SpeedRange) -> str:
    """'stable up to 12,000 rpm', or 'stable only at 0 rpm' when only the first speed is."""
    if r.stable_up_to_rpm == r.speeds_rpm[0]:
        return f"stable only at {_rpm(r.stable_up_to_rpm)} rpm"
    return f"stable up to {_rpm(r.stable_up_to_rpm)} rpm"


def _check(r: SpeedRange) -> Check:
    """``speed_range_stable``: stable at every speed, or where and which mode is not."""
    if r.first_unstable is None:
        ld = r.least_damping
        return Check("speed_range_stable", True,
                     f"stable at every speed ({_where(r)}); least damping "
                     f"{ld.pole.damping_ratio:.4g} at {_rpm(ld.speed_rpm)} rpm: "
                     f"{ld.pole.text()}{_track_text(ld.track)}")
    fu = r.first_unstable
    below = f"{_stable_below(r)}, " if r.stable_up_to_rpm is not None else ""
    n_bad = r.unstable_speeds_rpm.size
    return Check("speed_range_stable", False,
                 f"the loop is unstable at {_rpm(fu.speed_rpm)} rpm ({below}unstable at "
                 f"{n_bad} of {r.speeds_rpm.size} speeds; {_where(r)}): "
                 f"{fu.pole.text()}{_track_text(fu.track)}")


# ------------------------------------------------------------------ the part's functions


def _loops(inp) -> list[LoopSpec]:
    """The designs that can be closed on the full rotor model, as LoopSpecs."""
    from ..design.registry import STATE_FEEDBACK, get

    sampled = inp.config.discretise is not None
    out = []
    for kind, ev in inp.designs.items():
        K = ev.controller
        if get(K.kind).family == STATE_FEEDBACK:
            if inp.projection is None:      # a balanced model's states are not physical
                continue
        elif inp.full_plant.Cy is None or not inp.full_plant.Cy.size:
            continue
        if sampled and kind not in inp.discrete:
            continue                          # not realised: its discretise check failed
        out.append(LoopSpec(kind=kind, controller=K, projection=inp.projection,
                            discrete=inp.discrete.get(kind) if sampled else None))
    return out


def applies(inp) -> bool:
    """Whether the part runs: a rotor, ``analysis:`` and a design to close on it.

    Parameters
    ----------
    inp : AnalysisInput
        What the earlier stages made.

    Returns
    -------
    bool
    """
    return (inp.rotor is not None and inp.config.analysis is not None
            and bool(_loops(inp)))


def run(inp) -> dict:
    """Every design's closed loop over the analysis speeds (``speed_range``).

    Parameters
    ----------
    inp : AnalysisInput
        What the earlier stages made.

    Returns
    -------
    dict of str to SpeedRange
        By controller type.
    """
    a = inp.config.analysis
    return speed_range(inp.rotor, _loops(inp), speeds_rpm=a.speeds,
                       n_modes=min(a.modes or DEFAULT_MODES, inp.rotor.n_dofs))


def _num(x) -> float | None:
    """A float for JSON: None for NaN or infinity."""
    return float(x) if x is not None and math.isfinite(x) else None


def _configured(x: float) -> int | float:
    return int(x) if float(x).is_integer() and abs(x) < 2 ** 53 else float(x)


def _pole_summary(sp: SpeedPole) -> dict:
    p = sp.pole
    return {"speed_rpm": _configured(sp.speed_rpm), "frequency_hz": _num(p.frequency_hz),
            "natural_frequency_hz": _num(p.natural_frequency_hz),
            "damping_ratio": _num(p.damping_ratio), "log_decrement": _num(p.log_decrement),
            "real_part_per_s": _num(p.eigenvalue.real), "oscillating": p.oscillating,
            "whirl": p.whirl, "station_m": _num(p.station_m), "place": p.place,
            "mode": sp.track}


def summary(result: SpeedRange) -> dict:
    """design.json's ``analysis.speed_range`` of one controller.

    Parameters
    ----------
    result : SpeedRange
        The controller's loop over the speed range.

    Returns
    -------
    dict
        ``speeds_rpm``, ``sampled`` (and the rate and delay), ``stable``,
        ``unstable_speeds_rpm``, ``least_damping`` {ratio, log_decrement, speed_rpm,
        frequency_hz, mode, whirl, station_m, place}, ``first_unstable`` (null, or
        {speed_rpm, stable_up_to_rpm, frequency_hz, damping_ratio, real_part_per_s,
        whirl, station_m, place, mode}), ``checks`` (``speed_range_stable``), ``modes`` (per tracked mode: its number, whirl,
        frequency_hz, damping_ratio and log_decrement per speed, null where it is not
        tracked) and the method.
    """
    ld = _pole_summary(result.least_damping)
    ld = {"ratio": ld.pop("damping_ratio"), **ld}
    fu = None
    if result.first_unstable is not None:
        fu = _pole_summary(result.first_unstable)
        fu["stable_up_to_rpm"] = (None if result.stable_up_to_rpm is None
                                  else _configured(result.stable_up_to_rpm))
    lst = lambda a: [_num(x) for x in a]  # noqa: E731
    return {
        "speeds_rpm": [_configured(s) for s in result.speeds_rpm],
        "gyroscopic": result.gyroscopic,
        "sampled": result.sampled, "rate_hz": result.rate_hz,
        "delay_samples": result.delay_samples, "closed_loop_states": result.n_states,
        "stable": result.stable,
        "unstable_speeds_rpm": [_configured(s) for s in result.unstable_speeds_rpm],
        "least_damping": ld, "first_unstable": fu,
        "checks": [{"name": c.name, "passed": c.passed, "detail": c.detail}
                   for c in result.checks],
        "modes": [{"mode": m.track, "whirl": m.whirl, "frequency_hz": lst(m.frequency_hz),
                   "damping_ratio": lst(m.damping_ratio),
                   "log_decrement": lst(m.log_decrement),
                   "whirl_per_speed": list(m.whirl_per_speed)} for m in result.modes],
        "method": ("the fixed controller on the full model with its gyroscopic terms at "
                   "each speed; every pole read on the plant part of its eigenvector "
                   "(sampled: s = (ln z + 2 pi j k)/T on the branch of the mode's own "
                   "frequency); modes tracked across speeds by shape (mass-weighted MAC, "
                   "Hungarian assignment), not in frequency order; least damping over "
                   "every pole"),
    }


def plot_data(results: dict, inp) -> dict:
    """What ``plots.speed_range_plots`` draws: per controller, each tracked mode's
    frequency and damping against speed, the 1x line, the least damped and first
    unstable pole.

    Parameters
    ----------
    results : dict of str to SpeedRange
        The part's results.
    inp : AnalysisInput
        Unused (the results hold what is drawn).

    Returns
    -------
    dict of str to dict
        By controller type.
    """
    out = {}
    for kind, r in results.items():
        rpm = [float(s) for s in r.speeds_rpm]
        lines = []
        for m in r.modes:
            ok = np.isfinite(m.frequency_hz)
            f0 = float(m.frequency_hz[ok][0])
            lines.append({"label": f"{f0:.4g} Hz at {_rpm(rpm[int(np.argmax(ok))])} rpm, "
                                   f"{m.whirl} (track {m.track})", "whirl": m.whirl,
                          "rpm": [x for x, g in zip(rpm, ok) if g],
                          "frequency_hz": m.frequency_hz[ok].tolist(),
                          "damping_ratio": m.damping_ratio[ok].tolist()})
        top = max(rpm) if rpm else 0.0
        freqs = [f for l in lines for f in l["frequency_hz"] if f > 0]
        fmax = max(freqs, default=0.0)
        log_f = bool(freqs) and fmax > 20 * min(freqs)
        zmin = min((z for l in lines for z in l["damping_ratio"]), default=0.0)
        zmax = max((z for l in lines for z in l["damping_ratio"]), default=1.0)
        # the 1x line up to the top speed or the highest frequency (from the lowest
        # non-zero speed on a logarithmic axis)
        low = min([x for x in rpm if x > 0], default=top) if log_f else 0.0
        high = min(top, 60.0 * fmax * 1.05)
        ld, fu = r.least_damping, r.first_unstable
        loop = (f"sampled at {r.rate_hz:g} Hz, {r.delay_samples} sample"
                f"{'s' if r.delay_samples != 1 else ''} of delay" if r.sampled
                else "continuous")
        out[kind] = {
            "title": f"{kind}: closed loop over the speed range ({loop})",
            "lines": lines,
            "synchronous": ([low, high], [low / 60.0, high / 60.0]) if high > low else None,
            "frequency_scale": "log" if log_f else "linear",
            # ζ from -1 to 1 beside the 0.002 of a structural mode: linear within ±1e-3
            "damping_linear_within": 1e-3,
            "damping_limits": (min(-1e-3, 2 * zmin) if zmin < 0 else -1e-3,
                               min(1.0, max(3 * zmax, 1e-2))),
            "least": (ld.speed_rpm, ld.pole.frequency_hz, ld.pole.damping_ratio,
                      f"least damping {ld.pole.damping_ratio:.3g} at "
                      f"{ld.pole.frequency_hz:.4g} Hz, {_rpm(ld.speed_rpm)} rpm"),
            "unstable": None if fu is None else (
                fu.speed_rpm, fu.pole.frequency_hz,
                f"unstable from {_rpm(fu.speed_rpm)} rpm"),
            "speed_label": "speed [rpm]",
            "frequency_label": "damped natural frequency [Hz]",
            "damping_label": "damping ratio ζ [-]",
        }
    return out


def lines(results: dict) -> list[str]:
    """The terminal lines: one per controller.

    Parameters
    ----------
    results : dict of str to SpeedRange
        The part's results.

    Returns
    -------
    list of str
    """
    out = []
    for kind, r in results.items():
        head = f"speed range {kind}: {_where(r)}: "
        if r.first_unstable is None:
            ld = r.least_damping
            out.append(head + f"stable; least damping {ld.pole.damping_ratio:.4g}"
                       + (f" (log. decrement {ld.pole.log_decrement:.3g})"
                          if math.isfinite(ld.pole.log_decrement) else "")
                       + f" at {_rpm(ld.speed_rpm)} rpm, {ld.pole.text()}"
                       + _track_text(ld.track))
        else:
            fu = r.first_unstable
            below = (f" ({_stable_below(r)})" if r.stable_up_to_rpm is not None
                     else "")
            out.append(head + f"UNSTABLE at {_rpm(fu.speed_rpm)} rpm{below}: "
                       f"{fu.pole.text()}{_track_text(fu.track)}")
    return out


def headline(result: SpeedRange) -> list:
    """The figures signed off: stable over the range (or where not) and the least
    damping, where (the numbers of design.json's ``analysis.speed_range``).

    Parameters
    ----------
    result : SpeedRange
        One controller's loop over the speed range.

    Returns
    -------
    list of Headline
    """
    from . import Headline

    s = summary(result)
    r = result
    span = (f"{_rpm(r.speeds_rpm[0])}-{_rpm(r.speeds_rpm[-1])} rpm"
            if r.speeds_rpm.size > 1 else f"{_rpm(r.speeds_rpm[0])} rpm")
    if s["stable"]:
        stable = f"yes ({r.speeds_rpm.size} speeds, {span})"
    else:
        fu = s["first_unstable"]
        stable = (f"NO: unstable from {_rpm(fu['speed_rpm'])} rpm, "
                  f"{r.first_unstable.pole.text()} ({span})")
    ld = s["least_damping"]
    f = ld["frequency_hz"]
    return [Headline("stable over the speed range", s["stable"], "-", stable,
                     gate="speed_range_stable"),
            Headline("least damping over speed", ld["ratio"], "-",
                     f"{ld['ratio']:.3g}" + (f" at {f:.4g} Hz" if f is not None else "")
                     + f", {_rpm(ld['speed_rpm'])} rpm")]
