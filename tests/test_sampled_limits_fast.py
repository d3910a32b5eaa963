"""The limited walk's cheaper stepping equals per-sample stepping.

``ambctl.simulate.sampled_data``: a stretch's probe is tried on its own PROBE commands
before the stretch's are computed, a window's limited samples are written through
memoryviews (no Python object per sample), one limited channel has its own loop
(``_step_one``), and a window's block starts come from a log2 scan. None of this may
change a result beyond rounding; the one-channel loop not at all.

References: the dense per-sample recurrence (``propagation="dense"``: Φ, Γ and the
controller sample by sample, ``amplifier_step`` at every sample, as a DSP runs it), and
the loop over channels (``_step_all``) for the one-channel loop.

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
#: 2 mm on the first axis its channel is limited in the first window only
WIDER = Amplifier(bias=1.0, i_max=1.8, inductance=0.01, resistance=1.0, voltage=20.0)


def _window_case():
    """A window of W = 40 samples, m = 2, the first channel's free command 2 limits
    (clipped at every sample), the second's a ramp; each δ on the first adds 0.01 δ to
    its own next commands and 0.5 δ to the second's (Markov parameters)."""
    lim = amplifier_limits(FAST, 1.25e-4)
    W, m = 40, 2
    commands = np.zeros((m, W))
    commands[0] = 2.0 * lim.limit
    commands[1] = np.linspace(0.0, 0.5 * lim.limit, W)
    markov = np.zeros((sd.STEP_WINDOW, m, m))
    markov[:, 0, 0] = 0.01
    markov[:, 1, 0] = 0.5
    by_input = np.ascontiguousarray(np.moveaxis(markov, 2, 0)).reshape(m, -1)
    return commands, by_input, lim


def _loop(loop, commands, by_input, lim, channels_of):
    m, W = commands.shape
    cmd = np.array(commands.T, order="C")
    flat = cmd.reshape(-1)
    arrays = (np.empty((W, m)), np.zeros((W, m)), np.zeros((W, m), np.int8))
    prev = [0.0, 0.0]
    channels = [(i, lim.limit, float(least_allowance(lim)), lim.reach, lim.rho,
                 1.0 + lim.rho, by_input[i]) for i in channels_of]
    read = flat.data
    out = tuple(a.reshape(-1).data for a in arrays)
    n, calm = loop(channels[0] if loop is sd._step_one else channels, read, flat, m, W,
                   prev, out)
    del read, out
    written = arrays[2] != 0
    return n, calm, prev, cmd, arrays[0][written], arrays[1], arrays[2]


def test_the_one_channel_loop_is_the_loop_over_channels_to_the_bit():
    # _step_one is _step_all written for one limited channel: the same operations on the
    # same numbers, so every output is equal to the bit: samples stepped, calm count,
    # the applied inputs, δ's and flags it writes, and the commands its axpys correct
    # (both channels' rows: the δ's cross term moves the second). The first channel is
    # clipped at every sample (flag 1) and slew-limited at the first (flag 2; [SM]:
    # 0 -> limit in one sample is beyond the voltage's reach).
    commands, by_input, lim = _window_case()
    one = _loop(sd._step_one, commands, by_input, lim, [0])
    every = _loop(sd._step_all, commands, by_input, lim, [0])
    assert one[:3] == every[:3]
    for a, b in zip(one[3:], every[3:]):
        np.testing.assert_array_equal(a, b)
    n, flags = one[0], one[6]
    assert n == 40 and np.all(flags[:, 0] & 1) and flags[0, 0] & 2
    assert not flags[:, 1].any()
    # the second channel's commands carry the δ's: 0.5 Σ δ of the samples before
    delta = one[5][:, 0]
    expected = commands[1, 1:] + 0.5 * np.cumsum(delta)[:-1]
    assert_close_to_norm(one[3][1:, 1], expected, 40 * EPS, what="cross-corrected")


def test_one_input_limited_in_the_first_window_only_equals_the_dense_recurrence():
    # The coupled loop (each input's δ moves both commands) from 2 mm on the first axis,
    # FAST on the first input and WIDER on the second: the second is limited in the
    # first window, the first through several windows back to back, and the bound ends
    # the checks. Equal to the dense recurrence to MODAL_VS_DENSE [MV], flags identical.
    A, B, C, K = coupled_two_axis()
    x0 = [2e-3, 0.0, 0.0, 0.0]
    amps = [FAST, WIDER]
    runs = {}
    for prop in ("modal", "dense"):
        sysm = sampled_system(A, B, C, K, measurement_sign=-1, outputs={"x": np.eye(4)},
                              propagation=prop)
        runs[prop] = simulate_sampled(sysm, x0=x0, t_end=0.2, amplifiers=amps)
    m, d = runs["modal"], runs["dense"]
    limited = (d.current_limited | d.slew_limited).sum(axis=1)
    assert limited[0] > 300 and 0 < limited[1] < limited[0]
    np.testing.assert_array_equal(m.current_limited, d.current_limited)
    np.testing.assert_array_equal(m.slew_limited, d.slew_limited)
    for name in ("u_applied", "u_command", "y"):
        assert_close_to_norm(getattr(m, name), getattr(d, name), MODAL_VS_DENSE,
                             what=name)
    assert_close_to_norm(m.outputs["x"], d.outputs["x"], MODAL_VS_DENSE, what="x")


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
    # limited for ~10 samples, the other never. Equal to the dense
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
    # windows back to back, the other never. The flags are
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
