"""CPU time of the whole ``ambctl design configs/sivrioglu_hinf.yaml`` process against a
bare python-control script that calls ``hinfsyn`` on the same generalised plant.

The plant's matrices are taken from one ``ambctl design`` run's gains.npz
(``hinf_P_A`` .. ``hinf_P_D22``), made before the timing and not timed; the reference
(benchmarks/reference_hinfsyn_process.py) reads them, builds the StateSpace and calls
``hinfsyn``. Both are separate processes started through benchmarks/pinned.py (BLAS on
one thread); the figure is the child's CPU time (user + system, from getrusage), runs
interleaved (ours, reference, ours, ...), medians of ``REPEAT``. Issue 11's goal: a ratio
of at most 1.3. Writes benchmarks/results/design_process.json.

For the floor of the goal, the same loop also times (each a pinned child process, CPU):
the same ambctl run with ``--set output.plots=false``; matplotlib's least cost of the
PNGs, that many one-axes, one-line figures (2 000 points, default ticks, zlib level 1,
the Agg ``Figure`` import included: next to nothing, python-control has imported
matplotlib already) after numpy and python-control are imported; and
``import cvxpy`` after python-control (the LMI's solver interface, which the reference
does not need). ambctl makes its PNGs in one forked worker only when a second core is
free (``ambctl.workers``); the worker's CPU time is in the child's (it is waited for).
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
RESULTS = ROOT / "benchmarks" / "results"
PY = sys.executable
REPEAT = 7
CONFIG = ROOT / "configs" / "sivrioglu_hinf.yaml"
#: the checkout's own package first (pinned.py's sys.path[0] is benchmarks/)
ENV = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def run(cmd: list[str]) -> tuple[float, float]:
    """(CPU [s], wall [s]) of one child process."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT, env=ENV)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), wall


#: matplotlib's least cost per PNG: N one-axes figures with one line, as ambctl renders
FLOOR_PNG = """
import io, sys, time
t0 = time.process_time()
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
import numpy as np
x = np.arange(2000.0)
for _ in range(int(sys.argv[1])):
    fig = Figure(figsize=(7, 5), dpi=110)
    FigureCanvasAgg(fig)
    fig.subplots().plot(x, np.sin(x / 100))
    fig.savefig(io.BytesIO(), format="png", dpi=110, pil_kwargs={"compress_level": 1})
print(time.process_time() - t0)
"""
#: import cvxpy after python-control (pinned.py imports control first)
FLOOR_CVXPY = "import time; t = time.process_time(); import cvxpy; print(time.process_time() - t)"


def child_cpu(cmd: list[str]) -> float:
    """The CPU time [s] a child reports on its stdout."""
    out = subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT, env=ENV, text=True)
    return float(out.stdout.split()[-1])


def main() -> None:
    RESULTS.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp())
    ours = [PY, "benchmarks/pinned.py", "-m", "ambctl", "design", str(CONFIG),
            "--out", str(tmp / "ambctl")]
    run(ours)                                   # also writes the plant for the reference
    gains = tmp / "gains.npz"
    (tmp / "ambctl" / "gains.npz").rename(gains)
    ref = [PY, "benchmarks/pinned.py", "benchmarks/reference_hinfsyn_process.py",
           str(gains)]
    run(ref)                                    # warm the file cache
    n_png = sum(1 for f in (tmp / "ambctl").iterdir() if f.suffix == ".png")
    no_plots = ours[:-2] + ["--out", str(tmp / "no_plots"), "--set", "output.plots=false"]
    script = tmp / "floor_png.py"
    script.write_text(FLOOR_PNG)
    script_cvxpy = tmp / "floor_cvxpy.py"
    script_cvxpy.write_text(FLOOR_CVXPY)
    a, b, c, d, e = [], [], [], [], []
    for _ in range(REPEAT):
        a.append(run(ours))
        b.append(run(ref))
        c.append(run(no_plots))
        d.append(child_cpu([PY, "benchmarks/pinned.py", str(script), str(n_png)]))
        e.append(child_cpu([PY, "benchmarks/pinned.py", str(script_cvxpy)]))
    ca, cb, cc = (statistics.median(x[0] for x in v) for v in (a, b, c))
    wa, wb, wc = (statistics.median(x[1] for x in v) for v in (a, b, c))
    png_floor, cvxpy_import = statistics.median(d), statistics.median(e)
    res = {"benchmark": "design_process_sivrioglu_hinf",
           "note": "CPU (user+sys) of each child process, BLAS pinned to one thread on "
                   "both sides; ambctl runs model, reduce, the LMI design (and its "
                   "default comparisons), Tustin, the sign-off and writes its files and "
                   "plots; the reference only hinfsyn on the same generalised plant",
           "goal_ratio": 1.3, "repeat": REPEAT,
           "ours_cmd": " ".join(ours), "reference_cmd": " ".join(ref),
           "ours_cpu_median_s": ca, "reference_cpu_median_s": cb,
           "ratio_cpu_ours_over_reference": ca / cb,
           "ours_wall_median_s": wa, "reference_wall_median_s": wb,
           "ours_cpu_all_s": [x[0] for x in a], "reference_cpu_all_s": [x[0] for x in b],
           "ours_no_plots_cpu_median_s": cc, "ours_no_plots_wall_median_s": wc,
           "ratio_cpu_no_plots_over_reference": cc / cb,
           "pngs": n_png,
           "floor_png_cpu_median_s": png_floor,
           "floor_png_note": f"{n_png} one-axes, one-line figures: matplotlib's Figure "
                             "import + the least rendering per PNG",
           "floor_cvxpy_import_cpu_median_s": cvxpy_import,
           "floor_cpu_s": cb + png_floor + cvxpy_import,
           "floor_ratio": (cb + png_floor + cvxpy_import) / cb,
           "floor_note": "reference + the PNG floor + import cvxpy: what ambctl would cost "
                         "with nothing else (no model, reduction, sign-off, files)",
           "load_average_1min": os.getloadavg()[0]}
    print(f"design process: ambctl {ca:.2f} s CPU, hinfsyn script {cb:.2f} s CPU, "
          f"ratio {ca / cb:.2f} (goal <= 1.3); without plots {cc:.2f} s ({cc / cb:.2f}); "
          f"floor {cb + png_floor + cvxpy_import:.2f} s "
          f"({(cb + png_floor + cvxpy_import) / cb:.2f}: {n_png} PNGs {png_floor:.2f} s, "
          f"cvxpy {cvxpy_import:.2f} s); wall {wa:.2f} s against {wb:.2f} s")
    (RESULTS / "design_process.json").write_text(json.dumps(res, indent=2) + "\n")


if __name__ == "__main__":
    main()
