"""Running a sweep's points: in this process, on a local process pool, or on a Dask
distributed cluster (``--scheduler``). Every way gives each point to ``run_point`` and
hands each finished record to a callback as it arrives (the order may differ; the files
are ordered at the end, ``results.finish``).

- ``workers=1`` (no scheduler): one point after the other in this process.
- ``workers=N``: the first point in this process, then a ``ProcessPoolExecutor`` of N
  processes for the others (forked where the platform allows it, so that the workers
  start with the modules the first point imported; spawned otherwise), each given the
  shared context once, by its initializer.
- ``scheduler="local:N"``: a ``distributed.LocalCluster`` of N single-threaded worker
  processes; ``scheduler="tcp://host:8786"`` (or ``tls://``): an existing cluster's
  scheduler. The context is scattered to the workers once (``broadcast``); each task
  carries only its point. The workers need the same ambctl and the config's matrix
  files at the same paths.
"""

from __future__ import annotations

import os
import re
import typing

from .points import Context, run_point

_SCHEDULER = re.compile(r"^(local:(\d+)|(tcp|tls)://\S+)$")

#: the shared context of a pool worker process (set by its initializer)
_WORKER_CONTEXT: Context | None = None


def _init_worker(ctx: Context) -> None:
    global _WORKER_CONTEXT
    _WORKER_CONTEXT = ctx


def _pool_point(point, pid: str) -> dict:
    return run_point(_WORKER_CONTEXT, point, pid)


def _dask_point(point, pid: str, ctx: Context) -> dict:
    return run_point(ctx, point, pid)


def check_scheduler(address: str) -> str:
    """Check a ``--scheduler`` address, and that dask.distributed is installed.

    Parameters
    ----------
    address : str
        ``local:N`` (a LocalCluster of N workers) or ``tcp://host:port`` (``tls://``).

    Returns
    -------
    str
        The address.

    Raises
    ------
    ConfigError
        For another form, N < 1, or when ``distributed`` cannot be imported (install
        ``ambctl[dask]``).
    """
    from ..errors import ConfigError, Problem

    m = _SCHEDULER.match(address.strip())
    if not m or (m.group(2) is not None and int(m.group(2)) < 1):
        raise ConfigError("--scheduler", [Problem("--scheduler", (
            f"expected local:N (a local Dask cluster of N >= 1 workers) or "
            f"tcp://host:port (a running Dask scheduler), got {address!r}"))])
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ConfigError("--scheduler", [Problem("--scheduler", (
            "needs dask.distributed, which is not installed: pip install "
            "'ambctl[dask]' (or dask[distributed]>=2024.1)"))]) from None
    return address.strip()


def default_workers() -> int:
    """The CPU count this process may use (``--workers`` default).

    Returns
    -------
    int
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def execute(ctx: Context, todo: typing.Sequence[tuple], *, workers: int = 1,
            scheduler: str | None = None,
            on_record: typing.Callable[[dict], None]) -> None:
    """Run points and hand each finished record to ``on_record`` (in this process).

    Parameters
    ----------
    ctx : Context
        The sweep's shared context.
    todo : sequence of (Point, str)
        The points to run and their ids.
    workers : int
        Local worker processes (1: in this process); ignored with ``scheduler``.
    scheduler : str, optional
        ``local:N`` or ``tcp://host:port``: run on Dask (``check_scheduler``).
    on_record : callable
        ``(record) -> None``, called as each point finishes.
    """
    if not todo:
        return
    if scheduler is not None:
        _execute_dask(ctx, todo, scheduler, on_record)
    elif workers <= 1 or len(todo) == 1:
        for point, pid in todo:
            on_record(run_point(ctx, point, pid))
    else:
        # the first point here: the workers are then forked with the design's modules
        # imported (python-control, the sign-off), instead of each importing them
        # (its record is handed on once the workers are forked: the callback may start
        # a progress bar's thread, which a fork must not copy mid-write)
        point, pid = todo[0]
        first = run_point(ctx, point, pid)
        _execute_pool(ctx, todo[1:], workers, on_record, first)


def _execute_pool(ctx: Context, todo, workers: int, on_record, first: dict) -> None:
    if not todo:
        on_record(first)
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    pool = ProcessPoolExecutor(max_workers=min(workers, len(todo)),
                               mp_context=mp.get_context(method),
                               initializer=_init_worker, initargs=(ctx,))
    try:
        futures = [pool.submit(_pool_point, point, pid) for point, pid in todo]
        on_record(first)                  # the workers are running (forked at submit)
        for fut in as_completed(futures):
            on_record(fut.result())
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()              # the workers are this sweep's own processes
        raise
    pool.shutdown(wait=True)


def _execute_dask(ctx: Context, todo, scheduler: str, on_record) -> None:
    import logging

    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler.startswith("local:"):
        cluster = LocalCluster(n_workers=int(scheduler.split(":", 1)[1]),
                               threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
    else:
        client = Client(scheduler, timeout="30s")
    try:
        shared = client.scatter(ctx, broadcast=True)
        futures = [client.submit(_dask_point, point, pid, shared, pure=False)
                   for point, pid in todo]
        for fut in as_completed(futures):
            on_record(fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
