"""Sampled-data simulation, 1 s at 8 kHz (8 000 samples) on the full model, with amplifier
limits, beside ``scipy.signal.dlsim`` of the same linear discrete loop and the "floor" in
the same run.

Cases (each system with one or more amplifier variants, each labelled):

- ``spindle``: the H∞ design of configs/sivrioglu_hinf.yaml on its full model (10 states,
  8 + 2 controller and delay states), 80 µm at the left bearing (a quarter of the gap);
  ``paper``: amplifiers of the paper's 0.3 A bias, i_max 0.6 A, 20 mH, 1 Ω, 24 V on both
  axes (their current limit is 0.54 and their slew 0.63 of the unlimited run's peaks;
  the peaks last a few samples, so the limits act for ~10 samples). Outputs: the
  commands, the sensors, displacements and forces at the bearings.
- ``houlston_example2``: its full model (320 states), the lqr_rate state feedback at
  8 kHz (tustin, one sample of delay), the config's 10 m/s drop. It has force actuators,
  not bearings, and no amplifier in its config: every variant is a synthetic force
  amplifier on both axes (R = 0, force limit and force-rate limit V/L set from the
  unlimited run's peak force F and peak rate):
  ``aggressive``: half of each (the earlier runs' case: the limits act through the first
  0.12 s, 7.5 % of the run slew-limited); ``peak_clipping``: 0.9 of each (an amplifier
  a little short of the drop's demand: the limits act at the peaks only); ``sized``: 1.2
  of each (an amplifier a designer would fit for the config's design event, 20 %
  headroom: the limits never act, so its run costs the checks alone).
  Outputs: the commands, the 20 measured (projected) states, the 4 sensors,
  displacements and forces at the actuator.

References, each timed on the same data and the same output channels: ``dlsim`` of the
closed-loop matrix A_cl (scipy's per-sample loop, outputs by one product at the end), and
the floor: the bare recurrence z[k+1] = A_cl z[k] in a numpy loop (``np.dot`` into a
preallocated array, no outputs). "run" times exclude building the loop, reported apart
as "setup": ours is ``sampled_system`` (the ZOH matrix exponential, one eigen-
decomposition giving the poles and the modal form, its inverse and condition number);
the references' is what they need, the matrix exponential and A_cl
(``zoh_plant`` + ``loop_matrix``, no poles). "total" = setup + run. BLAS pinned to one
thread (threadpoolctl); all runs of a system interleaved, REPEAT rounds (every other one
in reverse order), each timed call right after an untimed one of the same function (warm
caches); each timing of our runs spans at least MIN_TIMED of CPU time (several calls for
the spindle's sub-millisecond run, divided back; ``calls_per_timing_ours``); medians (and
minima) of the rounds, wall time (the goals) and CPU time (process time: steadier on a
shared machine, where a process waiting for a core does not count the wait). The
limited/unlimited ratio is also given per round (``limited_over_unlimited_per_round``:
the two runs a few ms apart, so a change of the machine's load between rounds cancels),
its median, quartiles and range, wall and CPU, and measured apart in PAIRS rounds of the
unlimited and the limited run timed back to back, alternating which goes first
(``limited_over_unlimited_paired``: the steadiest figure on a shared machine). The load
average before and after is recorded (``load_average``). numpy, scipy, slycot and python-control
(each may bring its own OpenBLAS) are imported before the BLAS is pinned; the pinned
libraries and their thread counts are recorded (``blas_pinned``).

Goals: limited run ≥ 10× faster than dlsim, within 1.5× of the floor, ≤ 1.5× the
unlimited run (on wall and CPU medians, and on the paired CPU median), and the spindle
(setup + run) under 50 ms.
"""

from __future__ import annotations

import json
import os
import statistics
import time
from pathlib import Path

# every library that brings its own OpenBLAS is loaded before the BLAS is pinned
# (threadpoolctl limits the libraries loaded when it is called): numpy's, scipy's and
# slycot's (python-control loads slycot)
import numpy as np
import scipy.linalg  # noqa: F401
import scipy.signal as sig
import slycot  # noqa: F401
import control  # noqa: F401
from threadpoolctl import threadpool_info, threadpool_limits

from ambctl.config import load
from ambctl.discretise import discretise_state_feedback, loop_matrix, zoh_plant
from ambctl.pipeline import run
from ambctl.simulate import physical_outputs, sampled_system, simulate_sampled
from ambctl.types import Amplifier

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
REPEAT = 31
#: rounds of the paired limited/unlimited measurement (``paired_rounds``)
PAIRS = 61
T_END = 1.0


#: each timing of a run of ours spans at least this much CPU time (the calls per timing
#: are chosen from one untimed call): a sub-millisecond run (the spindle's) timed alone
#: is dominated by the scheduler's noise on a shared machine
MIN_TIMED = 0.005


def calls_per_timing(fn) -> int:
    """How many calls of fn make one timing of at least MIN_TIMED of CPU time."""
    fn()
    c0 = time.process_time()
    fn()
    once = max(time.process_time() - c0, 1e-6)
    return max(1, int(np.ceil(MIN_TIMED / once)))


def repeated(fn, number: int):
    """fn called ``number`` times (one timing); ``timed`` divides by ``number``."""
    if number == 1:
        return fn

    def calls():
        for _ in range(number):
            fn()
    calls.number = number
    return calls


def timed(fns: dict, repeat=REPEAT) -> tuple[dict, dict]:
    """Wall and CPU (process) times [s] of each function, round-robin over ``repeat``
    rounds (so a change in the machine's load hits every function alike); in each round
    each function is called once untimed right before its timed call, so that none is
    timed on the caches the previous one (dlsim's, the floor's arrays) left behind. On a
    shared machine the CPU time is the steadier of the two: a process that waits for a
    core does not count it."""
    wall, cpu = {k: [] for k in fns}, {k: [] for k in fns}
    items = list(fns.items())
    for r in range(repeat):
        # every other round in reverse order: no function always follows the same one
        for k, fn in (items if r % 2 == 0 else items[::-1]):
            fn()
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            number = getattr(fn, "number", 1)
            cpu[k].append((time.process_time() - c0) / number)
            wall[k].append((time.perf_counter() - t0) / number)
    return wall, cpu


def paired_rounds(unlimited, limited, rounds=PAIRS) -> dict:
    """The limited run's time over the unlimited one's, measured in pairs: each round
    calls both once untimed, then times them back to back (the unlimited first in even
    rounds, last in odd ones), so that the two share the machine's load of that moment;
    the median, quartiles and range of the per-round ratios, CPU and wall time."""
    ratios = {"cpu": [], "wall": []}
    for r in range(rounds):
        times = {}
        for name, fn in ((("u", unlimited), ("l", limited)) if r % 2 == 0 else
                         (("l", limited), ("u", unlimited))):
            fn()
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            times[name] = (time.process_time() - c0, time.perf_counter() - t0)
        ratios["cpu"].append(times["l"][0] / times["u"][0])  # same number of calls
        ratios["wall"].append(times["l"][1] / times["u"][1])
    out = {}
    for kind, values in ratios.items():
        v = sorted(values)
        q = statistics.quantiles(v, n=4)
        out[kind] = {"median": statistics.median(v), "q1": q[0], "q3": q[2], "min": v[0],
                     "max": v[-1]}
    out["rounds"] = rounds
    return out


def spindle():
    r = run(load(ROOT / "configs" / "sivrioglu_hinf.yaml"), until="discretise")
    full, K = r.full_plant, r.discrete["hinf"]
    x0 = np.zeros(full.n_states)
    x0[list(full.states).index("n1.x")] = 80e-6
    amp = Amplifier(bias=0.3, i_max=0.6, inductance=0.02, resistance=1.0, voltage=24.0)
    args = (full.A, full.B, full.Cy, K)
    outputs = physical_outputs(r.rotor, r.config.rotor).matrices()
    opts = dict(measurement_sign=-1, outputs=outputs)
    return args, opts, x0, {"paper": lambda unlimited: [amp, amp]}


def houlston():
    r = run(load(ROOT / "configs" / "houlston_example2.yaml"), until="discretise")
    full = r.full_plant
    K = discretise_state_feedback(r.designs["lqr_rate"].controller, rate_hz=8000,
                                  method="tustin", delay_samples=1)
    nq = full.M.shape[0]
    x0 = np.zeros(full.n_states)
    for k, name in enumerate(full.states[:nq]):
        if name.endswith(".y"):
            x0[nq + k] = 10.0

    def force_amplifier(fraction):
        def amplifiers(unlimited):
            F, rate = unlimited.peak_u.max(), unlimited.peak_rate.max()
            amp = Amplifier(bias=fraction * F, i_max=2 * fraction * F, inductance=1.0,
                            resistance=0.0, voltage=fraction * rate)
            return [amp, amp]
        return amplifiers

    args = (full.A, full.B, r.reduced.projection, K)
    outputs = physical_outputs(r.rotor, r.config.rotor).matrices()
    opts = dict(measurement_sign=1, outputs={"sensors": full.Cy, **outputs})
    return args, opts, x0, {"aggressive": force_amplifier(0.5),
                            "peak_clipping": force_amplifier(0.9),
                            "sized": force_amplifier(1.2)}


def case(name, build, goal_total=None) -> dict:
    args, opts, x0, variants = build()
    A, B, C, K = args
    sign = opts["measurement_sign"]
    system = sampled_system(*args, **opts)
    off = simulate_sampled(system, x0=x0, t_end=T_END)
    amps = {label: fn(off) for label, fn in variants.items()}
    on = {label: simulate_sampled(system, x0=x0, t_end=T_END, amplifiers=a)
          for label, a in amps.items()}
    N1 = off.t.size

    def reference_setup():
        P = zoh_plant(A, B, C, dt=K.dt)
        return loop_matrix(P, K.with_delay(), measurement_sign=sign)

    Acl = reference_setup()
    nz = Acl.shape[0]
    z0 = np.concatenate([x0, np.zeros(nz - x0.size)])
    # the same output channels as ours: the commands, y = C x and each extra output's
    # C_out x (ours adds the feedthroughs D u after, from the applied inputs)
    n = x0.size
    Cu = system.command
    rows = [Cu, np.hstack([C, np.zeros((C.shape[0], nz - n))])]
    for Co, _ in system.outputs.values():
        rows.append(np.hstack([Co, np.zeros((Co.shape[0], nz - n))]))
    Cout = np.vstack(rows)
    dsys = (Acl, np.zeros((nz, 1)), Cout, np.zeros((Cout.shape[0], 1)), K.dt)
    u_zero = np.zeros((N1, 1))

    def dlsim():
        return sig.dlsim(dsys, u_zero, x0=z0)

    def floor():
        Z = np.empty((N1, nz))
        Z[0] = z0
        dot = np.dot
        for k in range(N1 - 1):
            dot(Acl, Z[k], out=Z[k + 1])
        return Z

    # cross-check: our unlimited run against dlsim's outputs (commands and y)
    yd = dlsim()[1]
    m = Cu.shape[0]
    p = C.shape[0]
    dev = max(np.abs(off.u_command - yd[:, :m].T).max() / np.abs(yd[:, :m]).max(),
              np.abs(off.y - yd[:, m:m + p].T).max() / np.abs(yd[:, m:m + p]).max())

    inner = calls_per_timing(lambda: simulate_sampled(system, x0=x0, t_end=T_END))
    fns = {"ours_unlimited": repeated(lambda: simulate_sampled(system, x0=x0, t_end=T_END),
                                      inner)}
    for label, a in amps.items():
        fns[f"ours_limited_{label}"] = repeated(
            lambda a=a: simulate_sampled(system, x0=x0, t_end=T_END, amplifiers=a), inner)
    fns.update(dlsim=dlsim, floor=floor)
    t, tc = timed(fns)
    pairs = {label: paired_rounds(fns["ours_unlimited"], fns[f"ours_limited_{label}"])
             for label in amps}
    first = next(iter(amps))
    for w, c in (timed({"ours_setup": lambda: sampled_system(*args, **opts),
                        "reference_setup": reference_setup}, repeat=7),
                 timed({f"dense_limited_{first}": lambda: simulate_sampled(
                     sampled_system(*args, **opts, propagation="dense"), x0=x0,
                     t_end=T_END, amplifiers=amps[first])}, repeat=3)):
        t.update(w)
        tc.update(c)
    med = {k: statistics.median(v) for k, v in t.items()}
    mins = {k: min(v) for k, v in t.items()}
    med_cpu = {k: statistics.median(v) for k, v in tc.items()}
    print(f"{name}: {n} plant states, loop {nz}, {system.propagation} (cond "
          f"{system.condition:.3g}); unlimited run vs dlsim: max relative deviation "
          f"{dev:.2e}")
    for k in med:
        print(f"  {k:30s} median {med[k] * 1e3:9.3f} ms   min {mins[k] * 1e3:9.3f} ms   "
              f"CPU median {med_cpu[k] * 1e3:9.3f} ms")

    def paired(all_times, label):
        # limited over unlimited within each round (the two calls a few ms apart: a
        # change of the machine's load between rounds cancels), its median and spread
        r = sorted(a / b for a, b in zip(all_times[f"ours_limited_{label}"],
                                         all_times["ours_unlimited"]))
        q = statistics.quantiles(r, n=4)
        return {"median": statistics.median(r), "q1": q[0], "q3": q[2], "min": r[0],
                "max": r[-1]}

    def ratios_of(md, label):
        lim = md[f"ours_limited_{label}"]
        return {
            "dlsim_over_ours_limited": md["dlsim"] / lim,
            "ours_limited_over_floor": lim / md["floor"],
            "limited_over_unlimited": lim / md["ours_unlimited"],
            "total_dlsim_over_total_ours": (md["reference_setup"] + md["dlsim"])
            / (md["ours_setup"] + lim),
            "total_ours_over_total_floor": (md["ours_setup"] + lim)
            / (md["reference_setup"] + md["floor"]),
        }

    variants_out = {}
    for label, res in on.items():
        lim = med[f"ours_limited_{label}"]
        ratios, ratios_cpu = ratios_of(med, label), ratios_of(med_cpu, label)
        goals = {
            "limited_10x_faster_than_dlsim": ratios["dlsim_over_ours_limited"] >= 10,
            "limited_within_1.5x_of_floor": ratios["ours_limited_over_floor"] <= 1.5,
            "limited_within_1.5x_of_unlimited": ratios["limited_over_unlimited"] <= 1.5,
            "limited_within_1.5x_of_unlimited_cpu":
                ratios_cpu["limited_over_unlimited"] <= 1.5,
            "limited_within_1.5x_of_unlimited_paired_cpu":
                pairs[label]["cpu"]["median"] <= 1.5,
        }
        if goal_total is not None:
            goals[f"setup_plus_limited_under_{goal_total * 1e3:g}_ms"] = (
                med["ours_setup"] + lim < goal_total)
        a = amps[label][0]
        variants_out[label] = {
            "amplifier": {"control_limit": a.control_limit, "bias": a.bias,
                          "i_max": a.i_max, "inductance": a.inductance,
                          "resistance": a.resistance, "voltage": a.voltage},
            "limit_over_unlimited_peak": float(a.control_limit / off.peak_u.max()),
            "current_limit_time_s": res.current_limit_time.tolist(),
            "slew_limit_time_s": res.slew_limit_time.tolist(),
            "limited_samples": int((res.current_limited | res.slew_limited).any(
                axis=0).sum()),
            "ratios_of_medians": ratios, "goals": goals,
            "ratios_of_cpu_medians": ratios_cpu,
            "limited_over_unlimited_per_round": {"wall": paired(t, label),
                                                 "cpu": paired(tc, label)},
            "limited_over_unlimited_paired": pairs[label],
        }
        print(f"  {label}: limits active {res.current_limit_time} s (current), "
              f"{res.slew_limit_time} s (slew)")
        for k, v in ratios.items():
            print(f"    {k:30s} {v:8.2f}   (CPU {ratios_cpu[k]:8.2f})")
        for kind, st in variants_out[label]["limited_over_unlimited_per_round"].items():
            print(f"    limited/unlimited per round ({kind}): median {st['median']:.3f}, "
                  f"quartiles {st['q1']:.3f}-{st['q3']:.3f}, range {st['min']:.3f}-"
                  f"{st['max']:.3f}")
        for kind in ("cpu", "wall"):
            st = pairs[label][kind]
            print(f"    limited/unlimited paired, {PAIRS} rounds ({kind}): median "
                  f"{st['median']:.3f}, quartiles {st['q1']:.3f}-{st['q3']:.3f}, range "
                  f"{st['min']:.3f}-{st['max']:.3f}")
        for k, v in goals.items():
            print(f"    goal {k}: {'met' if v else 'NOT met'}")
    return {
        "benchmark": name, "samples": N1, "plant_states": n, "loop_states": nz,
        "modal_states_kept": int(system.modal.eigenvalues.size) if system.modal else None,
        "propagation": system.propagation, "eigenvector_condition": system.condition,
        "unlimited_vs_dlsim_max_rel_deviation": dev,
        "median_s": med, "min_s": mins, "median_cpu_s": med_cpu,
        "variants": variants_out, "repeat": REPEAT, "calls_per_timing_ours": inner,
        "all_s": t, "all_cpu_s": tc,
    }


def main() -> None:
    RESULTS.mkdir(parents=True, exist_ok=True)
    load_before = os.getloadavg()
    with threadpool_limits(limits=1, user_api="blas"):
        blas = [{"library": info["filepath"].rsplit("/", 1)[-1],
                 "threads": info["num_threads"]}
                for info in threadpool_info() if info["user_api"] == "blas"]
        results = [case("spindle_hinf_full_model", spindle, goal_total=0.050),
                   case("houlston_example2_full_model_lqr_rate", houlston)]
    note = ("1 s at 8 kHz; 'run' excludes building the loop (ours: sampled_system; "
            "references: the matrix exponential and A_cl), 'setup' is reported apart; "
            "dlsim and the floor run the linear loop (no limits), ours the limited loop "
            "of each amplifier variant, and the unlimited one. The Houlston amplifiers "
            "are synthetic (force actuators, limits as fractions of the unlimited run's "
            "peak force and force rate: aggressive 0.5, peak_clipping 0.9, sized 1.2). "
            "BLAS pinned to 1 thread; a system's runs interleaved, medians of the rounds "
            "(minima beside them: the machine may be shared); goals on wall-time medians "
            "and, for limited/unlimited, on CPU-time medians too (steadier under load); "
            "limited/unlimited also per round (median, quartiles, range), and paired: "
            "PAIRS rounds of the two timed back to back, alternating which goes first "
            "(limited_over_unlimited_paired; the steadiest figure). load_average: "
            "os.getloadavg() before and after. "
            "blas_pinned: each OpenBLAS loaded and its thread count while timing.")
    load = {"before": list(load_before), "after": list(os.getloadavg()),
            "cpus": os.cpu_count()}
    print(f"load average (1, 5, 15 min): before {load['before']}, after {load['after']}")
    (RESULTS / "simulate.json").write_text(json.dumps(
        {"note": note, "blas_pinned": blas, "load_average": load, "results": results},
        indent=2) + "\n")


if __name__ == "__main__":
    main()
