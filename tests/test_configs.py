"""Every shipped config runs, passes its checks, and matches its golden values.

Golden values (tests/golden/*.json) are regression values from
tests/golden/regenerate.py, kept apart from the literature values in tests/reference.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ambctl.config import load
from ambctl.pipeline import run

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_shipped_config_runs_and_matches_golden(path):
    result = run(load(path), until="simulate")
    assert result.passed, result.failures
    golden = json.loads((ROOT / "tests" / "golden" / f"{path.stem}.json").read_text())
    assert set(golden["designs"]) == set(result.designs)
    for kind, ref in golden["designs"].items():
        ev = result.designs[kind]
        if "gamma_achieved" in ref:
            # SDP solutions are not reproducible to many digits across machines: 1e-3
            assert ev.controller.order == ref["order"]
            assert ev.gamma_optimal == pytest.approx(ref["gamma_optimal"], rel=1e-3)
            assert ev.gamma_achieved == pytest.approx(ref["gamma_achieved"], rel=1e-3)
            continue
        # regression tolerance: solver rounding across BLAS builds, not physics
        np.testing.assert_allclose(ev.controller.gain, ref["gain"], rtol=1e-7, atol=1e-10)
        assert ev.cost.J == pytest.approx(ref["J"], rel=1e-7)
        poles = ev.controller.closed_loop.poles
        np.testing.assert_allclose(poles.real, ref["poles_re"], rtol=1e-7, atol=1e-10)
        np.testing.assert_allclose(np.abs(poles.imag), np.abs(ref["poles_im"]),
                                   rtol=1e-7, atol=1e-10)
        assert result.simulations[kind].J_sim == pytest.approx(ref["J_sim"], rel=1e-7)
    if "modes_hz" in golden:
        got = [[m.natural_frequency_hz for m in ms.modes] for ms in result.modes]
        for a, b in zip(got, golden["modes_hz"]):
            np.testing.assert_allclose(a, b, rtol=1e-7)
    if "reduction_response_error" in golden:
        assert result.reduced.response_error == pytest.approx(
            golden["reduction_response_error"], rel=1e-4, abs=1e-12)
