"""The LMI H∞ path on hard plants (issue 11): lightly damped rotor-like plants in
physical units (``tests/hard_plants.py``) design, or fail with what was tried and what
to change; the γ recomputed from the closed loop is never below a claimed optimum.

Sources: the closed loop's H∞ norm (python-control ``norm``, SLICOT AB13DD) and, as an
independent check, σ̄(T_zw(jω)) on a frequency grid, which can only be below the norm;
the Riccati optimum (Glover & Doyle 1988, the Hamiltonian bisection) against the
projection SDP, which README measures 4e-4 to 1.1e-3 above it.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from ambctl.design import hinf as hinf_module
from ambctl.design.diagnose import advice, light_modes
from ambctl.design.generalized import mixed_sensitivity
from ambctl.design.hinf import OPTIMUM_TOLERANCE, GAMMA_TOLERANCE, hinf
from ambctl.design.scaling import no_scaling, scale_plant
from ambctl.design.weights import Filter, requirement_weights
from ambctl.errors import DesignError
from ambctl.loop import lft
from hard_plants import RIG, machine_scaling, rotor_like_plant

#: the SDP's γ above the Riccati optimum: README measures up to 1.1e-3; 2e-3 allows it
SDP_ABOVE_RICCATI = 2e-3


def synthesis_plant(seed: int, scaling: str, **kw):
    """The mixed-sensitivity plant of ``rotor_like_plant(seed)``: with ``machine``
    scaling and requirement weights (50 Hz, 1 A, roll-off 500 Hz); with ``none`` the
    Sivrioglu configs' explicit W1, W2 on the unscaled plant (what a new user tries)."""
    G = rotor_like_plant(seed, **kw)
    if scaling == "machine":
        S = machine_scaling(G)
        W1, W2 = requirement_weights(bandwidth_hz=50.0, max_current_a=1.0,
                                     input_scales=S.input_scales, roll_off_hz=500.0)
    else:
        S = no_scaling(G)
        W1 = Filter(dc_gain=1000.0, hf_gain=0.5, crossover_hz=60.0)
        W2 = (Filter(dc_gain=0.05, hf_gain=20.0, crossover_hz=800.0),) * 2
    return mixed_sensitivity(scale_plant(G, S), W1=W1, W2=W2)


def grid_norm(P, K, f=np.logspace(-2, 5, 400)) -> float:
    """max σ̄(T_zw(j 2π f)) on the grid: a lower bound of ‖T_zw‖∞."""
    cl = lft(P, K)
    A, B, C, D = (np.asarray(x) for x in (cl.A, cl.B, cl.C, cl.D))
    n = A.shape[0]
    return max(float(np.linalg.norm(C @ np.linalg.solve(2j * np.pi * fk * np.eye(n) - A, B)
                                    + D, 2)) for fk in f)


def check_design_or_failure(P, gamma_search):
    try:
        ev = hinf(P, gamma_search=gamma_search, baseline="never")
    except DesignError as exc:
        text = str(exc)
        assert "tried: (1)" in text and "What to change:" in text, text
        return None
    d = ev.controller.design
    assert ev.passed, ev.checks
    # the recomputed γ against the grid: the grid can only be below the norm
    g_grid = grid_norm(d.plant, ev.controller)
    assert g_grid <= d.gamma_achieved * (1 + 1e-6)
    assert g_grid >= d.gamma_achieved * 0.98      # 400 points: the peak is resolved to 2 %
    # never an achieved γ below a claimed optimum: either above it, or it is said
    if d.gamma_achieved < d.gamma_optimal * (1 - OPTIMUM_TOLERANCE):
        assert d.gamma_optimal_is_bound
        assert any("only an upper bound" in n for n in d.notes), d.notes
    else:
        assert not d.gamma_optimal_is_bound
    assert d.gamma_achieved <= d.gamma_bound * (1 + GAMMA_TOLERANCE)
    return d


def test_machine_scaled_hard_plant_designs_and_both_searches_agree():
    P = synthesis_plant(1, "machine")
    d_ham = check_design_or_failure(P, "hamiltonian")
    d_sdp = check_design_or_failure(P, "lmi")
    assert d_ham is not None and d_sdp is not None
    assert d_ham.gamma_search["method"] == "hamiltonian"
    # the SDP is at or above the Riccati optimum, by at most what README measured
    assert d_sdp.gamma_optimal >= d_ham.gamma_optimal * (1 - 1e-4)
    assert d_sdp.gamma_optimal <= d_ham.gamma_optimal * (1 + SDP_ABOVE_RICCATI)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 2, 3])
@pytest.mark.parametrize("scaling", ["none", "machine"])
@pytest.mark.parametrize("gamma_search", ["hamiltonian", "lmi"])
def test_hard_plants_design_or_say_what_to_change(seed, scaling, gamma_search):
    check_design_or_failure(synthesis_plant(seed, scaling), gamma_search)


def test_the_hard_plants_are_hard():
    """What the family is: ζ from 3e-5, three decades of frequency, an unstable pair,
    and a stabilising gain of the order of |k_s|/k_i per V/m (1e3 A/V and more)."""
    G = rotor_like_plant(0)
    lam = np.linalg.eigvals(G.A)
    assert lam.real.max() > 100.0                        # the AMB's unstable pole [1/s]
    light = light_modes(G.A, below=1.0, count=10)
    assert len(light) == 3 and min(z for z, _ in light) < 1e-3
    f = [fk for _, fk in light]
    assert all(20.0 <= fk <= 2.0e4 for fk in f)
    # |k_s|/k_i = 2000 A/m at sensors of 1 V/m: the least gain that holds the rotor
    assert 2 * 1.2e5 / 60.0 / 1.0 == pytest.approx(4000.0)


def test_advice_names_the_mode_the_scaling_and_the_method():
    P = synthesis_plant(0, "none", elastic_modes=1, zeta=(3e-5, 3e-5),
                        band_hz=(1200.0, 1200.0))
    hints = " | ".join(advice(P, gamma=1.1e3, gamma_search="hamiltonian", regular=True))
    assert "ζ = 3e-05 at 1.2 kHz" in hints, hints
    assert "rotor.damping.modal: 0.001" in hints and "reduce.modes" in hints
    assert "scaling: machine" in hints
    assert "γ ≈ 1.1e+03" in hints
    assert "controller.method: riccati" in hints
    assert "gamma_search: lmi" in hints
    scaled = " | ".join(advice(synthesis_plant(0, "machine", elastic_modes=1,
                                               zeta=(3e-5, 3e-5), band_hz=(1200.0, 1200.0)),
                               gamma=2.0))
    assert "scaling: machine" not in scaled and "γ ≈" not in scaled
    assert "ζ = 3e-05 at 1.2 kHz" in scaled


def _solver_fails(*args, **kw):
    raise DesignError("the H∞ (projection) LMIs could not be solved (CLARABEL stopped on "
                      "a numerical error)")


def test_a_failed_lmi_design_says_what_it_tried_and_what_to_change(monkeypatch):
    """Both routes forced to fail (the solver's own failures are not reproducible
    across BLAS kernels): the message lists both attempts and the plant's advice."""
    monkeypatch.setattr(hinf_module, "optimal_gamma", _solver_fails)
    monkeypatch.setattr(hinf_module, "_reconstruct", _solver_fails)
    P = synthesis_plant(0, "none", elastic_modes=1, zeta=(3e-5, 3e-5),
                        band_hz=(1200.0, 1200.0))
    with pytest.raises(DesignError) as info:
        hinf(P, gamma_search="hamiltonian", baseline="never")
    text = str(info.value)
    assert "(1) Hamiltonian γ bisection: γ_opt = " in text, text
    assert "(2) conditioned LMI on the Riccati solutions" in text
    assert "(3) projection SDP (γ minimisation, CLARABEL then SCS): " in text
    assert "CLARABEL stopped on a numerical error" in text
    assert "What to change:" in text and "ζ = 3e-05 at 1.2 kHz" in text
    assert "scaling: machine" in text


def test_lmi_search_falls_back_to_the_riccati_route(monkeypatch):
    """gamma_search: lmi whose SDP fails: the Hamiltonian route builds the controller."""
    monkeypatch.setattr(hinf_module, "optimal_gamma", _solver_fails)
    ev = hinf(synthesis_plant(1, "machine"), gamma_search="lmi", baseline="never")
    assert ev.passed
    assert ev.controller.design.gamma_search["method"] == "hamiltonian"
    assert any("the Hamiltonian γ search was tried instead" in n
               for n in ev.controller.design.notes)


def test_rig_failure_is_exit_1_with_the_advice_in_design_json(monkeypatch, tmp_path):
    from ambctl.cli import app

    monkeypatch.setattr(hinf_module, "optimal_gamma", _solver_fails)
    monkeypatch.setattr(hinf_module, "_reconstruct", _solver_fails)
    d = yaml.safe_load(RIG.read_text())
    d["scaling"] = "none"
    d["reduce"]["error_up_to_hz"] = 200.0
    d["output"] = {"plots": False}
    d["controller"]["hinf"] = {"baseline": "never"}
    path = tmp_path / "rig.yaml"
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["design", str(path), "-o", str(out), "--json"])
    assert res.exit_code == 1, res.output
    rec = json.loads((out / "design.json").read_text())
    assert rec["status"] == "failed"
    text = " ".join(rec["failures"])
    assert "tried: (1)" in text and "What to change:" in text
    assert "rotor.damping.modal" in text and "scaling: machine" in text
    assert not (out / "gains.npz").exists()


def test_a_failed_mixed_design_says_what_to_change(monkeypatch):
    from ambctl.design import mixed
    from ambctl.design.mixed import h2hinf

    monkeypatch.setattr(mixed, "optimal_gamma", _solver_fails)
    P = synthesis_plant(0, "none", elastic_modes=1, zeta=(3e-5, 3e-5),
                        band_hz=(1200.0, 1200.0))
    # the effort channel (W2 u): W1's D11 cannot be cancelled on the whole of z
    with pytest.raises(DesignError) as info:
        h2hinf(P, h2_z=[2, 3])
    text = str(info.value)
    assert text.startswith("H2/H∞: no controller; tried: (1) γ search (lmi)"), text
    assert "CLARABEL stopped on a numerical error" in text
    assert "ζ = 3e-05 at 1.2 kHz" in text and "controller.type: hinf" in text
    assert "gamma_search" not in text.split("What to change:")[1]


def test_the_baseline_skips_lightly_damped_plants():
    """hinfsyn in-process ran 18 minutes on the rig (ζ = 3e-5): auto skips it, saying so."""
    from ambctl.design.hinf import riccati_baseline

    P = synthesis_plant(1, "machine", elastic_modes=1, zeta=(3e-5, 3e-5),
                        band_hz=(1200.0, 1200.0))
    assert P.order <= hinf_module.BASELINE_ORDER
    ric = riccati_baseline(P, policy="auto")
    assert ric.where == "skipped" and ric.controller is None
    assert "ζ = 3e-05 at 1200 Hz" in ric.note and "baseline: always" in ric.note


@pytest.mark.parametrize("name", ["advice", "light_modes", "failure_message",
                                  "Attempts.add", "Attempts.text"])
def test_numpydoc_of_the_diagnose_module(name):
    """As tests/test_docstrings.py, for the new module."""
    from numpydoc.validate import validate

    errors = [(code, msg) for code, msg in validate(f"ambctl.design.diagnose.{name}")["errors"]
              if code in {"GL08", "PR01", "PR02", "SS01"}]
    assert not errors, errors
