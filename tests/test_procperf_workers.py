"""``ambctl.workers.run_jobs``: the jobs' results in their order, whichever process ran
them, a job the worker failed on run again (and its error raised) in the caller, and
``report.output_files`` making the same files, in the same order, with a worker as in
turn (the invariant the module promises; the files are compared byte for byte, except
the MATLAB file's header, which holds the time it was written)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from ambctl import workers

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")

ROOT = Path(__file__).resolve().parents[1]


def test_results_in_the_jobs_order():
    jobs = [lambda k=k: {"k": k, "square": k * k} for k in range(20)]
    order = list(range(19, -1, -1))
    got = workers.run_jobs(jobs, workers=2, order=order)
    assert got == [{"k": k, "square": k * k} for k in range(20)]
    assert got == workers.run_jobs(jobs, workers=1)


def test_jobs_the_worker_failed_are_run_by_the_caller():
    parent = os.getpid()

    def job(k):
        if os.getpid() != parent:
            raise RuntimeError("fails in the worker only")
        return {"k": k, "pid": os.getpid()}

    got = workers.run_jobs([lambda k=k: job(k) for k in range(6)], workers=2)
    assert [g["k"] for g in got] == list(range(6))
    assert {g["pid"] for g in got} == {parent}


def test_an_error_is_raised_in_the_caller():
    def bad():
        raise ValueError("bad job")

    with pytest.raises(ValueError, match="bad job"):
        workers.run_jobs([lambda: {}, bad, lambda: {}], workers=2)
    with pytest.raises(ChildProcessError):        # the worker was waited for
        os.waitpid(-1, os.WNOHANG)


def test_order_must_be_a_permutation():
    with pytest.raises(ValueError, match="permutation"):
        workers.run_jobs([lambda: {}, lambda: {}], workers=2, order=[0, 0])


@pytest.mark.slow
def test_output_files_same_with_a_worker():
    import ambctl
    from ambctl import report

    result = ambctl.run(ambctl.load(ROOT / "configs" / "houlston_example1.yaml"),
                        until="simulate")
    alone = report.output_files(result, plots=True, workers=1)
    shared = report.output_files(result, plots=True, workers=2)
    assert list(shared) == list(alone)
    assert sum(name.endswith(".png") for name in alone) >= 4

    def body(name, data):
        return data[128:] if name.endswith(".mat") else data     # .mat: a dated header

    assert [k for k in alone if body(k, alone[k]) != body(k, shared[k])] == []
