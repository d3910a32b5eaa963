"""BLAS threads: limit the OpenBLAS thread pools while ambctl computes.

ambctl's matrices are small (tens to a few hundred states), where OpenBLAS's threads
spin on the cores instead of working: on a loaded two-core machine, ``ambctl simulate
configs/houlston_example2.yaml`` took several times the CPU with OpenBLAS's default
thread count than with one thread (benchmarks/bench_blas_threads.py). The CLI therefore
runs its commands inside ``limit_blas_threads(n)`` (``ambctl --blas-threads N``, default
``DEFAULT_THREADS``); the library leaves the threads alone unless asked.

threadpoolctl limits only the BLAS libraries loaded when the limit is set, and numpy,
scipy and slycot each bring their own OpenBLAS: they are imported first here. The
limit is undone when the ``with`` block ends; forked processes (the plotting worker,
``ambctl sweep --workers``) inherit it.
"""

from __future__ import annotations

import contextlib
from typing import Iterator

#: the CLI's default: one thread (ambctl's matrices are small; see the module docstring)
DEFAULT_THREADS = 1


def _load_blas() -> None:
    """Import the modules that each load an OpenBLAS, so that a limit reaches them."""
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401

    try:
        import slycot  # noqa: F401
    except ImportError:                 # python-control works without it
        pass


def blas_threads() -> dict[str, int]:
    """The thread count of each BLAS library loaded in this process.

    Returns
    -------
    dict of str to int
        File path of each loaded BLAS library -> its current number of threads.
    """
    from threadpoolctl import threadpool_info

    return {p["filepath"]: p["num_threads"] for p in threadpool_info()
            if p["user_api"] == "blas"}


@contextlib.contextmanager
def limit_blas_threads(threads: int | None) -> Iterator[None]:
    """Run a block with every loaded BLAS library on at most ``threads`` threads.

    Parameters
    ----------
    threads : int or None
        Maximum number of BLAS threads, at least 1; None or 0 leaves the libraries'
        own settings (OpenBLAS: one thread per core, or ``OPENBLAS_NUM_THREADS``).

    Yields
    ------
    None
        The block runs with the limit; the previous thread counts are restored after it.

    Raises
    ------
    ValueError
        If ``threads`` is negative.

    Examples
    --------
    >>> from ambctl.blas import blas_threads, limit_blas_threads
    >>> with limit_blas_threads(1):
    ...     max(blas_threads().values())
    1
    """
    if threads is not None and threads < 0:
        raise ValueError(f"threads: expected a number of threads >= 0, got {threads}")
    if not threads:
        yield
        return
    from threadpoolctl import threadpool_limits

    _load_blas()
    with threadpool_limits(limits=threads, user_api="blas"):
        yield
