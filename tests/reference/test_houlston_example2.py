"""Houlston, Garvey & Popov, numerical example 2 (section 6), as reconstructed in
configs/houlston_example2.yaml (figure 5's dimensions are not in the text; the choices are
stated in the config and the README).

Printed: J = 4.4580e10 (rate-penalised) and 6.4463e10 (LQR), "approximately 30 %" lower,
and a peak force rate of the rate-penalised design "approximately 40 %" of LQR's.

Those figures depend on the missing geometry and, it seems, on the units of the paper's
model (mm: its costs are ~1e8 times ours in SI). What a reconstruction can check is the
paper's claim itself: the rate penalty lowers the eq.-(7) cost and the peak force rate,
and both designs, made on the Guyan model, stabilise the full FE model.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ambctl.config import load
from ambctl.pipeline import run

CONFIG = Path(__file__).resolve().parents[2] / "configs" / "houlston_example2.yaml"


@pytest.fixture(scope="module")
def result():
    return run(load(CONFIG), until="simulate")


def test_guyan_model_keeps_the_lowest_bending_modes(result):
    red = result.reduced
    assert red.method == "guyan" and red.kept_states == 20
    low = [m for m in red.frequencies if m.reduced_hz < 1000]
    assert len(low) == 2 and all(abs(m.error_percent) < 0.1 for m in low)   # 439 Hz pair


def test_rate_penalty_lowers_the_cost_and_the_peak_force_rate(result):
    J_rate = result.designs["lqr_rate"].cost.J
    J_lqr = result.designs["lqr"].cost.J
    assert J_rate < J_lqr                        # the paper: about 30 % lower
    assert J_rate / J_lqr == pytest.approx(0.9028, abs=1e-3)   # this reconstruction
    peak = {k: np.abs(s.v).max() for k, s in result.simulations.items()}
    assert peak["lqr_rate"] / peak["lqr"] < 0.4  # the paper: about 40 %; here 0.1 %


def test_both_designs_stabilise_the_full_model(result):
    for kind, ev in result.designs.items():
        check = next(c for c in ev.checks if c.name == "full_model_stable")
        assert check.passed, (kind, check.detail)
    assert result.passed, result.failures
