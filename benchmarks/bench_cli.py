"""Whole-process time of ``ambctl --help`` and ``ambctl design`` beside references.

- ``ambctl --help`` against ``python -c "import control"`` (what --help must not pay).
- ``ambctl design configs/houlston_example1.yaml`` against a hand-written python-control
  script doing the same design (benchmarks/reference_design_example1.py), both started
  through benchmarks/pinned.py, which pins BLAS to one thread with threadpoolctl.

Runs are interleaved (ours, reference, ours, ...) so that machine load hits both alike;
the figures are medians, and the ratio is of medians measured in this one run.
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
AMBCTL = str(Path(PY).parent / "ambctl")
REPEAT = 7


def wall(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)
    return time.perf_counter() - t0


def compare(name: str, ours: list[str], reference: list[str], note: str) -> dict:
    wall(ours), wall(reference)                       # warm the file cache
    a, b = [], []
    for _ in range(REPEAT):
        a.append(wall(ours))
        b.append(wall(reference))
    res = {"benchmark": name, "note": note, "repeat": REPEAT,
           "ours_cmd": " ".join(ours), "reference_cmd": " ".join(reference),
           "ours_median_s": statistics.median(a), "reference_median_s": statistics.median(b),
           "ratio_ours_over_reference": statistics.median(a) / statistics.median(b),
           "ours_all_s": a, "reference_all_s": b}
    print(f"{name}: ambctl {res['ours_median_s']:.3f} s, reference "
          f"{res['reference_median_s']:.3f} s, ratio {res['ratio_ours_over_reference']:.2f}")
    return res


def main() -> None:
    RESULTS.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp())
    example = str(ROOT / "configs" / "houlston_example1.yaml")
    results = [
        compare("help", [AMBCTL, "--help"], [PY, "-c", "import control"],
                "ambctl --help must not import python-control; the reference is the "
                "import alone"),
        compare("design_example1",
                [PY, "benchmarks/pinned.py", "-m", "ambctl", "design", example,
                 "--out", str(tmp / "ambctl")],
                [PY, "benchmarks/pinned.py", "benchmarks/reference_design_example1.py",
                 example, str(tmp / "ref.json")],
                "BLAS pinned to one thread (threadpoolctl) on both sides; ambctl also "
                "validates the config (pydantic, stabilisability/detectability) and writes "
                "design.json, .npz and .mat"),
    ]
    (RESULTS / "cli.json").write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
