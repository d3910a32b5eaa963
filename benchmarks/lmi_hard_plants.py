"""The LMI H∞ path on the hard-plant family of issue 11 (``tests/hard_plants.py``):
which designs pass, which fail and why, with the Hamiltonian and the SDP γ search, on
the unscaled plant (explicit W1, W2 written for scaled signals) and the machine-scaled
one (requirement weights). Writes ``benchmarks/results/lmi_hard_plants.json``.

    python benchmarks/pinned.py benchmarks/lmi_hard_plants.py [SEEDS]   # default 0-5
"""

import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from ambctl.design.hinf import hinf  # noqa: E402
from ambctl.errors import DesignError  # noqa: E402
from test_lmi_hard_plants import synthesis_plant  # noqa: E402


def main(seeds):
    rows = []
    for seed in seeds:
        for scaling in ("none", "machine"):
            P = synthesis_plant(seed, scaling)
            for search in ("hamiltonian", "lmi"):
                t0 = time.process_time()
                row = {"seed": seed, "scaling": scaling, "gamma_search": search}
                try:
                    ev = hinf(P, gamma_search=search, baseline="never")
                    d = ev.controller.design
                    row.update(status="ok" if ev.passed else "failed",
                               gamma_optimal=d.gamma_optimal, gamma_bound=d.gamma_bound,
                               gamma_achieved=d.gamma_achieved,
                               gamma_optimal_is_bound=d.gamma_optimal_is_bound,
                               search_used=(d.gamma_search or {}).get("method"),
                               notes=list(d.notes))
                except DesignError as exc:
                    row.update(status="error", message=str(exc))
                row["cpu_s"] = round(time.process_time() - t0, 2)
                rows.append(row)
                print(json.dumps(row)[:300], flush=True)
    out = ROOT / "benchmarks" / "results" / "lmi_hard_plants.json"
    out.write_text(json.dumps({"what": __doc__.split("\n\n")[0], "runs": rows}, indent=1,
                              ensure_ascii=False) + "\n")


if __name__ == "__main__":
    main([int(s) for s in sys.argv[1].split(",")] if len(sys.argv) > 1 else range(6))
