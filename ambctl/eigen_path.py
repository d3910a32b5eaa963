"""Eigen-decompositions along a parameter: each matrix of a smooth family (one design's
loop along the speed) from the eigenvectors at the earlier points, by Newton's iteration
for the whole decomposition, with ``numpy.linalg.eig`` wherever that does not converge.

With X the eigenvectors predicted for C (those of the previous point, extrapolated
linearly in the parameter from the two before), T = X⁻¹ C X = D + E, D = diag(T), is
nearly diagonal. One Newton step for the eigen-decomposition (first-order perturbation
theory, e.g. G. W. Stewart, J.-G. Sun, *Matrix Perturbation Theory*, 1990, ch. V) is

    X ← X (I + W),   W_ij = E_ij / (d_j - d_i)  (i ≠ j),  W_ii = 0,

which squares the off-diagonal part's relative size (quadratic convergence while
‖W‖ ≪ 1). T is the exact similarity of C (up to the rounding of one LU solve with X,
computed on a balanced C, where X is well conditioned), so its eigenvalues are C's: the
iteration stops when every |W_ij| <= ``ACCEPT`` (the step is then taken), and the
eigenvalues are d_i + Σ_j E_ij W_ji (second-order perturbation; the error left is
third order in W, below the rounding of ``eig`` itself). A step with some |W_ij| above
``DIVERGE`` (a close or crossing pair whose vectors turn fast between the points; two
columns drawn to one eigenvector make d_i = d_j), a non-finite one, or ``MAX_STEPS``
steps without acceptance give up: ``numpy.linalg.eig`` of C, and the path starts anew
from it. The result is a complete eigen-decomposition of C either way; its eigenvalues
are in the order of the path (the previous point's), not LAPACK's.

On Houlston example 2's sampled loop at 8 kHz (the half problem of 162 states, 50 speeds
0-30 000 rpm): two steps per speed, 7-8 ms against 28 ms for ``eig``; eigenvalues within
2e-14 of ``eig``'s (‖C‖ ≈ 20 balanced), vectors' |cos| within 2e-15 of 1.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

#: a Newton step whose every |W_ij| is at most this is the last one
ACCEPT = 1e-7
#: a step with some |W_ij| above this gives up (``numpy.linalg.eig`` instead)
DIVERGE = 0.1
#: steps tried before giving up
MAX_STEPS = 4


class EigenPath:
    """The eigen-decompositions of one smooth family of square matrices, point by point.

    Not a stage's data: one object follows one design's loop through one computation
    (it keeps the eigenvectors of the last points).

    Attributes
    ----------
    steps : list of int
        Newton steps at each point (0: ``numpy.linalg.eig``).
    """

    def __init__(self):
        self._at: list[float] = []
        self._X: list[np.ndarray] = []
        self._scale: np.ndarray | None = None
        self.steps: list[int] = []

    def eig(self, C: np.ndarray, at: float) -> tuple[np.ndarray, np.ndarray]:
        """The eigenvalues and right eigenvectors of C, the family's matrix at ``at``.

        Parameters
        ----------
        C : (n, n) ndarray
            The matrix (complex or real; the same size at every point).
        at : float
            Its parameter (e.g. the speed [rad/s]); the points in order, each once.

        Returns
        -------
        tuple of (n,) ndarray and (n, n) ndarray
            (λ, V) as ``numpy.linalg.eig`` returns them (complex, unit columns), the
            first point's and every fallback's from ``numpy.linalg.eig``, the others in
            the order of the path.
        """
        C = np.asarray(C)
        out = self._follow(C, float(at)) if self._X and self._X[-1].shape[0] == \
            C.shape[0] else None
        if out is None:
            lam, V = np.linalg.eig(C)
            if self._scale is None or self._scale.size != C.shape[0]:
                _, (d, _) = sla.matrix_balance(C, permute=False, separate=True)
                self._scale = np.asarray(d, float)
            self._at, self._X = [], []
            self.steps.append(0)
            X = V / self._scale[:, None]
            X = X / np.linalg.norm(X, axis=0)
        else:
            lam, X, k = out
            self.steps.append(k)
            V = X * self._scale[:, None]
            V = V / np.linalg.norm(V, axis=0)
        self._at = (self._at + [float(at)])[-2:]
        self._X = (self._X + [X])[-2:]
        return np.asarray(lam, complex), V.astype(complex, copy=False)

    def _predict(self, at: float) -> np.ndarray:
        """The eigenvectors at ``at`` extrapolated linearly from the last two points."""
        X1 = self._X[-1]
        if len(self._X) < 2 or self._at[-1] == self._at[-2]:
            return X1
        t = (at - self._at[-1]) / (self._at[-1] - self._at[-2])
        return X1 + t * (X1 - self._X[-2])

    def _follow(self, C: np.ndarray, at: float):
        """Newton's iteration from the prediction: (λ, X, steps), or None (give up)."""
        s = self._scale
        Cb = C / s[:, None] * s[None, :]        # D⁻¹ C D
        X = self._predict(at)
        n = C.shape[0]
        diag = np.diag_indices(n)
        for k in range(1, MAX_STEPS + 1):
            try:
                T = sla.lu_solve(sla.lu_factor(X, check_finite=False), Cb @ X,
                                 check_finite=False)
            except (ValueError, np.linalg.LinAlgError):
                return None
            d = T[diag].copy()
            T[diag] = 0.0                          # E
            gap = d[None, :] - d[:, None]
            gap[diag] = 1.0
            with np.errstate(divide="ignore", invalid="ignore"):
                W = T / gap
            w = float(np.abs(W).max()) if n > 1 else 0.0
            if not np.isfinite(w) or w > DIVERGE:
                return None
            X = X + X @ W
            X = X / np.linalg.norm(X, axis=0)
            if w <= ACCEPT:
                return d + np.einsum("ij,ji->i", T, W), X, k
        return None
