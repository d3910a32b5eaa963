"""Plotting's share of the CPU time of ``ambctl simulate`` on both Houlston examples.

Issue 11 ("Whole-process speed") asks for plotting at most 15 % of the process's CPU.
Each run is its own process started through benchmarks/pinned.py (BLAS on one
thread, threadpoolctl); inside it, this script (as ``--child``) imports ``ambctl.plots``
(matplotlib with it: that import is charged to plotting; ``ambctl.cli`` and
``ambctl.pipeline``, which the CLI imports anyway, are imported before), wraps every ``*_plots``
function of ``ambctl.plots`` in a CPU-time counter (``time.process_time``), runs
``ambctl simulate CONFIG --out DIR`` through the CLI and reports the plotting CPU time
against the whole process's (``time.process_time`` at the end: user + system time since
the interpreter started). The figures are medians over ``REPEAT`` runs per config; the
CPU time, unlike wall time, does not count time waiting for a loaded machine's cores.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
PY = sys.executable
REPEAT = 3
CONFIGS = ("houlston_example1", "houlston_example2")
GOAL = 0.15
#: measured with the pyplot version of plots.py (commit e62296d, exported and run with
#: this script on the same machine, loaded, in this session; medians of 3): plotting CPU
#: [s] / process CPU [s]; that version wrote no summary.png
BEFORE = {"houlston_example1": {"plot_cpu_s": 2.05, "process_cpu_s": 3.43, "share": 0.596},
          "houlston_example2": {"plot_cpu_s": 4.16, "process_cpu_s": 15.33, "share": 0.273}}


def child(config: str, out: str, report: str) -> None:
    """Run ``ambctl simulate`` in this process and write the CPU times to ``report``."""
    sys.path.insert(0, str(ROOT))                  # this checkout's ambctl
    from ambctl.cli import app                     # what the CLI imports anyway
    import ambctl.pipeline  # noqa: F401

    import ambctl.workers
    # every figure in this process: a forked worker's CPU time would not be in this
    # process's process_time (ambctl uses one only when a second core is free)
    ambctl.workers.default_workers = lambda: 1

    t0 = time.process_time()
    import ambctl.plots as plots                   # matplotlib: charged to plotting
    spent = {"import": time.process_time() - t0}

    def timed(name, fn):
        def wrapper(*args, **kwargs):
            t = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[name] = spent.get(name, 0.0) + time.process_time() - t
        return wrapper

    for name in dir(plots):
        if name.endswith("_plots") and callable(getattr(plots, name)):
            setattr(plots, name, timed(name, getattr(plots, name)))

    try:
        app(["simulate", config, "--out", out], standalone_mode=False)
    except SystemExit as exc:                       # the CLI's exit code
        if exc.code not in (0, None):
            raise
    total = time.process_time()
    Path(report).write_text(json.dumps({"process_cpu_s": total, "plots_cpu_s": spent}))


def one(config: str, tmp: Path, k: int) -> dict:
    report = tmp / f"{config}_{k}.json"
    subprocess.run([PY, str(ROOT / "benchmarks" / "pinned.py"), __file__, "--child",
                    str(ROOT / "configs" / f"{config}.yaml"), str(tmp / f"{config}_{k}"),
                    str(report)], check=True, capture_output=True, cwd=ROOT)
    data = json.loads(report.read_text())
    plot = sum(data["plots_cpu_s"].values())
    drawing = plot - data["plots_cpu_s"].get("import", 0.0)
    return {"plot_cpu_s": plot, "process_cpu_s": data["process_cpu_s"],
            "share": plot / data["process_cpu_s"],
            "share_without_import": drawing / data["process_cpu_s"],
            "by_function_s": data["plots_cpu_s"]}


def main() -> None:
    RESULTS.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp())
    runs: dict[str, list] = {c: [] for c in CONFIGS}
    for k in range(REPEAT):                         # interleaved: load hits both alike
        for c in CONFIGS:
            runs[c].append(one(c, tmp, k))
    results = []
    for c in CONFIGS:
        r = runs[c]
        med = {key: statistics.median(x[key] for x in r)
               for key in ("plot_cpu_s", "process_cpu_s", "share", "share_without_import")}
        results.append({"benchmark": f"plot_share_{c}",
                        "cmd": f"ambctl simulate configs/{c}.yaml --out DIR",
                        "repeat": REPEAT, "goal_share": GOAL,
                        "plot_cpu_median_s": med["plot_cpu_s"],
                        "process_cpu_median_s": med["process_cpu_s"],
                        "share_median": med["share"], "met": med["share"] <= GOAL,
                        "share_without_import_median": med["share_without_import"],
                        "before": BEFORE.get(c), "runs": r,
                        "note": "plotting = importing ambctl.plots (matplotlib) + every "
                                "ambctl.plots.*_plots call, CPU time (process_time); BLAS "
                                "on one thread (benchmarks/pinned.py); every figure in the "
                                "measured process (no worker). share_without_import: the "
                                "same without the matplotlib import, which the process "
                                "pays with plots off too (python-control imports pyplot)"})
        print(f"{c}: plotting {med['plot_cpu_s']:.2f} s of {med['process_cpu_s']:.2f} s "
              f"CPU = {100 * med['share']:.1f} % (goal {100 * GOAL:.0f} %; without the "
              f"matplotlib import {100 * med['share_without_import']:.1f} %)")
    (RESULTS / "plots.json").write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        child(*sys.argv[2:5])
    else:
        main()
