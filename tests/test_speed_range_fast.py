"""The speed range's eigen-decompositions followed along the speed (``ambctl.eigen_path``)
against ``numpy.linalg.eig`` at every speed (the path before it).

Sources of the tolerances:

- a computed eigenpair (λ, v) of C is exact for C + δC with ‖δC‖ ~ n eps ‖C‖ (the
  backward error of LAPACK's ``geev``: E. Anderson et al., *LAPACK Users' Guide*, 3rd ed.,
  1999, §4.8); both paths' eigenvalues of one matrix then agree to that times the
  eigenvalues' condition (small here: well-separated, balanced);
- on the loops, both paths read the same eigenvalues z of the same matrix: z agrees to
  ~1e-14 of max|z| (measured 2e-14 on Houlston's balanced half problem), which on
  s = ln z / T keeps 1e-9 of the lowest modes' frequencies (|s| >= 2π 400 rad/s) and of
  ζ, the test_isotropic_split tolerances;
- the modes are tracked by shape (MAC) from the same standstill eigen-decomposition
  (``numpy.linalg.eig`` on both paths) and vectors equal to rounding, so the track
  numbers, whirls and branches are the same, exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

import ambctl.eigen_path as EP
from ambctl.eigen_path import EigenPath
from ambctl.signoff.speed_range import LoopSpec, speed_range

from test_speed_range import pd, rigid_rotor

EPS = np.finfo(float).eps


def _match(lam, ref):
    """The index in ``ref`` of each of ``lam`` (nearest), checked to be a permutation."""
    idx = np.array([int(np.argmin(np.abs(ref - z))) for z in lam])
    assert np.array_equal(np.sort(idx), np.arange(ref.size))
    return idx


def _family(n: int, seed: int):
    """C(t) = S(t) diag(λ(t)) S(t)⁻¹, smooth in t, well-separated complex eigenvalues."""
    rng = np.random.default_rng(seed)
    S0 = np.eye(n) + 0.3 * (rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))) \
        / np.sqrt(n)
    S1 = 0.2 * (rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))) / np.sqrt(n)
    lam0 = np.exp(2j * np.pi * np.arange(n) / n) * (0.5 + 0.5 * np.arange(n) / n)
    lam1 = 0.01 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))

    def C(t):
        S = S0 + t * S1
        return (S * (lam0 + t * lam1)) @ np.linalg.inv(S)
    return C


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_path_on_a_seeded_smooth_family_equals_eig(seed):
    n = 40
    C = _family(n, seed)
    path = EigenPath()
    for t in np.linspace(0.0, 1.0, 21):
        A = C(t)
        lam, V = path.eig(A, t)
        ref = np.linalg.eigvals(A)
        norm = np.linalg.norm(A)
        i = _match(lam, ref)
        # both within the backward error n eps ‖C‖ times a modest condition number
        assert np.abs(lam - ref[i]).max() <= 1e3 * n * EPS * norm
        # every pair is an eigenpair to its backward error: ‖C v - λ v‖ <= n eps ‖C‖ ‖v‖
        res = np.linalg.norm(A @ V - V * lam, axis=0) / np.linalg.norm(V, axis=0)
        assert res.max() <= 1e2 * n * EPS * norm
        np.testing.assert_allclose(np.linalg.norm(V, axis=0), 1.0, rtol=1e-12)
    assert path.steps[0] == 0 and all(k > 0 for k in path.steps[1:])   # Newton, not eig


def test_path_gives_up_on_a_fast_veering_pair_and_stays_exact():
    # a pair [[t, δ], [δ, -t]] veers at t = 0 within |t| ~ δ = 1e-4: from t = -0.1 to 0 its
    # eigenvectors turn by 45° (e_1, e_2 to (e_1 ± e_2)/√2), which Newton cannot follow
    n = 12
    base = _family(n - 2, 3)

    def C(t):
        A = np.zeros((n, n), complex)
        A[:n - 2, :n - 2] = base(0.0)
        A[n - 2:, n - 2:] = [[3 + t, 1e-4], [1e-4, 3 - t]]
        return A
    path = EigenPath()
    for t in np.linspace(-0.3, 0.3, 7):
        A = C(t)
        lam, V = path.eig(A, t)
        ref = np.linalg.eigvals(A)
        i = _match(lam, ref)
        assert np.abs(lam - ref[i]).max() <= 1e3 * n * EPS * np.linalg.norm(A)
        res = np.linalg.norm(A @ V - V * lam, axis=0)
        assert res.max() <= 1e2 * n * EPS * np.linalg.norm(A)
    assert path.steps[3] == 0                   # it gave up at the veering
    assert any(k > 0 for k in path.steps)       # and followed elsewhere


class _Eig(EigenPath):
    """The reference: ``numpy.linalg.eig`` at every speed."""

    def eig(self, C, at):
        self.steps.append(0)
        return np.linalg.eig(C)


def _both(monkeypatch, fn):
    """fn() on the followed path (with the paths made) and on eig at every speed."""
    made = []
    real = EP.EigenPath

    class Spy(real):
        def __init__(self):
            super().__init__()
            made.append(self)
    monkeypatch.setattr(EP, "EigenPath", Spy)
    fast = fn()
    monkeypatch.setattr(EP, "EigenPath", _Eig)
    ref = fn()
    return fast, ref, made


def _assert_same(fast: dict, ref: dict, T: float | None):
    for kind, a in fast.items():
        b = ref[kind]
        for p, q in zip(a.points, b.points):
            s = np.array([m.eigenvalue for m in p.modes])
            s0 = np.array([m.eigenvalue for m in q.modes])
            np.testing.assert_allclose(s, s0, rtol=1e-9)       # the same branch too
            if T is not None:                  # the branch k of z = exp(sT), exactly
                k = [round((m.eigenvalue.imag - np.angle(m.z) / T) * T / (2 * np.pi))
                     for m in p.modes]
                k0 = [round((m.eigenvalue.imag - np.angle(m.z) / T) * T / (2 * np.pi))
                      for m in q.modes]
                assert k == k0
            np.testing.assert_allclose([m.damping_ratio for m in p.modes],
                                       [m.damping_ratio for m in q.modes], rtol=0,
                                       atol=1e-9)
            assert [m.whirl for m in p.modes] == [m.whirl for m in q.modes]
            assert np.array_equal(p.tracks, q.tracks)
            assert p.stable == q.stable and p.n_unstable == q.n_unstable
            assert abs(p.margin - q.margin) <= 1e-9 * max(1.0, abs(q.margin))
        assert [m.track for m in a.modes] == [m.track for m in b.modes]
        for m, n in zip(a.modes, b.modes):
            assert m.whirl == n.whirl and m.whirl_per_speed == n.whirl_per_speed
            ok = np.isfinite(n.frequency_hz)
            assert np.array_equal(np.isfinite(m.frequency_hz), ok)
            np.testing.assert_allclose(m.frequency_hz[ok], n.frequency_hz[ok], rtol=1e-9)
            np.testing.assert_allclose(m.damping_ratio[ok], n.damping_ratio[ok], rtol=0,
                                       atol=1e-9)
        assert a.least_damping.speed_rpm == b.least_damping.speed_rpm
        assert a.least_damping.track == b.least_damping.track
        assert abs(a.least_damping.pole.damping_ratio
                   - b.least_damping.pole.damping_ratio) <= 1e-9
        assert [c.passed for c in a.checks] == [c.passed for c in b.checks]


def test_veering_pair_on_the_path_equals_eig(monkeypatch):
    # test_speed_range's veering rigid rotor (the forward conical mode crosses the forward
    # cylindrical pair near 31.7 Hz), continuous loop, on 31 speeds
    a, b = 0.098, 0.102
    model = rigid_rotor(a, b)
    speeds = np.arange(0.0, 1501.0, 50.0)
    fast, ref, made = _both(monkeypatch, lambda: speed_range(
        model, [LoopSpec("pd", pd(model), np.eye(8))], speeds_rpm=speeds, n_modes=4))
    _assert_same(fast, ref, None)
    steps = made[0].steps
    assert len(steps) == speeds.size and steps[0] == 0
    assert sum(k > 0 for k in steps) >= speeds.size // 2       # mostly followed


@pytest.mark.slow
def test_houlston_example2_sampled_speed_range_on_the_path_equals_eig(monkeypatch):
    from test_isotropic_split import _analysis_input
    from ambctl.signoff import speed_range as SR

    inp = _analysis_input("houlston_example2.yaml", [
        "analysis={speed_range: {max_rpm: 30000, points: 20}, modes: 8}",
        "discretise={rate_hz: 8000}"])
    fast, ref, made = _both(monkeypatch, lambda: SR.run(inp))
    _assert_same(fast, ref, 1.0 / 8000)
    for path in made:                           # one per design, followed by Newton
        assert path.steps[0] == 0 and all(k > 0 for k in path.steps[1:])


@pytest.mark.parametrize("name", ["ambctl.eigen_path.EigenPath",
                                  "ambctl.eigen_path.EigenPath.eig"])
def test_numpydoc_of_the_path(name):
    from numpydoc.validate import validate

    errors = [e for e in validate(name)["errors"] if e[0] in {"GL08", "PR01", "PR02", "SS01"}]
    assert not errors, errors
