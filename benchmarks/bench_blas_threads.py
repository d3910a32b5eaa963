"""OpenBLAS on one thread against its default (one per core) for ambctl's workloads.

``ambctl --blas-threads 1`` against ``--blas-threads 0`` (the library's own setting,
threadpoolctl inside the process; the environment's OPENBLAS_* variables are kept):
``design`` and ``simulate`` on configs/houlston_example2.yaml and
configs/sivrioglu_hinf.yaml, each a child process (CPU = user + system from getrusage,
and wall time), the two settings interleaved, medians of ``REPEAT``; and, in this
process, the large-model benchmark's 2 000-element rotor (8 004 DOF, build + 12 modes,
benchmarks/bench_model.py) under ``limit_blas_threads(1)`` against no limit.
Writes benchmarks/results/blas_threads.json with the load average before and after.
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "benchmarks"))
from bench_model import LARGE  # noqa: E402

from ambctl.blas import blas_threads, limit_blas_threads  # noqa: E402

REPEAT = int(os.environ.get("BENCH_REPEAT", "3"))
SETTINGS = (1, 0)                       # --blas-threads: 1, and 0 = OpenBLAS's default
CASES = [(cmd, cfg) for cfg in ("houlston_example2", "sivrioglu_hinf")
         for cmd in ("design", "simulate")]


def child(cmd: str, cfg: str, threads: int, out: Path) -> tuple[float, float]:
    """(CPU [s], wall [s]) of one ``ambctl --blas-threads N CMD CONFIG`` process."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "ambctl", "--blas-threads", str(threads), cmd,
                    f"configs/{cfg}.yaml", "-o", str(out)], check=True,
                   capture_output=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime, wall


def large_model(threads: int) -> tuple[float, float]:
    """(CPU [s], wall [s]) of building the 2 000-element rotor and its 12 lowest modes."""
    from ambctl.config.sections import RotorSection
    from ambctl.model.modes import modes
    from ambctl.model.rotor import build_rotor

    c0, t0 = time.process_time(), time.perf_counter()
    with limit_blas_threads(threads):
        modes(build_rotor(RotorSection.model_validate(LARGE)), n_modes=12)
    return time.process_time() - c0, time.perf_counter() - t0


def summary(samples: dict[int, list[tuple[float, float]]]) -> dict:
    med = {n: (statistics.median(c for c, _ in s), statistics.median(w for _, w in s))
           for n, s in samples.items()}
    return {"cpu_s_1_thread": med[1][0], "cpu_s_default": med[0][0],
            "wall_s_1_thread": med[1][1], "wall_s_default": med[0][1],
            "cpu_ratio_default_over_1": med[0][0] / med[1][0],
            "wall_ratio_default_over_1": med[0][1] / med[1][1],
            "all_cpu_wall_s": {("1" if n else "default"): s for n, s in samples.items()}}


def main() -> None:
    load_before = os.getloadavg()
    tmp = Path(tempfile.mkdtemp())
    results = {}
    large_model(1)                                         # warm-up: imports, caches
    for cmd, cfg in CASES:
        samples = {n: [] for n in SETTINGS}
        for _ in range(REPEAT):
            for n in SETTINGS:
                samples[n].append(child(cmd, cfg, n, tmp / f"{cfg}-{cmd}-{n}"))
        results[f"{cmd} {cfg}"] = summary(samples)
        print(f"{cmd} {cfg}: {json.dumps(results[f'{cmd} {cfg}'])[:200]}")
    samples = {n: [] for n in SETTINGS}
    for _ in range(REPEAT + 2):
        for n in SETTINGS:
            samples[n].append(large_model(n))
    results["model rotor_2000_elements (8004 DOF, build + 12 modes)"] = summary(samples)
    print(f"large model: {json.dumps(summary(samples))[:200]}")
    doc = {"benchmark": "blas_threads", "repeat": REPEAT, "cores": os.cpu_count(),
           "default_threads": blas_threads(),
           "load_average_1_5_15_before": load_before,
           "load_average_1_5_15_after": os.getloadavg(),
           "method": "--blas-threads 1 against 0 (OpenBLAS default), interleaved, "
                     "medians; CPU = user + system of the child process (ambctl's "
                     "forked plotting worker included), the large model in-process",
           "results": results}
    out = ROOT / "benchmarks" / "results" / "blas_threads.json"
    out.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
