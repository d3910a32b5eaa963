"""Run independent jobs (a run's output files) in this process and one forked worker.

Rendering a run's PNGs is matplotlib's Python code, one core's work: on a machine with
a second free core, ``run_jobs`` forks the process once (the worker inherits every
computed result and every imported module, so nothing is pickled or imported again),
and the two processes take the jobs one at a time from a shared pipe of job numbers
until it is empty. The worker sends back the bytes of its jobs' files; the jobs' results
are returned in the jobs' order, so the outcome is the same as running them in turn.
A job the worker did not finish (it raised, or was killed) is run again here, so its
error, if any, is raised in this process as it would be without a worker.

Only where ``os.fork`` exists (Linux, macOS); elsewhere, with one usable core, or for a
single job, the jobs run in turn. The CPU time is the same either way (the worker's is
counted in this process's children's time once it has been waited for); the wall time is
shorter by up to the worker's share.
"""

from __future__ import annotations

import os
import pickle
import signal
from typing import Callable


def usable_cores() -> int:
    """The CPU cores this process may run on (``os.sched_getaffinity`` where it exists).

    Returns
    -------
    int
    """
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def default_workers() -> int:
    """Processes ``run_jobs`` uses by default: 2 where a fork is possible and a second
    core is free (the load average of the last minute at most the usable cores less
    one), else 1. On a busy machine a worker shortens nothing and costs CPU time: the
    forked copy's pages are copied as its Python objects are touched (measured on the
    spindle's 12 PNGs at load 10 on 2 cores: 1.7 s of CPU in turn, 1.7-2.3 s with a
    worker, and no shorter).

    Returns
    -------
    int
    """
    if not hasattr(os, "fork"):
        return 1
    cores = usable_cores()
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):
        load = 0.0
    return 2 if cores >= 2 and load <= cores - 1 else 1


def _read_all(fd: int) -> bytes:
    chunks = []
    while True:
        chunk = os.read(fd, 1 << 20)
        if not chunk:
            return b"".join(chunks)
        chunks.append(chunk)


def _take(fd: int) -> int | None:
    """The next job number from the shared pipe (one byte: a pipe read of one byte is
    atomic, so each job goes to one process), None when it is empty."""
    b = os.read(fd, 1)
    return b[0] if b else None


def run_jobs(jobs: list[Callable[[], dict]], *, workers: int | None = None,
             order: list[int] | None = None) -> list[dict]:
    """Run each job (a function of no arguments returning a dict) and return the results.

    Parameters
    ----------
    jobs : list of callable
        At most 255 jobs, independent of each other; each returns a picklable dict.
        Each process takes the next job (in ``order``) when it is free.
    workers : int, optional
        1 for running the jobs in turn here, 2 for this process and one forked worker;
        default ``default_workers()``.
    order : list of int, optional
        The order the jobs are taken in (a permutation of their indices; default
        theirs): the longest first.

    Returns
    -------
    list of dict
        The results, in the jobs' order.
    """
    n = len(jobs)
    workers = default_workers() if workers is None else workers
    if workers < 2 or n < 2 or n > 255 or not hasattr(os, "fork"):
        return [job() for job in jobs]
    order = list(range(n)) if order is None else list(order)
    if sorted(order) != list(range(n)):
        raise ValueError(f"order: expected a permutation of 0..{n - 1}, got {order}")
    tokens_r, tokens_w = os.pipe()
    os.write(tokens_w, bytes(order))            # n <= 255 bytes: fits in any pipe buffer
    os.close(tokens_w)
    out_r, out_w = os.pipe()
    pid = os.fork()
    if pid == 0:                                # the worker
        code = 0
        try:
            os.close(out_r)
            signal.signal(signal.SIGINT, signal.SIG_DFL)    # Ctrl-C: just stop
            done = {}
            try:
                while (k := _take(tokens_r)) is not None:
                    done[k] = jobs[k]()
            except BaseException:               # noqa: BLE001 - the parent reruns it
                code = 1
            data = pickle.dumps(done, protocol=pickle.HIGHEST_PROTOCOL)
            view = memoryview(data)
            while view:
                view = view[os.write(out_w, view):]
        except BaseException:                   # noqa: BLE001 - never return to the caller
            code = 1
        finally:
            os._exit(code)                      # no atexit handlers, no stdio flushed twice
    os.close(out_w)
    results: dict[int, dict] = {}
    reaped = False
    try:
        while (k := _take(tokens_r)) is not None:
            results[k] = jobs[k]()
        try:
            theirs = pickle.loads(_read_all(out_r))
        except Exception:                       # noqa: BLE001 - killed mid-write: rerun
            theirs = {}
        os.waitpid(pid, 0)
        reaped = True
        results.update(theirs)
        for k in range(n):                      # what the worker did not finish
            if k not in results:
                results[k] = jobs[k]()
    finally:
        if not reaped:                          # an error or Ctrl-C here: stop it
            try:
                os.kill(pid, signal.SIGTERM)
                os.waitpid(pid, 0)
            except OSError:
                pass
        os.close(out_r)
        os.close(tokens_r)
    return [results[k] for k in range(n)]
