"""Regenerate the golden values of every shipped config (review the diff before committing).

    .venv/bin/python tests/golden/regenerate.py
"""

from __future__ import annotations

import json
from pathlib import Path

HERE = Path(__file__).resolve().parent
CONFIGS = HERE.parents[1] / "configs"


def golden(config_path: Path) -> dict:
    """The regression values of one config: gains, costs and poles of every controller."""
    from ambctl.config import load
    from ambctl.pipeline import run

    result = run(load(config_path), until="simulate")
    out = {}
    if result.modes:
        out["modes_hz"] = [[m.natural_frequency_hz for m in ms.modes] for ms in result.modes]
    if result.reduced is not None:
        out["reduction_response_error"] = result.reduced.response_error
    out["designs"] = {}
    for kind, ev in result.designs.items():
        if not hasattr(ev, "cost"):               # an output-feedback (H∞) design
            out["designs"][kind] = {"gamma_achieved": ev.gamma_achieved,
                                    "gamma_optimal": ev.gamma_optimal,
                                    "h2_norm": ev.h2_norm, "order": ev.controller.order}
            continue
        poles = ev.controller.closed_loop.poles
        out["designs"][kind] = {"gain": ev.controller.gain.tolist(),
                     "J": None if ev.cost is None else ev.cost.J,
                     "poles_re": poles.real.tolist(), "poles_im": poles.imag.tolist()}
        if kind in result.simulations:
            out["designs"][kind]["J_sim"] = result.simulations[kind].J_sim
    return out


def main() -> None:
    for path in sorted(CONFIGS.glob("*.yaml")):
        target = HERE / f"{path.stem}.json"
        target.write_text(json.dumps(golden(path), indent=1) + "\n")
        print(f"wrote {target}")


if __name__ == "__main__":
    main()
