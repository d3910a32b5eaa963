"""The reduce stage computes each model's eigenvalues and frequency responses once and
keeps σ̄ on the error grid for the reduction plot; what it keeps must equal what the
separate functions compute (``frequency_grid``, ``max_singular_values``,
``response_error``: the previous code path of the stage and of
``report.reduction_plot_data``). Same numbers through the same routines in one process,
so the tolerance is a few rounding errors relative to each curve's largest value."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import ambctl
from ambctl import report
from ambctl.reduce import frequency_grid, max_singular_values, response_error

ROOT = Path(__file__).resolve().parents[1]
RTOL = 1e-12


@pytest.fixture(scope="module", params=["sivrioglu_hinf", "houlston_example2"])
def reduced(request):
    cfg = ambctl.load(ROOT / "configs" / f"{request.param}.yaml")
    return ambctl.run(cfg, until="reduce")


def _close(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    assert np.array_equal(np.isinf(a), np.isinf(b))
    fin = np.isfinite(a)
    scale = np.max(np.abs(a[fin]))
    assert np.max(np.abs(a[fin] - b[fin])) <= RTOL * scale


def test_kept_curves_equal_the_functions(reduced):
    red = reduced.reduced
    assert red.error_grid_hz is not None and red.error_grid_hz.size > 400
    grid = frequency_grid(red.plant, red.full, red.response_error_up_to_hz)
    assert np.array_equal(red.error_grid_hz, grid)
    _close(red.sigma_full, max_singular_values(red.full, grid))
    _close(red.sigma_reduced, max_singular_values(red.plant, grid))
    err = response_error(red.plant, red.full, red.response_error_up_to_hz)
    assert abs(red.response_error - err) <= RTOL * max(err, 1e-300)


def test_plot_data_draws_the_kept_curves(reduced):
    red = reduced.reduced
    d = report.reduction_plot_data(reduced)
    assert d["f"] is red.error_grid_hz
    assert d["full"]["sigma"] is red.sigma_full
    assert d["reduced"]["sigma"] is red.sigma_reduced
    assert d["error_percent"] == pytest.approx(100 * red.response_error, rel=1e-15)
