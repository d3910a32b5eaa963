"""What a golden file (tests/golden/<config>.json) holds, and how two of them are compared.

Used by tests/test_configs.py (a fresh run against the stored file) and by
tests/golden/regenerate.py (the stored file against a fresh run, printed for review).

Only well-defined quantities are stored (STYLE.md §6):

- ``modes_hz``: natural frequencies at each analysis speed, ascending;
- ``reduction_response_error``: the reduced model's peak relative response error;
- state feedback (LQR): the gain, compared relative to max|G|; the costs J and J_sim;
  the closed-loop poles, stored sorted (real part, then imaginary) and compared as a set
  on the scale of the largest pole;
- the decentralised PID: its order and its gains per axis (kp, ki, kd), each gain
  compared on the scale of its largest axis;
- output feedback (H∞, mixed H2/H∞): the controller's order; γ_optimal (the LMI optimum)
  and γ_bound (the bound the controller was built for), to the SDP's accuracy; their
  ratio, which is the back-off step and exact; γ_riccati when the baseline ran; the H2
  bound of a mixed design.

Not stored: a rebuilt controller's achieved γ and H2 norm. They depend on the path of
the conditioning SDP (gap tolerance 1e-3) and moved by 1e-4 between BLAS kernels;
tests/test_configs.py checks instead that they lie within their bounds.
"""

from __future__ import annotations

import math

import numpy as np

from ambctl.design.registry import OUTPUT_FEEDBACK, get

from tolerances import (
    GOLDEN_REL,
    H2_BOUND_REL,
    RICCATI_GAMMA_REL,
    SDP_GAMMA_REL,
    deviation,
    pole_deviation,
)

#: relative tolerance of the peak response error: a maximum over a fixed frequency grid
#: of ratios of solves near lightly damped resonances; measured spread 1e-8 (example 2)
RESPONSE_ERROR_REL = 1e-6
#: γ_bound / γ_optimal is 1 + step * margin, computed by one multiplication
BACKOFF_REL = 1e-12


def golden(result) -> dict:
    """The golden values of one pipeline run (``ambctl.pipeline.run(..., until="simulate")``).

    Parameters
    ----------
    result : ambctl.pipeline.RunResult
        A run up to the simulate stage.

    Returns
    -------
    dict
        JSON-ready values, as stored in tests/golden/<config>.json.
    """
    out = {}
    if result.modes:
        out["modes_hz"] = [[m.natural_frequency_hz for m in ms.modes] for ms in result.modes]
    if result.reduced is not None:
        out["reduction_response_error"] = result.reduced.response_error
    out["designs"] = {}
    for kind, ev in result.designs.items():
        if get(kind).family == OUTPUT_FEEDBACK and not hasattr(ev.design, "gamma_optimal"):
            # the decentralised PID: its order and its gains per axis (kp, ki, kd), from
            # the tuning rule's closed forms on the condensed model
            gains = [[ax.kp, ax.ki, ax.kd] for ax in ev.design.axes]
            out["designs"][kind] = {"order": ev.controller.order, "pid_gains": gains}
            continue
        if get(kind).family == OUTPUT_FEEDBACK:   # an output-feedback (H∞) design
            h = ev.design
            d = {"gamma_optimal": h.gamma_optimal, "gamma_bound": h.gamma_bound,
                 "order": ev.controller.order}
            if h.gamma_riccati is not None:
                d["gamma_riccati"] = h.gamma_riccati
            if h.h2_bound is not None:
                d["h2_bound"] = h.h2_bound
            out["designs"][kind] = d
            continue
        poles = np.sort_complex(np.asarray(ev.poles, dtype=complex))
        d = {"gain": ev.design.gain.tolist(),
             "J": None if ev.cost is None else ev.cost.J,
             "poles_re": poles.real.tolist(), "poles_im": poles.imag.tolist()}
        if kind in result.simulations:
            d["J_sim"] = result.simulations[kind].J_sim
        out["designs"][kind] = d
    return out


def _rel(a, b) -> float:
    if a is None or b is None:
        return 0.0 if a is b else math.inf
    if a == b:                                    # also inf == inf
        return 0.0
    return abs(a - b) / abs(b) if b != 0 else abs(a - b)


def _ratio(d: dict) -> float | None:
    g, opt = d.get("gamma_bound"), d.get("gamma_optimal")
    return None if g is None or not opt else g / opt


def compare(new: dict, ref: dict) -> list[tuple[str, float, float]]:
    """Every golden quantity of ``new`` against ``ref``.

    Parameters
    ----------
    new, ref : dict
        Golden values (``golden``), ``ref`` setting the scales.

    Returns
    -------
    list of (str, float, float)
        (name, deviation, tolerance) for each quantity; the deviation is relative to
        the quantity's scale, inf for a quantity present in only one of them or of
        another shape.
    """
    rows = []
    if "modes_hz" in ref or "modes_hz" in new:
        got, want = new.get("modes_hz"), ref.get("modes_hz")
        if got is None or want is None or len(got) != len(want):
            rows.append(("modes_hz", math.inf, GOLDEN_REL))
        else:
            for i, (a, b) in enumerate(zip(got, want)):
                # each speed's frequencies on the scale of its highest one
                rows.append((f"modes_hz[{i}]", deviation(a, b), GOLDEN_REL))
    if "reduction_response_error" in ref or "reduction_response_error" in new:
        rows.append(("reduction_response_error",
                     _rel(new.get("reduction_response_error"),
                          ref.get("reduction_response_error")), RESPONSE_ERROR_REL))
    designs_new, designs_ref = new.get("designs", {}), ref.get("designs", {})
    for kind in sorted(set(designs_new) | set(designs_ref)):
        if kind not in designs_new or kind not in designs_ref:
            rows.append((kind, math.inf, 0.0))
            continue
        a, b = designs_new[kind], designs_ref[kind]
        if "pid_gains" in b:
            rows.append((f"{kind}.order", 0.0 if a.get("order") == b.get("order")
                         else math.inf, 0.0))
            got, want = a.get("pid_gains"), b["pid_gains"]
            for j, gain in enumerate(("kp", "ki", "kd")):    # each gain on its own scale
                rows.append((f"{kind}.{gain}",
                             deviation([g[j] for g in got], [g[j] for g in want])
                             if got is not None and len(got) == len(want) else math.inf,
                             GOLDEN_REL))
            continue
        if "gamma_optimal" in b:
            rows.append((f"{kind}.order", 0.0 if a.get("order") == b.get("order")
                         else math.inf, 0.0))
            for key in ("gamma_optimal", "gamma_bound"):
                rows.append((f"{kind}.{key}", _rel(a.get(key), b.get(key)), SDP_GAMMA_REL))
            rows.append((f"{kind}.gamma_bound/gamma_optimal",
                         _rel(_ratio(a), _ratio(b)), BACKOFF_REL))
            for key, tol in (("gamma_riccati", RICCATI_GAMMA_REL), ("h2_bound", H2_BOUND_REL)):
                if key in a or key in b:
                    rows.append((f"{kind}.{key}", _rel(a.get(key), b.get(key)), tol))
            continue
        rows.append((f"{kind}.gain", deviation(a.get("gain"), b["gain"]), GOLDEN_REL))
        for key in ("J", "J_sim"):
            if key in a or key in b:
                rows.append((f"{kind}.{key}", _rel(a.get(key), b.get(key)), GOLDEN_REL))
        poles_a = np.asarray(a["poles_re"]) + 1j * np.asarray(a["poles_im"])
        poles_b = np.asarray(b["poles_re"]) + 1j * np.asarray(b["poles_im"])
        rows.append((f"{kind}.poles", pole_deviation(poles_a, poles_b), GOLDEN_REL))
    return rows
