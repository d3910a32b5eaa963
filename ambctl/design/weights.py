"""Weight matrices from their config forms, and the augmented weight of the rate design."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..types import Plant, Weights


def energy_weight(plant: Plant) -> np.ndarray:
    """Q = blockdiag(K, M): x'Qx is twice the potential plus kinetic energy [J].

    Parameters
    ----------
    plant : Plant
        A plant given in second-order form.

    Returns
    -------
    (2d, 2d) ndarray
        The energy weight on x = [q; q'].
    """
    if plant.M is None:
        raise ValueError("the energy weight needs a second-order plant (M and K)")
    return sla.block_diag(plant.K, plant.M)


def weight_matrix(spec, size: int, energy: np.ndarray | None = None) -> np.ndarray:
    """Expand a weight given as ``energy``, a scalar, a diagonal list or a full matrix.

    Parameters
    ----------
    spec : str, float, sequence of float or sequence of sequences
        The config form of the weight.
    size : int
        Dimension of the square weight.
    energy : ndarray, optional
        The matrix that ``"energy"`` stands for.

    Returns
    -------
    (size, size) ndarray
        The weight; its shape is not checked here (the config loader does that).
    """
    if isinstance(spec, str):
        if spec != "energy" or energy is None:
            raise ValueError(f"weight {spec!r} is not available here")
        return np.array(energy, dtype=float)
    arr = np.array(spec, dtype=float)
    if arr.ndim == 0:
        return float(arr) * np.eye(size)
    if arr.ndim == 1:
        return np.diag(arr)
    return arr


def resolve_weights(spec, plant: Plant) -> Weights:
    """Weights for a plant from a validated ``weights:`` config section.

    Parameters
    ----------
    spec : ambctl.config.WeightsSection
        Q, R and (optionally) S in any of their config forms.
    plant : Plant
        The plant they weight.

    Returns
    -------
    Weights
    """
    energy = energy_weight(plant) if plant.M is not None else None
    Q = weight_matrix(spec.Q, plant.n_states, energy)
    R = weight_matrix(spec.R, plant.n_inputs)
    S = None if spec.S is None else weight_matrix(spec.S, plant.n_inputs)
    return Weights(Q=Q, R=R, S=S)


def augmented_weight(weights: Weights) -> np.ndarray:
    """The augmented state weight of Houlston et al. eq. (8).

    Parameters
    ----------
    weights : Weights
        Q (n, n) and R (m, m).

    Returns
    -------
    (m + n, m + n) ndarray
        Q_a = blockdiag(R, Q), on x_a = [u; x].
    """
    return sla.block_diag(weights.R, weights.Q)
