"""What to change when an LMI synthesis fails: advice from the plant itself (issue 11).

A failed H∞ or H2/H∞ design (``hinf.hinf``, ``mixed.h2hinf``) raises ``DesignError``
with the attempts it made and their outcomes (``Attempts``) and what to change for this
plant (``advice``):

- **lightly damped modes**: complex poles of the synthesis plant with ζ below
  ``LIGHT_DAMPING`` (the weights' poles are real, so these are the rotor's): with ζ ≈ 3e-5
  their poles sit within 3e-5·ω of the imaginary axis, which the solver's tolerances
  (1e-6..1e-8 relative) and the Hamiltonian's eigenvalue test resolve poorly; the advice
  names the least damped ones (ζ, frequency) and the keys that change them
  (``rotor.damping.modal``, ``reduce.modes``);
- **a wide frequency range**: pole magnitudes spread over more than ``WIDE_SPREAD``
  (e.g. an almost-integrating W1 at 0.4 rad/s and a mode at 10 kHz): even frequency
  scaled, the LMI data then span that ratio; fewer modes, or weights with corners closer
  to the bandwidth;
- **unscaled signals**: a synthesis plant whose control inputs are in amperes or newtons
  and whose measurements are in volts (``scaling: none``), where the mixed-sensitivity
  weights compare them with numbers near 1; with 1 V/m sensors a stabilising K·S is
  1e3-1e4 A/V, and γ comes out in the hundreds or thousands: ``scaling: machine``;
- **a large γ** (above ``LARGE_GAMMA``): the weights ask for far more than the plant
  allows; relax them (or scale, above);
- **the other method**: ``controller.method: riccati`` on a regular plant, the other
  ``controller.hinf.gamma_search``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: damping ratio below which a mode is named as lightly damped [-]
LIGHT_DAMPING = 1e-3
#: the modal damping the advice proposes [-] (a typical steel rotor's structural damping)
PROPOSED_DAMPING = 1e-3
#: ratio of the largest to the smallest nonzero pole magnitude called wide
WIDE_SPREAD = 1e6
#: a γ above which the weights are called far from what the plant allows
LARGE_GAMMA = 100.0
#: units of unscaled control inputs and measurements
PHYSICAL_INPUT_UNITS = ("A", "N")
PHYSICAL_OUTPUT_UNITS = ("V",)


@dataclass
class Attempts:
    """The steps a synthesis tried, in order, with their outcomes (mutable: filled in
    as the synthesis runs; frozen into the error message).

    Parameters
    ----------
    steps : list of str
        One line per step: what was tried, and what came of it.
    """

    steps: list = field(default_factory=list)

    def add(self, what: str, outcome: str) -> None:
        """Record a step.

        Parameters
        ----------
        what : str
            What was tried.
        outcome : str
            What came of it.
        """
        self.steps.append(f"{what}: {outcome}")

    def text(self) -> str:
        """The steps as one numbered sentence."""
        return "; ".join(f"({k}) {s}" for k, s in enumerate(self.steps, start=1))


def _hz(f: float) -> str:
    return f"{f / 1e3:.3g} kHz" if f >= 1e3 else f"{f:.3g} Hz"


def light_modes(A: np.ndarray, *, below: float = LIGHT_DAMPING, count: int = 3) -> list:
    """The least damped stable complex poles of A, 0 ≤ ζ < ``below`` (unstable ones, ζ < 0,
    are not lightly damped modes).

    Parameters
    ----------
    A : (n, n) ndarray
        A state matrix [1/s].
    below : float
        The damping ratio limit [-].
    count : int
        At most this many, least damped first.

    Returns
    -------
    list of (float, float)
        (ζ [-], natural frequency [Hz]) of each, one per conjugate pair.
    """
    lam = np.linalg.eigvals(np.asarray(A, dtype=float))
    mag = np.abs(lam)
    out = []
    for l, m in zip(lam, mag):
        if l.imag <= 1e-9 * max(m, 1e-300):            # one of each pair; no real roots
            continue
        zeta = float(-l.real / m)
        if 0.0 <= zeta < below:                        # stable, lightly damped
            out.append((zeta, float(m / (2 * np.pi))))
    return sorted(out)[:count]


def advice(P, *, gamma: float | None = None, method: str = "lmi",
           gamma_search: str | None = None, regular: bool | None = None) -> list[str]:
    """What to change for this plant, most likely cause first.

    Parameters
    ----------
    P : GeneralizedPlant
        The plant the synthesis ran on (physical frequency, before any solver scaling).
    gamma : float, optional
        The optimal or best γ found, if any.
    method : str
        The method that failed (``lmi``, ``riccati``; ``h2hinf`` for a mixed design).
    gamma_search : str, optional
        The γ search that was asked for (``hamiltonian``, ``lmi``).
    regular : bool, optional
        Whether D12 and D21 have full rank (``method: riccati`` applies).

    Returns
    -------
    list of str
        One concrete change per line.
    """
    out = []
    light = light_modes(P.A)
    if light:
        modes = ", ".join(f"ζ = {z:.2g} at {_hz(f)}" for z, f in light)
        out.append(f"the plant has modes with {modes}: add rotor.damping.modal: "
                   f"{PROPOSED_DAMPING:g} (or rayleigh damping) if the rotor has that much, "
                   f"or retain fewer modes (reduce.modes) so that the design plant holds "
                   f"only the modes the controller must act on")
    mag = np.abs(np.linalg.eigvals(np.asarray(P.A, dtype=float)))
    mag = mag[mag > 0]
    if mag.size and mag.max() / mag.min() > WIDE_SPREAD:
        out.append(f"the poles span {mag.min():.3g} to {mag.max():.3g} rad/s "
                   f"({np.log10(mag.max() / mag.min()):.0f} decades): retain fewer modes "
                   f"(reduce.modes), or move the weights' corners (W1's dc_gain, "
                   f"steady_state_error) closer to the bandwidth")
    unscaled = (any(u in PHYSICAL_INPUT_UNITS for u in P.u_units)
                and any(y in PHYSICAL_OUTPUT_UNITS for y in P.y_units))
    if unscaled:
        out.append("the signals are unscaled (control inputs in "
                   f"{'/'.join(sorted(set(P.u_units)))}, measurements in "
                   f"{'/'.join(sorted(set(P.y_units)))}) while the weights compare them with "
                   "numbers near 1 (with 1 V/m sensors a stabilising K·S is about 1e3-1e4 "
                   "A/V): use scaling: machine with weights stated as requirements "
                   "(bandwidth_hz, max_current_a)")
    if gamma is not None and np.isfinite(gamma) and gamma > LARGE_GAMMA:
        out.append(f"γ ≈ {gamma:.3g}: the weights ask for far more than the plant allows "
                   f"(‖[W1 S; W2 KS; W3 T]‖∞ ≤ 1 is the goal); relax W1 (a lower "
                   f"bandwidth) or W2 (a larger max_current_a)")
    if method == "lmi" and regular:
        out.append("try controller.method: riccati (python-control hinfsyn and SLICOT: "
                   "the plant is regular)")
    if gamma_search in ("hamiltonian", "lmi"):
        other = "lmi" if gamma_search == "hamiltonian" else "hamiltonian"
        out.append(f"try controller.hinf.gamma_search: {other}")
    if not out:
        out.append("raise controller.gamma_margin (a larger back-off from the optimum "
                   "gives better conditioned controllers)")
    return out


def failure_message(head: str, attempts: Attempts, hints: list[str]) -> str:
    """The message of a failed synthesis: what failed, what was tried, what to change.

    Parameters
    ----------
    head : str
        What failed, and the last reason.
    attempts : Attempts
        What was tried.
    hints : list of str
        ``advice``.

    Returns
    -------
    str
    """
    tried = f"; tried: {attempts.text()}" if attempts.steps else ""
    return f"{head}{tried}. What to change: " + "; ".join(hints)
