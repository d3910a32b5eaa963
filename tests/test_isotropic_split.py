"""The half-size problem of an isotropic loop (``ambctl.loop_modes.QuarterTurn``,
``isotropic_eig``) against the full one it replaces.

A real matrix A that commutes with the quarter turn J (J² = -I) leaves the +j eigenspace V
of J invariant; with an orthonormal basis U of V, C = U^H A U holds half of A's spectrum
and conj(C) the other half (complex coordinates x + j y of an isotropic rotor: G. Genta,
*Dynamics of Rotating Systems*, Springer 2005, ch. 4). Both paths are backward stable, so
an eigenvalue λ of either is that of A + E with ‖E‖ ~ N eps ‖A‖ and moves by at most
κ(λ) ‖E‖ (κ = 1/|yᴴx|, unit left and right vectors; Golub & Van Loan, *Matrix
Computations*, 4th ed., §7.2.2): the seeded cases are held to 100 N eps ‖A‖ max κ.

On the shipped rotors: Houlston example 2 (isotropic, gyroscopic) at 8 kHz, the sign-off's
speed range and unbalance response by the split against the full problem
(``quarter_turn`` made to return None: the path before the split); the spindle is planar,
so the split does not apply to it and its sign-off is the full problem, unchanged.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import ambctl.loop_modes as LM
from ambctl.loop_modes import RotorStates, isotropic_eig, quarter_turn

ROOT = Path(__file__).resolve().parents[1]
EPS = float(np.finfo(float).eps)


def _states(nodes: int, planar: bool = False) -> RotorStates:
    axes = ("x", "tx") if planar else ("x", "y", "tx", "ty")
    dofs = tuple(f"n{i}.{a}" for i in range(nodes) for a in axes)
    return RotorStates(dofs=dofs, positions=np.repeat(np.arange(nodes, dtype=float),
                                                      len(axes)),
                       mass=np.eye(len(dofs)))


def _turn(nd: int, nk: int, rng) -> np.ndarray:
    """J on [q; q'] (x -> y, y -> -x per pair) and a similar quarter turn S R S⁻¹ on nk
    extra states, in one (2nd + nk) matrix."""
    J = np.zeros((2 * nd + nk, 2 * nd + nk))
    for a in range(0, 2 * nd, 2):          # n.x, n.y, n.tx, n.ty: pairs (0, 1), (2, 3)
        J[a + 1, a], J[a, a + 1] = 1.0, -1.0
    R = np.kron(np.eye(nk // 2), np.array([[0.0, -1.0], [1.0, 0.0]]))
    S = rng.standard_normal((nk, nk)) + 3 * np.eye(nk)
    J[2 * nd:, 2 * nd:] = S @ R @ np.linalg.inv(S)
    return J


def _isotropic(nd: int, nk: int, seed: int, count: int = 1) -> np.ndarray:
    """A random matrix (count > 1: a stack of them) commuting with one J."""
    rng = np.random.default_rng(seed)
    J = _turn(nd, nk, rng)
    X = rng.standard_normal((count,) + J.shape)
    out = (X - J @ X @ J) / 2               # the part of X that commutes with J
    return out[0] if count == 1 else out


def _kappa(A: np.ndarray) -> float:
    import scipy.linalg as sla

    lam, Y, X = sla.eig(A, left=True, right=True)
    return float(np.max(1.0 / np.abs(np.sum(Y.conj() * X, axis=0))))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_split_spectrum_and_vectors_on_seeded_isotropic_loops(seed):
    nd, nk = 8, 4                            # two nodes, a controller and delay of 4
    A = _isotropic(nd, nk, seed)
    lam, V = isotropic_eig(A, _states(2), offset=0)
    full = np.linalg.eigvals(A)
    N, norm = A.shape[0], np.linalg.norm(A, 2)
    tol = 100 * N * EPS * norm * _kappa(A)
    assert lam.size == N
    # matched as sets (each of ours to the nearest of the full problem, and back)
    assert np.abs(lam[:, None] - full[None, :]).min(axis=1).max() <= tol
    assert np.abs(full[:, None] - lam[None, :]).min(axis=1).max() <= tol
    # the eigenvectors: residual of a backward-stable eigensolver
    res = np.linalg.norm(A @ V - V * lam[None, :], axis=0) / np.linalg.norm(V, axis=0)
    assert res.max() <= 100 * N * EPS * norm


def test_split_with_the_plant_after_the_controller_states():
    """loop.close puts the controller first: the plant from ``offset`` on."""
    nd, nk = 8, 4
    A = _isotropic(nd, nk, 7)
    P = np.r_[2 * nd:2 * nd + nk, 0:2 * nd]  # controller first
    B = A[np.ix_(P, P)]
    lam, _ = isotropic_eig(B, _states(2), offset=nk)
    full = np.linalg.eigvals(B)
    tol = 100 * B.shape[0] * EPS * np.linalg.norm(B, 2) * _kappa(B)
    assert np.abs(lam[:, None] - full[None, :]).min(axis=1).max() <= tol


def test_no_split_when_not_isotropic_or_planar():
    nd, nk = 8, 4
    A = _isotropic(nd, nk, 4)
    B = A.copy()
    B[0, 0] += 1e-6 * np.linalg.norm(A)     # anisotropic: the x axis of node 0 stiffer
    assert isotropic_eig(B, _states(2), offset=0) is None
    assert quarter_turn(B, _states(2).dofs, offset=0) is None
    assert isotropic_eig(A[:-1, :-1], _states(2), offset=0) is None   # odd extra states
    P = _states(2, planar=True)
    assert isotropic_eig(np.eye(2 * P.n_dofs), P, offset=0) is None
    assert isotropic_eig(A, None, offset=0) is None


def _analysis_input(config: str, sets: list[str]):
    from ambctl.config import load
    from ambctl.pipeline import run
    from ambctl.signoff import AnalysisInput

    cfg = load(ROOT / "configs" / config, sets)
    r = run(cfg, until="discretise")
    return AnalysisInput(config=cfg, rotor=r.rotor, plant=r.plant, full_plant=r.full_plant,
                         projection=(r.reduced.projection if r.reduced is not None
                                     else np.eye(r.full_plant.n_states)),
                         designs=r.designs, discrete=r.discrete, sampled=r.sampled)


def _both_paths(inp, monkeypatch):
    """(split, full) results of the speed range and the unbalance response, and how many
    loops the split took."""
    from ambctl.signoff import speed_range as SR
    from ambctl.signoff import unbalance as UB

    taken = []
    real = LM.quarter_turn

    def spy(*args, **kw):
        turn = real(*args, **kw)
        taken.append(turn is not None)
        return turn
    monkeypatch.setattr(LM, "quarter_turn", spy)
    split = (SR.run(inp), UB.run(inp))
    monkeypatch.setattr(LM, "quarter_turn", lambda *a, **k: None)
    full = (SR.run(inp), UB.run(inp))
    return split, full, taken


@pytest.mark.slow
def test_houlston_example2_sampled_signoff_split_equals_full(monkeypatch):
    inp = _analysis_input("houlston_example2.yaml", [
        "analysis={speed_range: {max_rpm: 30000, points: 8}, modes: 8, unbalance: "
        "{unbalances: [{disc: 0, mass_eccentricity: 1.0e-4}, {disc: 1, "
        "mass_eccentricity: 1.0e-4, phase_deg: 90}], max_rpm: 30000, points: 12}}",
        "discretise={rate_hz: 8000}"])
    (sr, ub), (sr0, ub0), taken = _both_paths(inp, monkeypatch)
    assert taken and all(taken)              # every loop was split
    T = 1.0 / 8000
    for kind, a in sr.items():
        b = sr0[kind]
        for p, q in zip(a.points, b.points):
            # the poles z agree to ~1e-14 of max|z| (measured 1e-13 on s); on s = ln z / T
            # the lowest modes (|s| >= 2π 400 rad/s) keep 1e-9 of their frequency and ζ
            f = np.array([m.frequency_hz for m in p.modes])
            f0 = np.array([m.frequency_hz for m in q.modes])
            np.testing.assert_allclose(f, f0, rtol=1e-9)
            z = np.array([m.damping_ratio for m in p.modes])
            z0 = np.array([m.damping_ratio for m in q.modes])
            np.testing.assert_allclose(z, z0, rtol=0, atol=1e-9)
            assert [m.whirl for m in p.modes] == [m.whirl for m in q.modes]
            # margin ln max|z| / T: δ|z| ~ 1e-14 gives 1e-10 [1/s]
            assert abs(p.margin - q.margin) <= 1e-12 / T
            assert p.stable == q.stable
        assert a.least_damping.speed_rpm == b.least_damping.speed_rpm
        assert abs(a.least_damping.pole.damping_ratio
                   - b.least_damping.pole.damping_ratio) <= 1e-9
        assert [c.passed for c in a.checks] == [c.passed for c in b.checks]
        # the tracked modes, matched as a set: a pair degenerate at standstill is
        # numbered in either order (rounding decides on either path)
        assert len(a.modes) == len(b.modes)
        for m in a.modes:
            ok = np.isfinite(m.frequency_hz)
            hits = [n for n in b.modes if np.array_equal(np.isfinite(n.frequency_hz), ok)
                    and np.allclose(n.frequency_hz[ok], m.frequency_hz[ok], rtol=1e-9)
                    and np.allclose(n.damping_ratio[ok], m.damping_ratio[ok], rtol=0,
                                    atol=1e-9)]
            assert hits, f"{kind}: track {m.track} has no counterpart"
    for kind, a in ub.items():
        b = ub0[kind]
        for group in ("sensors", "bearings", "inputs", "bearing_forces"):
            x, y = getattr(a, group).values, getattr(b, group).values
            if y.size:
                # two backward-stable solves of one system: measured 8e-11 of the
                # group's peak (the inputs, 3e-4 N beside 10 m/s in the state)
                assert np.abs(x - y).max() <= 1e-8 * np.abs(y).max(), group
        assert a.unstable_rpm == b.unstable_rpm


def test_spindle_is_planar_so_its_signoff_is_the_full_problem():
    from ambctl.config import load
    from ambctl.model.rotor import rotor_plant
    from ambctl.pipeline import run

    r = run(load(ROOT / "configs" / "sivrioglu_hinf.yaml"), until="model")
    states = LM.rotor_states(rotor_plant(r.rotor, 0.0), r.rotor)
    assert states.planar
    n = 2 * states.n_dofs
    assert isotropic_eig(np.eye(n + 2), states, offset=0) is None


@pytest.mark.parametrize("seed", [5, 6])
def test_half_exponential_equals_scipy_expm(seed):
    """QuarterTurn.expm against scipy's expm of the full matrix: both scaling and
    squaring (Higham 2008, ch. 10), backward errors of a few eps; held to
    ``speed_expm.CHECK`` (1e-12 of max|E|), the interpolation's own acceptance."""
    import scipy.linalg as sla

    from ambctl.signoff.speed_expm import CHECK, expm_along, isotropic_turn

    A, M1 = _isotropic(8, 4, seed, count=2)
    M1 = M1 * 1e-3
    turn = quarter_turn(A, _states(2).dofs, offset=0)
    stack = np.stack([0.5 * A, 2.0 * A])
    E, E0 = turn.expm(stack), sla.expm(stack)
    assert np.abs(E - E0).max() <= CHECK * np.abs(E0).max()
    # along a speed: M0 + Ω M1 with both isotropic, 40 speeds (interpolated)
    W = np.linspace(0.0, 300.0, 40)
    turn = isotropic_turn(0.3 * A, M1, _states(2).dofs, float(W.max()))
    assert turn is not None
    at, at0 = expm_along(0.3 * A, M1, W, turn=turn), expm_along(0.3 * A, M1, W)
    F, F0 = at(np.arange(W.size)), at0(np.arange(W.size))
    assert np.abs(F - F0).max() <= 2 * CHECK * np.abs(F0).max()
    # an anisotropic speed term: no turn
    B = M1.copy()
    B[0, 1] += 1e-3 * np.abs(M1).max()
    assert isotropic_turn(0.3 * A, B, _states(2).dofs, float(W.max())) is None
