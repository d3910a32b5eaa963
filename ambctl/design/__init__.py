"""Design stage: plant + weights -> ``Controller``. One module per method family.

- ``lqr.py``: ``lqr`` (u = -G x) and ``lqr_rate`` (force-rate penalised, Houlston et al.).
- ``weights.py``: weight matrices from their config forms.
"""

from __future__ import annotations

from ..types import Controller, Plant, Weights

METHODS = ("lqr", "lqr_rate")


def design(plant: Plant, weights: Weights, *, kind: str) -> Controller:
    """Design a controller of the given kind.

    Parameters
    ----------
    plant : Plant
        The plant to control.
    weights : Weights
        Cost weights.
    kind : str
        One of ``METHODS``.

    Returns
    -------
    Controller
    """
    from . import lqr

    methods = {"lqr": lqr.lqr, "lqr_rate": lqr.lqr_rate}
    if kind not in methods:
        raise ValueError(f"unknown controller type {kind!r}; valid: {', '.join(methods)}")
    return methods[kind](plant, weights)
