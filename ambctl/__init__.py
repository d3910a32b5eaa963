"""ambctl: design and simulate controllers for rotors on active magnetic bearings.

The pipeline, in order (each name is loaded on first use, so that ``import ambctl`` and
``ambctl --help`` stay light):

- ``load``, ``validate``       config.py     YAML -> Config (every input check)
- ``build_plant``              model.py      Config -> Plant
- ``resolve_weights``          design/weights.py
- ``design.design``            design/       Plant + Weights -> Controller (the types:
                               design/registry.py)
- ``loop.close``               loop.py       Controller + plant -> ClosedLoop
- ``loop_modes.spectrum``      loop_modes.py a closed loop's poles as rotor modes (whirl,
                               station; a sampled pole on its own branch);
                               eigen_path.py: one design's loop's eigen-decomposition
                               followed along the speed
- ``evaluate``, ``quadratic_cost``  cost.py  the eq.-(7) cost, exactly, with checks
- ``simulate.simulate``        simulate.py   closed-loop response -> SimResult
- ``run``                      pipeline.py   all of the above -> RunResult
- ``sweep.run_sweep``          sweep/        ``run`` over a grid of config values
                               (``ambctl sweep``), the shared stages run once
- ``read_saved``               saved.py      a saved run's controllers, the design source
                               of ``run(cfg, saved=...)`` (``ambctl check``)
- ``limit_blas_threads``       blas.py       a ``with`` block on at most N BLAS threads
                               (``ambctl --blas-threads N``, default 1)
- report.py (JSON, CSV, gains), plots.py (PNG), workers.py (a run's files made in
  this process and one forked worker), cli.py (the ``ambctl`` command)

Every signal is named by what it is and carries its unit (signals.py): ``i_<bearing>``
[A], ``F_<actuator>`` [N], ``y_<sensor>`` [V], with ``_x``/``_y`` per axis.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_PUBLIC = {
    "load": "config", "validate": "config", "Config": "config",
    "build_plant": "model",
    "resolve_weights": "design.weights",
    "evaluate": "cost", "quadratic_cost": "cost",
    "run": "pipeline", "RunResult": "pipeline",
    "read_saved": "saved",
    "limit_blas_threads": "blas",
    "AmbctlError": "errors", "ConfigError": "errors", "ModelError": "errors",
    "DesignError": "errors", "SimulationError": "errors",
}
_MODULES = ("errors", "types", "signals", "config", "model", "design", "loop", "cost",
            "simulate", "pipeline", "sweep", "saved", "report", "plots", "blas", "cli")
__all__ = list(_PUBLIC)


# The stages named like their modules (design, simulate) are reached through them:
# ambctl.design.design, ambctl.simulate.simulate.


def __getattr__(name: str):
    if name in _PUBLIC:
        value = getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)
        globals()[name] = value
        return value
    if name in _MODULES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'ambctl' has no attribute {name!r}")
