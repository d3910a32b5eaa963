"""Model stage: config -> the machine's linear model.

- ``plant.py``: explicit matrices (``plant:`` in the config) -> ``Plant``.
- ``elements.py``: shaft-element and disc matrices (Timoshenko, Rayleigh, Euler-Bernoulli).
- ``magnets.py``: linearised magnetic-bearing coefficients from bias data.
- ``rotor.py``: ``rotor:`` geometry -> ``RotorModel`` (sparse FE assembly, supports,
  bearings, sensors, damping) and its state space at a speed.
- ``modes.py``: natural frequencies, damping and whirl at speeds (Campbell data).
"""

from .plant import build_plant, second_order_to_state_space

__all__ = ["build_plant", "second_order_to_state_space"]
