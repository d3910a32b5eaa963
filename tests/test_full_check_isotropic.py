"""The full-model (spillover) check on isotropic loops: the poles from the half-size
problem (``cost.full_loop_poles``, ``loop_modes.split_eigvals``) against the general path
(``numpy.linalg.eigvals`` on all states), on the Houlston example-2 reconstruction.

Tolerances are backward-error bounds. The loop matrix is badly scaled (‖A‖₂ ≈ 5e13,
states differing in scale by 1e10), so they are stated on its diagonal balancing
B = D⁻¹ A D (``scipy.linalg.matrix_balance``, a similarity, ‖B‖₂ ≈ 3e6): a backward-stable
eigenvalue solver returns exact eigenvalues of B + E with ‖E‖₂ <= p(N) eps ‖B‖₂, p(N) a
modest function of the size N (Golub & Van Loan, *Matrix Computations*, 4th ed., §7.5.6);
we take p(N) = N. Each split pole is checked to be such an eigenvalue (its residual
σ_min(B - λI), estimated by two steps of inverse iteration, an upper bound), and the split
and general poles, matched one to one, to agree within N eps ‖B‖₂ (this loop's poles are
well conditioned after balancing: they agree to about 0.06 of that).
"""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import linear_sum_assignment
from threadpoolctl import threadpool_limits

import ambctl
import ambctl.loop_modes as loop_modes
from ambctl.cost import full_loop_poles, full_model_check
from ambctl.loop import close
from ambctl.pipeline import prepare

ROOT = Path(__file__).resolve().parents[1]
HOULSTON = ROOT / "configs" / "houlston_example2.yaml"
EPS = np.finfo(float).eps


def _design(*overrides):
    cfg = ambctl.load(HOULSTON, ["controller.compare=[]", "output.plots=false",
                                 *overrides])
    with threadpool_limits(limits=1, user_api="blas"):   # small dense problems: no
        prep = prepare(cfg, until="design", stages=("model", "reduce"),  # thread churn
                       figures=False)
        res = ambctl.run(cfg, until="design", prepared=prep)
    f = prep.fields
    return res.main.controller, f["full_plant"], f["projection"], f["rotor"]


@pytest.fixture(scope="module")
def standstill():
    return _design()


@pytest.fixture(scope="module")
def creeping():
    # 1 rpm: a gyroscopic coupling of the planes far below ‖A‖ eps N (A is badly scaled)
    # but not below the rounding of the balanced matrix: still the complex half
    return _design("rotor.speed_rpm=1")


@pytest.fixture(scope="module")
def spinning():
    # 20 000 rpm: gyroscopic coupling of the planes, so the half problem is complex
    return _design("rotor.speed_rpm=20000")


def _general(monkeypatch):
    """Make ``full_loop_poles`` take the general path (as before the split)."""
    monkeypatch.setattr(loop_modes, "quarter_turn", lambda *a, **k: None)


def _matched(a, b):
    d = np.abs(a[:, None] - b[None, :])
    i, j = linear_sum_assignment(d)
    return d[i, j]


@pytest.mark.parametrize("case", ["standstill", "creeping", "spinning"])
def test_split_poles_are_the_full_loops_to_a_backward_error(case, request):
    K, full, P, _ = request.getfixturevalue(case)
    with threadpool_limits(limits=1, user_api="blas"):
        _backward_error_case(K, full, P)


def _backward_error_case(K, full, P):
    A = close(K, full, projection=P).A
    lam, turn = full_loop_poles(A, full, offset=K.order)
    assert turn is not None                      # Houlston's rotor and LQR are isotropic
    general = np.linalg.eigvals(A)
    N = A.shape[0]
    assert lam.shape == (N,)
    B = sla.matrix_balance(A, permute=False)[0]
    nB = float(np.linalg.norm(B, 2))
    tol = N * EPS * nB
    assert _matched(lam, general).max() <= tol
    # each distinct split pole is an eigenvalue of some B + E, ‖E‖₂ <= N eps ‖B‖₂
    rng = np.random.default_rng(12)
    eye = np.eye(N)
    # the poles the check reports on (largest real parts, least damped) and every 6th
    half = lam[: N // 2]
    pick = np.unique(np.r_[np.argsort(-half.real)[:8],
                           np.argsort(-half.real / np.abs(half))[:8], 0:half.size:6])
    for lk in half[pick]:
        lu = sla.lu_factor(B - lk * eye)
        y = sla.lu_solve(lu, rng.standard_normal(N))
        y = sla.lu_solve(lu, y / np.linalg.norm(y))
        x = y / np.linalg.norm(y)
        assert np.linalg.norm(B @ x - lk * x) <= tol
    # the figures the check reports
    assert abs(lam.real.max() - general.real.max()) <= tol
    zeta = lambda p: float(np.min(-p.real / np.abs(p)))     # noqa: E731
    i = int(np.argmin(-general.real / np.abs(general)))
    assert abs(zeta(lam) - zeta(general)) <= 2 * tol / abs(general[i])


def test_standstill_uses_the_real_half_and_spinning_the_complex_one(standstill, creeping,
                                                                    spinning, monkeypatch):
    # at standstill the planes are uncoupled: U^H A U is real to rounding (the real half
    # is solved); at 1 rpm and 20 000 rpm it is not (the complex half)
    seen = []
    eigvals = np.linalg.eigvals
    monkeypatch.setattr(np.linalg, "eigvals",
                        lambda M: seen.append(np.iscomplexobj(M)) or eigvals(M))
    for (K, full, P, _), complex_half in ((standstill, False), (creeping, True),
                                          (spinning, True)):
        A = close(K, full, projection=P).A
        seen.clear()
        full_loop_poles(A, full, offset=K.order)
        assert seen == [complex_half]


@pytest.mark.parametrize("case", ["standstill", "spinning"])
def test_check_reports_what_the_general_path_reports(case, request, monkeypatch):
    K, full, P, rotor = request.getfixturevalue(case)
    split = full_model_check(K, full, P, rotor=rotor)
    _general(monkeypatch)
    general = full_model_check(K, full, P, rotor=rotor)
    assert split.passed and general.passed
    assert split.detail == general.detail        # the margin to 6 digits, ζ to 4


def test_anisotropic_loop_takes_the_general_path(standstill, monkeypatch):
    K, full, P, _ = standstill
    # 1 % more stiffness on one node's x than on its y (an anisotropic support): the
    # plant part no longer commutes with the quarter turn
    nd = full.M.shape[0]
    ix = full.states.index("n10.x")
    A_plant = np.array(full.A)
    A_plant[nd + ix, ix] *= 1.01
    aniso = replace(full, A=A_plant)
    A = close(K, aniso, projection=P).A
    calls = []
    real_split = loop_modes.split_eigvals
    monkeypatch.setattr(loop_modes, "split_eigvals",
                        lambda *a, **k: calls.append(1) or real_split(*a, **k))
    lam, turn = full_loop_poles(A, aniso, offset=K.order)
    assert turn is None and not calls
    np.testing.assert_array_equal(lam, np.linalg.eigvals(A))
    check = full_model_check(K, aniso, P)
    assert not calls and "on the full model (322 states)" in check.detail
    # the isotropic plant does split (the same code path, so the spy sees it)
    full_loop_poles(close(K, full, projection=P).A, full, offset=K.order)
    assert calls == [1]


@pytest.mark.parametrize("change, text", [
    # the state gain reversed and 1e7 times larger: positive feedback that drives the
    # 439 Hz bending mode unstable (ζ ≈ -0.005), the planes alike
    (lambda K: replace(K, B=-1e7 * np.array(K.B)), "Hz planar mode (ζ = -0.00536)"),
    # the force filter's pole at +100 1/s instead of -100 1/s (an unstable controller)
    (lambda K: replace(K, A=-np.array(K.A)), "a real root (Re s = +100 1/s)"),
])
def test_destabilising_gain_fails_with_the_same_message(standstill, monkeypatch, change,
                                                        text):
    K, full, P, rotor = standstill
    K2 = change(K)
    A = close(K2, full, projection=P).A
    assert full_loop_poles(A, full, offset=K2.order)[1] is not None   # still isotropic
    split = full_model_check(K2, full, P, rotor=rotor)
    _general(monkeypatch)
    general = full_model_check(K2, full, P, rotor=rotor)
    assert not split.passed and not general.passed
    assert text in general.detail
    # the controller's two poles at +100 1/s (one per axis) are a repeated real root:
    # rounding splits it into two real roots or a pair 100 ± iε (kept once) depending on
    # the BLAS kernel (seen under OPENBLAS_CORETYPE=Haswell), so the count of further
    # unstable modes is compared only where it is not such a pair
    more = re.compile(r" \(and \d+ more unstable modes?\)")
    if "real root" in text:
        assert more.sub("", split.detail) == more.sub("", general.detail)
    else:
        assert "(and 1 more unstable mode)" in general.detail
        assert split.detail == general.detail
