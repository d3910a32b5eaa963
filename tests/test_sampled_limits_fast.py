"""The limited walk's cheaper stepping equals stepping every limited channel per sample.

``ambctl.simulate.sampled_data._step_window`` steps, sample by sample, only the limited
channels whose free commands over the window fail the sufficient test; the others are
checked after the loop on their corrected commands, in one vectorised test, and the
window is stepped again on every channel where one of them would not pass. A stretch's
probe is tried on its own PROBE commands before the stretch's are computed, and a
window's block starts come from a log2 scan. None of this may change a result beyond
rounding; where the same numbers are stepped, not at all.

References: the dense per-sample recurrence (``propagation="dense"``: Φ, Γ and the
controller sample by sample, ``amplifier_step`` at every sample, as a DSP runs it), and
the walk with every limited channel stepped (``every_channel=True``, the stepping before
this change).

Sources
-------
- [AW] K. J. Åström, B. Wittenmark, *Computer-Controlled Systems*, 3rd ed., 1997, ch. 2:
  the sampled loop, the reference recurrence.
- [SM] G. Schweitzer, E. H. Maslen (eds.), *Magnetic Bearings*, 2009, ch. 5: the
  amplifier's current limit and voltage-limited slew (``amplifier.py``).
- [MV] C. Moler, C. Van Loan, SIAM Review 45(1), 2003: the eigenvector method's rounding
  is relative to the state's scale and grows with cond(W); over N samples about
  (100 + N) cond(W) eps (``sampled_data`` module docstring).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import ambctl.simulate.sampled_data as sd
from ambctl.simulate import physical_outputs, sampled_system, simulate_sampled
from ambctl.simulate.amplifier import amplifier_limits, least_allowance
from ambctl.types import Amplifier
from test_sampled_simulation import FAST, coupled_two_axis
from tolerances import EPS, assert_close_to_norm

ROOT = Path(__file__).resolve().parents[1]

#: as in test_sampled_fast_paths.py: modal against dense on the coupled loop, 1 600
#: samples, cond(W) ~ 20: 2 (100 + N) cond(W) eps, measured 1.04e-11 at most.
MODAL_VS_DENSE = 2e-11

#: an amplifier for the coupled loop's second input that clips less than FAST: from
#: 2 mm on the first axis its channel is limited in the first window only, and the
#: later windows leave it to the check after the loop (asserted below)
WIDER = Amplifier(bias=1.0, i_max=1.8, inductance=0.01, resistance=1.0, voltage=20.0)


def _every_channel(monkeypatch):
    """Make every window step all limited channels (the reference stepping)."""
    step = sd._step_window

    def every(*args, every_channel=False):
        return step(*args, every_channel=True)

    monkeypatch.setattr(sd, "_step_window", every)


def _spy_windows(monkeypatch):
    """Record, per window, how many limited channels the free commands left quiet and
    whether the window was stepped again on every channel."""
    log = []
    step = sd._step_window

    def spy(commands, markov, idx, limits, least, prev, *rest, every_channel=False):
        quiet = sum(sd._quiet(commands[i], prev[i], lim.limit, float(a))
                    for i, lim, a in zip(idx, limits, least))
        log.append((quiet, every_channel))
        return step(commands, markov, idx, limits, least, prev, *rest,
                    every_channel=every_channel)

    monkeypatch.setattr(sd, "_step_window", spy)
    return log


def _equal(a, b):
    for name in ("u_command", "u_applied", "current_limited", "slew_limited", "y",
                 "voltage", "x_end", "controller_end"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for name in a.outputs:
        np.testing.assert_array_equal(a.outputs[name], b.outputs[name], err_msg=name)


def test_a_quiet_channel_left_to_the_check_gives_the_same_numbers(monkeypatch):
    # The coupled loop (each input's δ moves both commands) from 2 mm on the first axis,
    # FAST on the first input and WIDER on the second: windows after the first leave the
    # second channel to the vectorised check. Stepping it is then the same arithmetic on
    # the same numbers (the axpys correct both channels either way), so the result is
    # equal to the bit; against the dense recurrence to MODAL_VS_DENSE [MV].
    A, B, C, K = coupled_two_axis()
    x0 = [2e-3, 0.0, 0.0, 0.0]
    amps = [FAST, WIDER]
    sysm = sampled_system(A, B, C, K, measurement_sign=-1, outputs={"x": np.eye(4)})
    log = _spy_windows(monkeypatch)
    fast = simulate_sampled(sysm, x0=x0, t_end=0.2, amplifiers=amps)
    assert any(quiet == 1 for quiet, _ in log)       # the check after the loop ran
    assert fast.slew_limited[1].any() or fast.current_limited[1].any()
    monkeypatch.undo()
    _every_channel(monkeypatch)
    reference = simulate_sampled(sysm, x0=x0, t_end=0.2, amplifiers=amps)
    _equal(fast, reference)
    monkeypatch.undo()
    dense = sampled_system(A, B, C, K, measurement_sign=-1, outputs={"x": np.eye(4)},
                           propagation="dense")
    d = simulate_sampled(dense, x0=x0, t_end=0.2, amplifiers=amps)
    np.testing.assert_array_equal(fast.current_limited, d.current_limited)
    np.testing.assert_array_equal(fast.slew_limited, d.slew_limited)
    for name in ("u_applied", "u_command", "y"):
        assert_close_to_norm(getattr(fast, name), getattr(d, name), MODAL_VS_DENSE,
                             what=name)
    assert_close_to_norm(fast.outputs["x"], d.outputs["x"], MODAL_VS_DENSE, what="x")


def _window_case(cross: float):
    """A window of W = 40 samples, m = 2: the first channel's free command 2 limits
    (clipped at every sample), the second's zero (quiet on its free commands); a δ on
    the first adds cross · δ to the second's next commands (Markov parameters)."""
    lim = amplifier_limits(FAST, 1.25e-4)
    W, m = 40, 2
    commands = np.zeros((m, W))
    commands[0] = 2.0 * lim.limit
    markov = np.zeros((sd.STEP_WINDOW, m, m))
    markov[:, 0, 0] = 0.01
    markov[:, 1, 0] = cross
    by_input = np.ascontiguousarray(np.moveaxis(markov, 2, 0)).reshape(m, -1)
    return commands, [by_input[0], by_input[1]], [lim, lim], lim


@pytest.mark.parametrize("cross", [1e-6, 0.5])
def test_a_channel_the_corrections_push_out_is_stepped_again(cross, monkeypatch):
    # cross 1e-6: the second channel's corrected commands stay far inside its limits,
    # the window steps the first channel alone and its result is kept; cross 0.5: the
    # first δ (-limit) moves the second command by -0.5 limit in one sample, beyond the
    # slew allowance, so the check fails and the window is stepped again on both.
    # Either way the window equals the one stepped on every channel, to the bit, and
    # the second channel is limited only in the second case.
    commands, markov, limits, lim = _window_case(cross)
    least = [least_allowance(x) for x in limits]
    calls = []
    step = sd._step_window

    def spy(*args, every_channel=False):
        calls.append(every_channel)
        return step(*args, every_channel=every_channel)

    out = {}
    for every in (False, True):
        arrays = [np.zeros((2, 40)), np.zeros((2, 40)), np.zeros((2, 40), bool),
                  np.zeros((2, 40), bool)]
        prev = [0.0, 0.0]
        monkeypatch.setattr(sd, "_step_window", spy)
        calls.clear()
        n, calm, delta = sd._step_window(commands, markov, [0, 1], limits, least, prev,
                                         *arrays, 0, every_channel=every)
        out[every] = (n, calm, delta, prev, arrays, list(calls))
    (n, calm, delta, prev, arrays, calls_fast), ref = out[False], out[True]
    assert (n, calm, prev) == ref[:2] + (ref[3],)
    np.testing.assert_array_equal(delta, ref[2])
    for a, b in zip(arrays, ref[4]):
        np.testing.assert_array_equal(a, b)
    assert n == 40 and arrays[2][0].all()             # the first channel clipped throughout
    if cross < 1e-3:
        assert calls_fast == [False]                  # kept: no second stepping
        assert not (arrays[2][1].any() or arrays[3][1].any())
    else:
        assert calls_fast == [False, True]            # stepped again on both
        assert arrays[3][1].any()


@pytest.fixture(scope="module")
def spindle():
    from ambctl.config import load
    from ambctl.pipeline import run

    return run(load(ROOT / "configs" / "sivrioglu_hinf.yaml"), until="discretise")


@pytest.fixture(scope="module")
def houlston():
    from ambctl.config import load
    from ambctl.discretise import discretise_state_feedback
    from ambctl.pipeline import run

    r = run(load(ROOT / "configs" / "houlston_example2.yaml"), until="discretise")
    K = discretise_state_feedback(r.designs["lqr_rate"].controller, rate_hz=8000,
                                  method="tustin", delay_samples=1)
    return r, K


def _modal_and_dense(A, B, C, K, x0, amps, t_end, **opts):
    runs = {}
    for prop in ("modal", "dense"):
        sysm = sampled_system(A, B, C, K, propagation=prop, **opts)
        runs[prop] = (sysm, simulate_sampled(sysm, x0=x0, t_end=t_end, amplifiers=amps))
    return runs["modal"], runs["dense"][1]


@pytest.mark.slow                           # the pipeline to the discrete H∞ design: ~3-9 s
def test_spindle_limited_run_equals_per_sample_stepping(spindle):
    # The benchmark's spindle case (benchmarks/bench_simulate.py, the paper's amplifiers
    # 0.3 A bias, i_max 0.6 A, 20 mH, 1 Ω, 24 V; 80 µm at the left bearing): one input
    # limited, the other left to the check after the loop. Equal to the dense
    # recurrence to (100 + N) cond(W) eps of each signal's scale [MV]; flags identical.
    r = spindle
    full, K = r.full_plant, r.discrete["hinf"]
    amp = Amplifier(bias=0.3, i_max=0.6, inductance=0.02, resistance=1.0, voltage=24.0)
    x0 = np.zeros(full.n_states)
    x0[list(full.states).index("n1.x")] = 80e-6
    outputs = physical_outputs(r.rotor, r.config.rotor).matrices()
    (sysm, m), d = _modal_and_dense(full.A, full.B, full.Cy, K, x0, [amp, amp], 0.2,
                                    measurement_sign=-1, outputs=outputs)
    assert d.current_limited.any() and d.slew_limited.any()
    np.testing.assert_array_equal(m.current_limited, d.current_limited)
    np.testing.assert_array_equal(m.slew_limited, d.slew_limited)
    tol = (100 + d.t.size) * sysm.condition * EPS
    for name in ("u_applied", "u_command", "y"):
        assert_close_to_norm(getattr(m, name), getattr(d, name), tol, what=name)
    for name in outputs:
        assert_close_to_norm(m.outputs[name], d.outputs[name], tol, what=name)


@pytest.mark.slow                           # the pipeline and both loops: ~20-40 s loaded
def test_houlston_aggressive_limited_run_equals_per_sample_stepping(houlston):
    # The benchmark's Houlston case (example 2's full model, 320 states, lqr_rate at
    # 8 kHz, the 10 m/s drop) with its `aggressive` force amplifier (limit and rate at
    # half of the unlimited run's peaks): one input slew-limited through ~600 samples in
    # windows back to back, the other left to the check after the loop. The flags are
    # identical to the dense recurrence's; the projected states y to (100 + N) cond(W)
    # eps of their scale [MV]. The forces are 3e-4 N computed from states of 10 m/s:
    # their rounding is relative to the state's scale (both paths' rounding: the dense
    # one sums gain × state terms of that size), so they are held to (100 + N) cond(W)
    # eps × max|z0| × the largest gain of the command's row; measured 1e-12 N against
    # a bound of 1.5e-10 N (peak force 3.3e-4 N).
    r, K = houlston
    full = r.full_plant
    nq = full.M.shape[0]
    x0 = np.zeros(full.n_states)
    for k, name in enumerate(full.states[:nq]):
        if name.endswith(".y"):
            x0[nq + k] = 10.0
    opts = dict(measurement_sign=1, outputs={"sensors": full.Cy})
    C = r.reduced.projection
    free = simulate_sampled(sampled_system(full.A, full.B, C, K, **opts), x0=x0, t_end=0.2)
    F, rate = free.peak_u.max(), free.peak_rate.max()
    amp = Amplifier(bias=0.5 * F, i_max=F, inductance=1.0, resistance=0.0,
                    voltage=0.5 * rate)
    (sysm, m), d = _modal_and_dense(full.A, full.B, C, K, x0, [amp, amp], 0.2, **opts)
    limited = (d.current_limited | d.slew_limited).sum(axis=1)
    assert limited.max() > 300 and limited.min() == 0
    np.testing.assert_array_equal(m.current_limited, d.current_limited)
    np.testing.assert_array_equal(m.slew_limited, d.slew_limited)
    tol = (100 + d.t.size) * sysm.condition * EPS
    assert_close_to_norm(m.y, d.y, tol, what="y")
    assert_close_to_norm(m.outputs["sensors"], d.outputs["sensors"], tol, what="sensors")
    scale = np.abs(x0).max() * np.abs(sysm.command).max()
    for name in ("u_applied", "u_command"):
        err = np.abs(getattr(m, name) - getattr(d, name)).max()
        assert err <= tol * scale, (name, err, tol * scale)
