"""Run a script or module with BLAS pinned to one thread (threadpoolctl).

    python benchmarks/pinned.py SCRIPT.py [args...]
    python benchmarks/pinned.py -m MODULE [args...]

numpy is imported first so that threadpoolctl can find its BLAS; every benchmark that
uses this launcher pays the same start-up for it, on both sides of a ratio.
"""

import runpy
import sys

import numpy  # noqa: F401  (loads the BLAS that threadpoolctl limits)
from threadpoolctl import threadpool_limits

threadpool_limits(limits=1, user_api="blas")
if sys.argv[1] == "-m":
    module = sys.argv[2]
    sys.argv = [module] + sys.argv[3:]
    runpy.run_module(module, run_name="__main__", alter_sys=True)
else:
    script = sys.argv[1]
    sys.argv = sys.argv[1:]
    runpy.run_path(script, run_name="__main__")
