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


def weight_matrix(spec, size: int, energy: np.ndarray | None = None,
                  positions: np.ndarray | None = None) -> np.ndarray:
    """Expand a weight given as ``energy``, a scalar, a diagonal list, a full matrix, or a
    diagonal scaled at rotor positions.

    Parameters
    ----------
    spec : str, float, sequence, or ScaledDiagonal
        The config form of the weight.
    size : int
        Dimension of the square weight.
    energy : ndarray, optional
        The matrix that ``"energy"`` stands for.
    positions : (size,) ndarray, optional
        Node position [m] of each state, for a scaled diagonal.

    Returns
    -------
    (size, size) ndarray
        The weight; its shape is not checked here (the config loader does that).
    """
    if hasattr(spec, "scale_at"):
        if positions is None:
            raise ValueError("scale_at needs a model whose states sit at rotor nodes")
        diag = np.full(size, float(spec.diagonal))
        for at, factor in spec.scale_at:
            hit = np.abs(np.nan_to_num(positions, nan=np.inf) - at) < 1e-6
            if not hit.any():
                raise ValueError(f"scale_at: no state of the model sits at {at:g} m")
            diag[hit] *= factor
        return np.diag(diag)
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
    Q = weight_matrix(spec.Q, plant.n_states, energy, plant.state_positions)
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
