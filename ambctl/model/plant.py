"""Explicit plants: ``plant:`` matrices -> ``Plant`` (state-space form of the machine).

A plant is given either in second-order form, M q'' + C q' + K q = F u, which becomes
x = [q; q'] with

    A = [[0, I], [-M⁻¹K, -M⁻¹C]],   B = [[0], [M⁻¹F]],

or directly as x' = A x + B u.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..types import Plant


def second_order_to_state_space(M, K, F, C=None) -> tuple[np.ndarray, np.ndarray]:
    """First-order form of M q'' + C q' + K q = F u with x = [q; q'].

    Parameters
    ----------
    M : (d, d) array_like
        Mass matrix [kg], symmetric positive definite.
    K : (d, d) array_like
        Stiffness matrix [N/m].
    F : (d, m) array_like
        Force input matrix [N per input unit].
    C : (d, d) array_like, optional
        Damping matrix [N s/m]; zero when omitted.

    Returns
    -------
    tuple of ndarray
        A (2d, 2d) [1/s] and B (2d, m).
    """
    M = np.asarray(M, dtype=float)
    K = np.asarray(K, dtype=float)
    F = np.asarray(F, dtype=float)
    d = M.shape[0]
    C = np.zeros((d, d)) if C is None else np.asarray(C, dtype=float)
    lu = sla.cho_factor(M)
    A = np.block([[np.zeros((d, d)), np.eye(d)],
                  [-sla.cho_solve(lu, K), -sla.cho_solve(lu, C)]])
    B = np.vstack([np.zeros((d, F.shape[1])), sla.cho_solve(lu, F)])
    return A, B


def build_plant(plant) -> Plant:
    """Build the plant described by a validated ``plant:`` config section.

    Parameters
    ----------
    plant : ambctl.config.PlantSection
        Validated section with either ``second_order`` or ``state_space``.

    Returns
    -------
    Plant
        State-space plant with named states and inputs.
    """
    if plant.second_order is not None:
        so = plant.second_order
        M, K, F = (np.array(x, dtype=float) for x in (so.M, so.K, so.F))
        C = None if so.C is None else np.array(so.C, dtype=float)
        A, B = second_order_to_state_space(M, K, F, C)
        d = M.shape[0]
        dofs = tuple(so.dofs) if so.dofs else tuple(f"q{i + 1}" for i in range(d))
        states = dofs + tuple(f"{q}_dot" for q in dofs)
        inputs = _input_names(plant, F.shape[1])
        return Plant(A=A, B=B, states=states, inputs=inputs, M=M,
                     C=np.zeros((d, d)) if C is None else C, K=K, F=F)
    if plant.generalized is not None:
        g = plant.generalized
        A, B = np.array(g.A, dtype=float), np.array(g.B2, dtype=float)
        C2 = np.array(g.C2, dtype=float)
        return Plant(A=A, B=B, states=tuple(f"x{i + 1}" for i in range(A.shape[0])),
                     inputs=_input_names(plant, B.shape[1]), Cy=C2,
                     outputs=tuple(f"y{i + 1}" for i in range(C2.shape[0])))
    ss = plant.state_space
    A, B = np.array(ss.A, dtype=float), np.array(ss.B, dtype=float)
    states = tuple(ss.states) if ss.states else tuple(f"x{i + 1}" for i in range(A.shape[0]))
    return Plant(A=A, B=B, states=states, inputs=_input_names(plant, B.shape[1]))


def _input_names(plant, m: int) -> tuple[str, ...]:
    return tuple(plant.inputs) if plant.inputs else tuple(f"u{i + 1}" for i in range(m))
