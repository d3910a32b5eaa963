"""Issue 12's benchmark: ``lqr_rate`` points of a weight sweep on the Houlston example-2
reconstruction (``configs/houlston_example2.yaml``: 320-state FE rotor, Guyan-reduced to
20 states), with 1 and 2 workers, in the same run as

(a) a hand-written script doing per point what a user without ``ambctl sweep`` would:
    build the rotor, reduce it, python-control's ``lqr`` on the rate-augmented plant and
    the Lyapunov cost (``control.lyap``). The FE assembly and the Guyan reduction are
    ambctl's library functions (``build_rotor``, ``reduce(errors=False)``): writing them
    by hand is not what is measured; calling them per point is;
(b) the floor: the bare solver calls alone (scipy's ``solve_continuous_are`` and
    ``solve_continuous_lyapunov``) on matrices precomputed once.

The sweep runs each point through the design stage (``last_stage="design"``: config
validation, the design-input checks, ``lqr_rate``, its exact cost and checks, the
full-model check: on this isotropic rotor at standstill the poles of the real half-size
problem, ``cost.full_loop_poles``), sharing the model and the reduction
(``pipeline.prepare``). Reported: points per second of each, the ratios against the
issue's goals (>= 3x (a) on one worker, within 2x of (b), >= 1.8x from 1 to 2 workers),
wall times, medians of
``--repeat`` interleaved rounds, and J of one point from all three (they must agree to
1e-5, else exit 1: the floor's plain scipy solves, without ambctl's diagonal balancing,
agree to about 1e-6 on this plant, whose states differ in scale by 10^10). BLAS on one thread (run through benchmarks/pinned.py by default).

    python benchmarks/bench_sweep.py [--points N] [--reference-points M] [--repeat R]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
CONFIG = ROOT / "configs" / "houlston_example2.yaml"
OVERRIDES = ["controller.compare=[]", "output.plots=false"]


def s_values(n: int) -> list[float]:
    import numpy as np

    return [float(v) for v in np.logspace(-3, 0, n)]


def run_ambctl(n: int, workers: int, out: Path) -> tuple[float, dict]:
    from ambctl.sweep import run_sweep

    t0 = time.perf_counter()
    r = run_sweep(CONFIG, grid=[f"weights.S=logspace(-3, 0, {n})"], overrides=OVERRIDES,
                  workers=workers, out=out, last_stage="design")
    wall = time.perf_counter() - t0
    if r.status != "ok" or r.ran != n:
        raise SystemExit(f"bench_sweep: the sweep did not run every point: {r.status}, "
                         f"{r.ran} of {n}")
    return wall, {rec["values"]["weights.S"]: rec["summary"]["design"]["cost"]["J"]
                  for rec in r.records}


def _augmented(plant, weights):
    from ambctl.design.lqr import augment
    from ambctl.design.weights import augmented_weight

    Aa, Ba = augment(plant)
    return Aa, Ba, augmented_weight(weights)


def run_reference(values: list[float]) -> tuple[float, dict]:
    """(a): per point, what a user script would do."""
    import control
    import numpy as np

    from ambctl import config as cfgmod
    from ambctl.design.weights import resolve_weights
    from ambctl.model.rotor import build_rotor, rotor_plant
    from ambctl.pipeline import _rotor_initial_state
    from ambctl.reduce import reduce

    cfg = cfgmod.load(CONFIG, OVERRIDES)
    t0 = time.perf_counter()
    out = {}
    for S in values:
        rotor = build_rotor(cfg.rotor)
        r = cfg.reduce
        red = reduce(rotor, method=r.method, masters=r.masters, errors=False)
        plant = red.plant
        w = resolve_weights(cfg.weights, plant)
        Aa, Ba, Qa = _augmented(plant, w)
        Sm = S * np.eye(plant.n_inputs)
        G, _, _ = control.lqr(Aa, Ba, Qa, Sm)
        x0, u0 = _rotor_initial_state(cfg, plant, red.full, red.projection)
        xa0 = np.concatenate([u0, x0])
        Acl = Aa - Ba @ G
        Qc = Qa + G.T @ Sm @ G
        P = control.lyap(Acl.T, (Qc + Qc.T) / 2)
        out[S] = 0.5 * float(xa0 @ P @ xa0)
    return time.perf_counter() - t0, out


def run_floor(values: list[float]) -> tuple[float, dict]:
    """(b): the bare solver calls on matrices precomputed once."""
    import numpy as np
    from scipy.linalg import solve_continuous_are, solve_continuous_lyapunov

    from ambctl import config as cfgmod
    from ambctl.design.weights import resolve_weights
    from ambctl.model.rotor import build_rotor
    from ambctl.pipeline import _rotor_initial_state
    from ambctl.reduce import reduce

    cfg = cfgmod.load(CONFIG, OVERRIDES)
    rotor = build_rotor(cfg.rotor)
    r = cfg.reduce
    red = reduce(rotor, method=r.method, masters=r.masters, errors=False)
    plant = red.plant
    Aa, Ba, Qa = _augmented(plant, resolve_weights(cfg.weights, plant))
    x0, u0 = _rotor_initial_state(cfg, plant, red.full, red.projection)
    xa0 = np.concatenate([u0, x0])
    m = plant.n_inputs
    t0 = time.perf_counter()
    out = {}
    for S in values:
        Sm = S * np.eye(m)
        X = solve_continuous_are(Aa, Ba, Qa, Sm)
        G = np.linalg.solve(Sm, Ba.T @ X)
        Acl = Aa - Ba @ G
        Qc = Qa + G.T @ Sm @ G
        P = solve_continuous_lyapunov(Acl.T, -(Qc + Qc.T) / 2)
        out[S] = 0.5 * float(xa0 @ P @ xa0)
    return time.perf_counter() - t0, out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=int(os.environ.get("SWEEP_POINTS", 40)),
                    help="points of each ambctl sweep (the issue's goal is about 1000)")
    ap.add_argument("--reference-points", type=int, default=8,
                    help="points of the hand-written script (a), per round")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--inner", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if not args.inner:                  # BLAS on one thread, as the other benchmarks
        cmd = [sys.executable, str(ROOT / "benchmarks" / "pinned.py"), __file__,
               "--inner", "--points", str(args.points), "--reference-points",
               str(args.reference_points), "--repeat", str(args.repeat)]
        raise SystemExit(subprocess.run(cmd, cwd=ROOT).returncode)
    sys.path.insert(0, str(ROOT))
    n, k = args.points, args.reference_points
    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    rounds = {"one_worker": [], "two_workers": [], "reference": [], "floor": []}
    check = {}
    for i in range(args.repeat):          # interleaved: load hits all alike
        w1, J1 = run_ambctl(n, 1, tmp / f"w1_{i}")
        w2, J2 = run_ambctl(n, 2, tmp / f"w2_{i}")
        vals = s_values(n)[:: max(1, n // k)][:k]
        wa, Ja = run_reference(vals)
        wb, Jb = run_floor(s_values(n))
        rounds["one_worker"].append(n / w1)
        rounds["two_workers"].append(n / w2)
        rounds["reference"].append(len(vals) / wa)
        rounds["floor"].append(n / wb)
        S0 = vals[0]
        check = {"S": S0, "ambctl_1": J1[S0], "ambctl_2": J2[S0], "reference": Ja[S0],
                 "floor": Jb[S0]}
        print(f"round {i + 1}: points/s: 1 worker {n / w1:.2f}, 2 workers {n / w2:.2f}, "
              f"(a) {len(vals) / wa:.2f}, (b) {n / wb:.1f}")
    med = {k_: statistics.median(v) for k_, v in rounds.items()}
    agree = max(abs(check[k_] - check["floor"]) / abs(check["floor"])
                for k_ in ("ambctl_1", "ambctl_2", "reference"))
    res = {
        "benchmark": "sweep", "config": str(CONFIG.relative_to(ROOT)),
        "overrides": OVERRIDES, "points": n, "reference_points": k,
        "repeat": args.repeat, "cpus": os.cpu_count(),
        "load_average": os.getloadavg(),
        "points_per_s_median": med, "points_per_s_all": rounds,
        "ratio_one_worker_over_reference": med["one_worker"] / med["reference"],
        "ratio_floor_over_one_worker": med["floor"] / med["one_worker"],
        "scaling_two_over_one": med["two_workers"] / med["one_worker"],
        "goals": {"one_worker_over_reference": 3.0, "floor_over_one_worker": 2.0,
                  "scaling_two_over_one": 1.8},
        "J_check": check, "J_agreement": agree,
        "note": "ambctl: run_sweep to the design stage (validation, checks, lqr_rate, "
                "exact cost, full-model check: the isotropic loop's poles from its "
                "half-size problem, real at standstill), the model and reduction "
                "shared; (a) "
                "rebuilds and reduces per point, python-control lqr + lyap; (b) scipy "
                "care + lyapunov on precomputed matrices. Throughputs include each "
                "sweep's start (plan, shared stages, pool start)."}
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "sweep.json").write_text(json.dumps(res, indent=2) + "\n")
    print(json.dumps({k_: res[k_] for k_ in ("points_per_s_median",
                                             "ratio_one_worker_over_reference",
                                             "ratio_floor_over_one_worker",
                                             "scaling_two_over_one", "J_agreement")},
                     indent=2))
    if agree > 1e-5:
        raise SystemExit(f"bench_sweep: J disagrees by {agree:.2e} (limit 1e-5)")


if __name__ == "__main__":
    main()
