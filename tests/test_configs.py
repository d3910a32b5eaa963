"""Every shipped config runs, passes its checks, and matches its golden values.

Golden values (tests/golden/*.json) are regression values from
tests/golden/regenerate.py, kept apart from the literature values in tests/reference.
What they hold and each quantity's tolerance: tests/golden_values.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ambctl.config import load
from ambctl.design.registry import OUTPUT_FEEDBACK, get
from ambctl.pipeline import run
from golden_values import compare, golden
from tolerances import GAMMA_TOLERANCE, SDP_GAMMA_REL

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_shipped_config_runs_and_matches_golden(path):
    result = run(load(path), until="simulate")
    assert result.passed, result.failures
    stored = json.loads((ROOT / "tests" / "golden" / f"{path.stem}.json").read_text())
    rows = compare(golden(result), stored)
    off = [f"{name}: {dev:.3g} (tolerance {tol:.1g})" for name, dev, tol in rows
           if not dev <= tol]
    assert not off, "golden values moved (tests/golden/regenerate.py --check):\n" + \
        "\n".join(off)
    for kind, ev in result.designs.items():
        if get(kind).family != OUTPUT_FEEDBACK:
            continue
        d = ev.design
        if not hasattr(d, "gamma_optimal"):      # the decentralised PID: no γ to check
            continue
        # a rebuilt controller's achieved norms depend on the solver path: they are
        # checked against their bounds, not against stored values. No controller beats
        # the optimum, which the SDP's γ overestimates by at most SDP_GAMMA_REL
        assert d.gamma_optimal * (1 - SDP_GAMMA_REL) <= d.gamma_achieved \
            <= d.gamma_bound * (1 + GAMMA_TOLERANCE), kind
        if d.h2_bound is not None:
            assert d.h2_norm <= d.h2_bound * (1 + GAMMA_TOLERANCE), kind
