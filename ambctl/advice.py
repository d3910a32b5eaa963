"""What to change when a rotor design is at risk or fails: advice a user can act on.

- ``bandwidth_warning``: a requirement bandwidth (``weights.bandwidth_hz``) below twice
  the unstable pole of the bearings' negative stiffness. An AMB rotor's rigid-body
  modes are unstable real roots p = sqrt(-k_s/m) (per mode: the negative stiffness over
  the modal mass); a loop with a real unstable pole p needs a crossover above about 2p
  (Skogestad & Postlethwaite [1]_, §5.9: "we need ω_c > 2p approximately"), so a
  bandwidth below p cannot be reached and one below 2p leaves little margin.
- ``current_warning``: a requirement ``weights.max_current_a`` below twice the current
  per air gap that only cancels a bearing's negative stiffness, |k_s| h0 / k_i.
- ``culprit_mode``: the full model's undamped mode (of (M, K), K with the bearings'
  negative stiffness: the modes ``reduce: {method: modal}`` retains, lowest first)
  that an unstable closed-loop pole is made of, by its M-weighted participation in the
  pole's plant part, and the ``reduce.modes`` that retains it.
- ``mode_advice``: the failure text of a loop that the reduced design held but the full
  model (``full_model_stable``) or the sampled loop with the DSP's delay
  (``sampled_loop_stable``) loses: the mode [Hz], the delay's phase lag there [deg],
  and what to change.

References
----------
.. [1] S. Skogestad and I. Postlethwaite, Multivariable Feedback Control: Analysis and
   Design, Wiley, 1996 (1st ed.), §5.9 (limitations imposed by RHP poles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: the crossover a loop with a real unstable pole p needs, as a multiple of p (S&P §5.9)
UNSTABLE_POLE_RATIO = 2.0
#: a mode counts as the culprit when its participation is at least this share of the
#: largest participation among all modes
PARTICIPATION_SHARE = 0.25
#: how the design.json notes that the terminal prints as warnings start
WARNING = "warning: "


def unstable_pole_hz(A) -> float | None:
    """The largest unstable real root of a plant, as a frequency.

    Parameters
    ----------
    A : (n, n) ndarray
        The plant's state matrix [1/s].

    Returns
    -------
    float or None
        max p / 2π [Hz] over the real eigenvalues p > 0 (|Im| ≤ 1e-6 |p|); None when
        there is none.
    """
    lam = np.linalg.eigvals(np.asarray(A, dtype=float))
    real = lam[(lam.real > 0) & (np.abs(lam.imag) <= 1e-6 * np.abs(lam))]
    return float(real.real.max()) / (2 * math.pi) if real.size else None


def bandwidth_warning(cfg, plant) -> str:
    """A warning when the requirement bandwidth is below twice the unstable pole.

    Parameters
    ----------
    cfg : Config
        A rotor config with requirement weights (``weights.bandwidth_hz``).
    plant : Plant
        The design plant (its unstable real roots are the bearings' negative stiffness).

    Returns
    -------
    str
        The warning (starting with ``WARNING``), or "" when there is nothing to say.
    """
    w = cfg.weights
    bw = getattr(w, "bandwidth_hz", None) if w is not None else None
    if bw is None or cfg.rotor is None:
        return ""
    fp = unstable_pole_hz(plant.A)
    if fp is None or bw >= UNSTABLE_POLE_RATIO * fp:
        return ""
    need = UNSTABLE_POLE_RATIO * fp
    roll = getattr(w, "roll_off_hz", None)
    roll_text = (f", and weights.roll_off_hz above it (now {roll:g} Hz)"
                 if roll is not None and roll <= 2 * need else "")
    where = "below" if bw < fp else f"less than {UNSTABLE_POLE_RATIO:g} x"
    return (f"{WARNING}weights.bandwidth_hz = {bw:g} Hz is {where} the unstable pole of the "
            f"bearings' negative stiffness, {fp:.4g} Hz (the rigid-body root "
            f"sqrt(-k_s/m) = {2 * math.pi * fp:.4g} 1/s): an AMB loop must cross over "
            f"above it, with margin (about {UNSTABLE_POLE_RATIO:g} x, Skogestad & "
            f"Postlethwaite §5.9); set weights.bandwidth_hz to at least {need:.3g} Hz"
            f"{roll_text}")


#: the controller's current per air gap near crossover, as a multiple of the current
#: that only cancels the negative stiffness (a stiffness of 2-3 |k_s| is usual)
CURRENT_RATIO = 2.0


def current_warning(cfg) -> str:
    """A warning when ``weights.max_current_a`` cannot hold the negative stiffness.

    With the machine scaling, ``max_current_a`` is the controller's current for a
    displacement of one air gap h0 at high frequency. Cancelling a bearing's negative
    stiffness alone takes |k_s| h0 / k_i per air gap (for a bias given as force, gap and
    current: k_i = 4 p0/i0, k_s = -4 p0/h0, so exactly the bias current i0); a stable
    loop needs about ``CURRENT_RATIO`` times that near crossover, which a W2 that limits
    |KS| to max_current_a forbids (the design's γ then rises above 1).

    Parameters
    ----------
    cfg : Config
        A rotor config with requirement weights and machine scaling.

    Returns
    -------
    str
        The warning (starting with ``WARNING``), or "".
    """
    from .design.scaling import scaling_mode
    from .model.rotor import bearing_coefficients

    w = cfg.weights
    amax = getattr(w, "max_current_a", None) if w is not None else None
    if amax is None or cfg.rotor is None or scaling_mode(cfg) != "machine":
        return ""
    need = []
    for b in cfg.rotor.bearings:
        if b.bias is None:
            continue
        k_i, k_s = bearing_coefficients(b)
        need.append((abs(k_s) * b.bias.gap / k_i, b.name, k_i, k_s, b.bias.gap))
    if not need:
        return ""
    i_c, name, k_i, k_s, h0 = max(need)
    if amax >= CURRENT_RATIO * i_c:
        return ""
    return (f"{WARNING}weights.max_current_a = {amax:g} A (the controller's current per air "
            f"gap of displacement above roll_off_hz) is less than {CURRENT_RATIO:g} x the "
            f"{i_c:.3g} A per air gap that only cancels bearing {name}'s negative stiffness "
            f"(|k_s| h0 / k_i = {abs(k_s):.3g} N/m x {h0 * 1e3:.3g} mm / {k_i:.3g} N/A): a "
            f"stable loop needs about {CURRENT_RATIO:g}-3 x that near crossover; set "
            f"weights.max_current_a to at least {CURRENT_RATIO * i_c:.3g} A, or roll_off_hz "
            f"well above the bandwidth")


@dataclass(frozen=True)
class Culprit:
    """The full model's undamped mode an unstable loop pole is made of.

    Parameters
    ----------
    frequency_hz : float
        sqrt(λ)/2π of the mode of (M, K) [Hz] (K with the negative stiffness; NaN for an
        unstable rigid root).
    index : int
        Its place among the modes, lowest first (1-based), as ``reduce.modes`` counts.
    modes_to_retain : int
        The ``reduce.modes`` that retains it (and its twin in the other plane).
    share : float
        Its participation over the largest one [-].
    """

    frequency_hz: float
    index: int
    modes_to_retain: int
    share: float


def culprit_mode(shape, M, K, *, skip: int = 0) -> Culprit | None:
    """The undamped mode of (M, K) with the largest participation in a loop pole.

    Parameters
    ----------
    shape : (ndof,) ndarray of complex
        The plant part q of the pole's eigenvector (``LoopPole.shape``).
    M, K : (ndof, ndof) ndarray
        The full model's mass and stiffness (with the bearings' negative stiffness).
    skip : int
        The modes already retained (the lowest ``skip``), not named.

    Returns
    -------
    Culprit or None
        The mode not among the first ``skip`` whose participation |ψᵢᵀ M q| (ψᵢ
        M-normalised) is largest, when it is at least ``PARTICIPATION_SHARE`` of the
        largest of all; None otherwise (the pole is made of retained modes).
    """
    import scipy.linalg as sla

    q = np.asarray(shape, dtype=complex)
    if q.size == 0 or q.size != M.shape[0]:
        return None
    w2, Psi = sla.eigh(K, M)
    c = np.abs(Psi.T @ (M @ q))
    top = float(c.max()) if c.size else 0.0
    if not top > 0 or skip >= c.size:
        return None
    i = skip + int(np.argmax(c[skip:]))
    if c[i] < PARTICIPATION_SHARE * top:
        return None
    f = math.sqrt(w2[i]) / (2 * math.pi) if w2[i] > 0 else float("nan")
    # its twin in the other plane (the same frequency to 1e-6) is retained with it
    n = int(np.sum(w2 <= w2[i] + 1e-6 * abs(w2[i])))
    return Culprit(frequency_hz=f, index=i + 1, modes_to_retain=n, share=float(c[i] / top))


#: the modes a reduced model should keep: those below this multiple of roll_off_hz (where
#: the controller's gain has fallen by about this factor squared at most)
RETAIN_ROLL_OFF_RATIO = 2.0


def modes_to_retain(full, up_to_hz: float) -> int:
    """The ``reduce.modes`` that keeps every undamped mode of (M, K) up to a frequency.

    Parameters
    ----------
    full : Plant
        The full model (M, K with the bearings' negative stiffness).
    up_to_hz : float
        The highest frequency to keep [Hz].

    Returns
    -------
    int
        The number of modes with λ ≤ (2π up_to_hz)², the unstable rigid roots (λ < 0)
        included, as ``reduce: {method: modal}`` counts them.
    """
    import scipy.linalg as sla

    w2 = sla.eigh(full.K, full.M, eigvals_only=True)
    return int(np.sum(w2 <= (2 * math.pi * up_to_hz) ** 2))


def _retain_text(cfg, culprit: Culprit, full) -> str:
    r = cfg.reduce
    if r is None:
        return ""
    n = culprit.modes_to_retain
    roll = getattr(cfg.weights, "roll_off_hz", None) if cfg.weights is not None else None
    extra = ""
    if roll is not None:
        upto = modes_to_retain(full, RETAIN_ROLL_OFF_RATIO * roll)
        if upto > n:
            n = upto
            extra = (f"; {n} keeps every mode below {RETAIN_ROLL_OFF_RATIO:g} x "
                     f"roll_off_hz = {RETAIN_ROLL_OFF_RATIO * roll:g} Hz")
    if r.method == "modal":
        if r.modes is not None and n <= r.modes:
            return ""
        return f"retain it in the reduced model: reduce.modes: {n} (now {r.modes}){extra}"
    return (f"retain it in the reduced model: reduce: {{method: modal, modes: {n}}} (the "
            f"{r.method} reduction does not keep it)")


def mode_advice(cfg, pole, full, *, sampled: bool, delay=None) -> str:
    """What to change when a loop the design held is unstable on the full model.

    Parameters
    ----------
    cfg : Config
        The config (``reduce``, ``discretise``, ``weights``).
    pole : LoopPole
        The most unstable pole, with its plant part (``loop_modes``).
    full : Plant
        The full model (M, K: its undamped modes).
    sampled : bool
        True for the sampled loop with the DSP's delay (``sampled_loop_stable``), False
        for the continuous full-model loop (``full_model_stable``).
    delay : DelayModel, optional
        Whether the design saw the delay (``design.delay``).

    Returns
    -------
    str
        A sentence (no leading separator), or "" when there is nothing to add.
    """
    from .design.delay import delay_seconds, phase_lag_deg

    f = pole.frequency_hz
    culprit = None
    if full is not None and full.M is not None and full.K is not None:
        r = cfg.reduce
        kept = r.modes if (r is not None and r.method == "modal" and r.modes) else 0
        culprit = culprit_mode(pole.shape, full.M, full.K, skip=kept)
        if culprit is not None and not np.isfinite(culprit.frequency_hz):
            culprit = None
    mode_hz = culprit.frequency_hz if culprit is not None else f
    parts = []
    if culprit is not None:
        modal = cfg.reduce is not None and cfg.reduce.method == "modal"
        parts.append(f"it is mostly the full model's {culprit.frequency_hz:.4g} Hz mode "
                     f"(mode {culprit.index} of (M, K)"
                     + (", not in the reduced model)" if modal else ")"))
    d = cfg.discretise
    todo = []
    if sampled and d is not None:
        tau = delay_seconds(d.rate_hz, d.delay_samples)
        parts.append(f"the DSP's lag (delay_samples + 1/2)/rate_hz = {tau * 1e6:.4g} µs is "
                     f"{float(phase_lag_deg(mode_hz, tau)):.3g}° of phase at "
                     f"{mode_hz:.4g} Hz, which the continuous design did not have")
        if delay is None or not getattr(delay, "applied", False):
            todo.append("design for it: discretise.design_for_delay: true")
        todo.append(f"a higher discretise.rate_hz (now {d.rate_hz:g})")
    w = cfg.weights
    if getattr(w, "bandwidth_hz", None) is not None:
        roll = w.roll_off_hz
        if roll is None or roll >= 0.5 * mode_hz:
            todo.append(f"weights.roll_off_hz below the mode, about {0.5 * mode_hz:.3g} Hz"
                        + (f" (now {roll:g})" if roll is not None else ""))
    elif not sampled:
        todo.append("more roll-off below the mode (W2)")
    if culprit is not None:
        retain = _retain_text(cfg, culprit, full)
        if retain:
            todo.append(retain)
    if todo:
        parts.append("to fix it: " + "; or ".join(todo))
    return "; ".join(parts)
