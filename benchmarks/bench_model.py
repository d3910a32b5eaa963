"""Model build + lowest 12 modes: the Houlston example-2 reconstruction and a 2 000-element
rotor (8 004 DOF, sparse shift-invert eigen solve), each beside a reference in the same run.

The reference for each is the same eigenproblem solved densely by LAPACK
(scipy.linalg.eig on the first-order pencil) for the Houlston model, and, for the large
rotor, a bare scipy eigs call on the same pencil (so the ratio shows ambctl's overhead).
BLAS is pinned to one thread (threadpoolctl). Figures are medians of REPEAT runs.
Goals (issue 3): under 40 ms and under 1 s.
"""

from __future__ import annotations

import json
import statistics
import time
from pathlib import Path

import scipy.linalg as sla
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_limits

from ambctl.config import load
from ambctl.config.sections import RotorSection
from ambctl.model.modes import _pencil, modes
from ambctl.model.rotor import build_rotor

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
REPEAT = 7

LARGE = {"shaft": [{"length": 2.0, "diameter": 0.05, "elements": 2000}],
         "discs": [{"at": 0.5, "diameter": 0.3, "thickness": 0.03},
                   {"at": 1.5, "diameter": 0.3, "thickness": 0.03}],
         "bearings": [{"name": "A", "at": 0.1, "k_i": 100.0, "k_s": -1.0e5},
                      {"name": "B", "at": 1.9, "k_i": 100.0, "k_s": -1.0e5}],
         "sensors": [{"name": "A", "at": 0.1}, {"name": "B", "at": 1.9}],
         "damping": {"rayleigh": {"alpha": 1.0, "beta": 1.0e-6}}, "speed_rpm": 3000}


def timed(fn) -> list[float]:
    fn()
    out = []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def case(name: str, rotor_section, reference, goal: float) -> dict:
    def ours():
        modes(build_rotor(rotor_section), n_modes=12)

    model = build_rotor(rotor_section)
    A, B = _pencil(model, model.speed)
    ref = timed(lambda: reference(A, B))
    mine = timed(ours)
    res = {"benchmark": name, "dofs": model.n_dofs, "repeat": REPEAT,
           "ambctl_build_plus_12_modes_median_s": statistics.median(mine),
           "reference_median_s": statistics.median(ref),
           "ratio_ambctl_over_reference": statistics.median(mine) / statistics.median(ref),
           "goal_s": goal, "meets_goal": statistics.median(mine) < goal,
           "ambctl_all_s": mine, "reference_all_s": ref}
    print(f"{name}: {model.n_dofs} DOF, ambctl {res['ambctl_build_plus_12_modes_median_s']:.4f}"
          f" s (goal {goal} s), reference {res['reference_median_s']:.4f} s")
    return res


def main() -> None:
    RESULTS.mkdir(parents=True, exist_ok=True)
    houlston = load(ROOT / "configs" / "houlston_example2.yaml").rotor
    with threadpool_limits(limits=1, user_api="blas"):
        results = [
            case("houlston_example2", houlston,
                 lambda A, B: sla.eig(A.toarray(), B.toarray()), 0.040),
            case("rotor_2000_elements", RotorSection.model_validate(LARGE),
                 lambda A, B: spla.eigs(A, k=30, M=B, sigma=-1.0), 1.0),
        ]
    note = ("reference: houlston = dense LAPACK QZ of the same pencil (eigenvalues only "
            "would be faster; ambctl returns shapes and whirl); 2000 elements = bare "
            "scipy eigs (shift-invert) of the same pencil. BLAS pinned to 1 thread.")
    (RESULTS / "model.json").write_text(json.dumps({"note": note, "results": results},
                                                   indent=2) + "\n")


if __name__ == "__main__":
    main()
