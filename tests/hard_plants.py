"""A reproducible family of plants that are hard for the LMI H∞ path (issue 11).

Rotor-like plants in modal form, in physical units and unscaled: coil currents [A] in,
sensor signals of 1 V/m out, so that a stabilising controller's gain K·S is about
1e3-1e4 A/V. Each plant has

- an unstable AMB pole pair per rigid mode, ±a with a² = |k_s|/m (the negative
  stiffness of the bearings against the rotor's mass),
- several elastic modes with ζ between 3e-5 and 1e-3 (log-uniform) and frequencies
  spread over three decades (log-uniform, 20 Hz to 20 kHz),
- random modal participation at the two bearings (collocated sensors).

The 8 mm flexible-shaft rig with three discs is ``tests/data/rig_8mm_3discs.yaml``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ambctl.design.scaling import Scaling
from ambctl.types import Plant

RIG = Path(__file__).with_name("data") / "rig_8mm_3discs.yaml"

#: the bearing's current gain [N/A] and negative stiffness [N/m], the rotor's mass [kg]
K_I, K_S, MASS = 60.0, -1.2e5, 2.9
#: the machine scales: bias current [A] and air gap times sensor gain [V] (1 V/m)
BIAS_CURRENT, GAP, SENSOR_GAIN = 1.0, 0.5e-3, 1.0


def rotor_like_plant(seed: int, *, elastic_modes: int = 3, zeta=(3e-5, 1e-3),
                     band_hz=(20.0, 2.0e4)) -> Plant:
    """A random rotor-like plant (see the module docstring).

    Parameters
    ----------
    seed : int
        Seed of ``numpy.random.default_rng``.
    elastic_modes : int
        Number of elastic modes.
    zeta : (float, float)
        Range of their damping ratios [-].
    band_hz : (float, float)
        Range of their natural frequencies [Hz].

    Returns
    -------
    Plant
        2 inputs ``i_A``, ``i_B`` [A], 2 outputs ``y_A``, ``y_B`` [V]; states
        [q; q'] in modal coordinates (two rigid modes, then the elastic ones).
    """
    rng = np.random.default_rng(seed)
    # rigid modes: translation (both bearings in phase) and tilt (in anti-phase)
    phi = [np.array([1.0, 1.0]) / np.sqrt(MASS), np.array([1.0, -1.0]) / np.sqrt(MASS)]
    tilt = rng.uniform(0.6, 1.5)                       # the tilt mode's |k_s| ratio
    stiff = [2 * K_S / MASS, 2 * K_S * tilt / MASS]    # both bearings act: -a² per mode
    damp = [0.0, 0.0]
    f = np.sort(np.exp(rng.uniform(*np.log(band_hz), size=elastic_modes)))
    z = np.exp(rng.uniform(*np.log(zeta), size=elastic_modes))
    for fk, zk in zip(f, z):
        w = 2 * np.pi * fk
        phi.append(rng.normal(size=2) / np.sqrt(MASS))
        stiff.append(w * w)
        damp.append(2 * zk * w)
    Phi = np.array(phi)                                # modes x bearings
    n = len(stiff)
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.diag(stiff), -np.diag(damp)]])
    B = np.vstack([np.zeros((n, 2)), K_I * Phi])
    Cy = SENSOR_GAIN * np.hstack([Phi.T, np.zeros((2, n))])
    names = tuple(f"q{k + 1}" for k in range(n)) + tuple(f"dq{k + 1}" for k in range(n))
    return Plant(A=A, B=B, states=names, inputs=("i_A", "i_B"), Cy=Cy,
                 outputs=("y_A", "y_B"), input_units=("A", "A"), output_units=("V", "V"))


def machine_scaling(plant: Plant) -> Scaling:
    """The machine scaling of a ``rotor_like_plant``: currents by the bias current,
    signals by the air gap times the sensor gain (as ``scaling: machine``)."""
    return Scaling(mode="machine", inputs=tuple(plant.inputs), outputs=tuple(plant.outputs),
                   input_scales=np.full(2, BIAS_CURRENT),
                   output_scales=np.full(2, GAP * SENSOR_GAIN),
                   input_units=("A", "A"), output_units=("V", "V"),
                   input_sources=("bias",) * 2, output_sources=("gap",) * 2)
