"""BLAS threads: ``ambctl.blas.limit_blas_threads`` and ``ambctl --blas-threads N``.

Sources: threadpoolctl's ``threadpool_info`` (the thread count each loaded BLAS library
reports) is the measure of the limit; the results with 1 and 2 threads are compared with
each other (the same algorithms, only the order of BLAS's sums may differ). The tests
keep the environment's OPENBLAS_* variables (the default may itself be one thread).
"""

from __future__ import annotations

import doctest
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg  # noqa: F401  (loaded before the "before" counts: its own OpenBLAS)
import slycot  # noqa: F401  (likewise)
from typer.testing import CliRunner

import ambctl
import ambctl.blas
from ambctl.blas import blas_threads, limit_blas_threads
from ambctl.cli import app

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE1 = ROOT / "configs" / "houlston_example1.yaml"
EXAMPLE2 = ROOT / "configs" / "houlston_example2.yaml"
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(
    [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}


def test_limit_sets_every_loaded_blas_and_restores_it():
    before = blas_threads()
    with limit_blas_threads(1):
        inside = blas_threads()
    # numpy, scipy and slycot each load their own OpenBLAS: all of them are limited
    assert len(inside) >= 2
    assert set(inside.values()) == {1}, inside
    assert blas_threads() == before


def test_two_threads_and_no_limit():
    before = blas_threads()
    with limit_blas_threads(2):
        inside = blas_threads()
    # at most 2 (OpenBLAS may hold fewer on a one-core machine), at least 1
    assert all(1 <= n <= 2 for n in inside.values()), inside
    with limit_blas_threads(0):
        assert blas_threads() == before
    with limit_blas_threads(None):
        assert blas_threads() == before


def test_negative_threads_is_a_value_error():
    with pytest.raises(ValueError, match="threads: expected a number of threads >= 0"):
        with limit_blas_threads(-1):
            pass


def test_doctest():
    failed, tried = doctest.testmod(ambctl.blas)
    assert tried >= 1 and failed == 0


def test_numpydoc():
    from numpydoc.validate import validate

    for name in ("blas_threads", "limit_blas_threads"):
        errors = [(c, m) for c, m in validate(f"ambctl.blas.{name}")["errors"]
                  if c in {"GL08", "PR01", "PR02", "SS01"}]
        assert not errors, (name, errors)


@pytest.fixture
def probe(monkeypatch):
    """Record the BLAS thread counts at the end of each pipeline run (still inside it,
    after every stage and the libraries they loaded)."""
    import ambctl.pipeline

    seen = []
    real = ambctl.pipeline.run

    def run(*args, **kwargs):
        result = real(*args, **kwargs)
        seen.append(blas_threads())
        return result

    monkeypatch.setattr(ambctl.pipeline, "run", run)
    return seen


@pytest.mark.parametrize("args, expected", [
    ([], 1),                                   # the default: one thread
    (["--blas-threads", "1"], 1),
    (["--blas-threads", "2"], 2),
])
def test_cli_limits_threads_while_it_runs(tmp_path, probe, args, expected):
    before = blas_threads()
    res = CliRunner().invoke(app, [*args, "design", str(EXAMPLE1), "-o", str(tmp_path),
                                   "--set", "output.plots=false"],
                             env={"AMBCTL_BLAS_THREADS": None})
    assert res.exit_code == 0, res.output
    assert len(probe) == 1
    assert all(1 <= n <= expected for n in probe[0].values()), probe
    if expected == 1:
        assert set(probe[0].values()) == {1}
    assert blas_threads() == before            # the limit ends with the command


def test_cli_zero_leaves_the_library_setting(tmp_path, probe):
    before = blas_threads()
    res = CliRunner().invoke(app, ["--blas-threads", "0", "validate", str(EXAMPLE1)])
    assert res.exit_code == 0, res.output
    assert {k: probe[0][k] for k in before} == before


def test_cli_environment_variable(tmp_path, probe):
    res = CliRunner().invoke(app, ["validate", str(EXAMPLE1)],
                             env={"AMBCTL_BLAS_THREADS": "1"})
    assert res.exit_code == 0, res.output
    assert set(probe[0].values()) == {1}


@pytest.mark.parametrize("value", ["-1", "two"])
def test_cli_bad_value_is_exit_2_without_traceback(value):
    res = subprocess.run([sys.executable, "-m", "ambctl", "--blas-threads", value,
                          "validate", str(EXAMPLE1)], capture_output=True, text=True,
                         timeout=60, env=ENV, cwd=ROOT)
    assert res.returncode == 2
    assert "--blas-threads" in res.stderr and "Traceback" not in res.stderr


def test_help_loads_no_blas():
    code = ("import sys\nsys.argv = ['ambctl', '--help']\nfrom ambctl.cli import main\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "print('HEAVY', [m for m in ('numpy', 'threadpoolctl', 'control', 'cvxpy', "
            "'matplotlib') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, env=ENV, cwd=ROOT).stdout
    assert "--blas-threads" in out and "HEAVY []" in out


@pytest.mark.slow
def test_design_is_the_same_with_one_and_two_threads():
    """Houlston example 2 (the rotor's lqr_rate design and the full-model check on its
    322 states, where OpenBLAS threads the products): the same controller and cost."""
    cfg = ambctl.load(EXAMPLE2)
    runs = {}
    for n in (1, 2):
        with limit_blas_threads(n):
            runs[n] = ambctl.run(cfg, until="design").main
    a, b = runs[1], runs[2]

    def realisation(e):
        c = e.controller
        return np.block([[c.A, c.B], [c.C, c.D]])

    # rounding: only the order of BLAS's sums differs (a few ulps per product), grown by
    # the Riccati solve's conditioning; 1e-8 of the norm leaves a factor 1e7 for that,
    # while any change of the design (weights, model) moves the gain by percents
    ka, kb = realisation(a), realisation(b)
    assert np.linalg.norm(ka - kb) <= 1e-8 * np.linalg.norm(ka)
    assert abs(a.cost.J - b.cost.J) <= 1e-8 * abs(a.cost.J)
    pa, pb = np.sort_complex(np.asarray(a.poles)), np.sort_complex(np.asarray(b.poles))
    assert pa.shape == pb.shape
    assert np.max(np.abs(pa - pb)) <= 1e-8 * np.max(np.abs(pa))
