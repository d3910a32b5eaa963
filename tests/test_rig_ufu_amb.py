"""The UFU magnetic-bearing test rig (``configs/ufu_amb_rig.yaml``, issue 11): a third rig,
from published data, not from the two papers.

Sources:

- ROSS (petrobras/ross, ``ross/bearings/magnetic/amb_models.py``, commit 43652feb,
  ``rotor_example_amb_complex_controllers``): the rig's rotor and magnets as modelled
  from the UFU thesis doi:10.14393/ufu.di.2015.186. ``tests/reference/make_ross_ufu_amb.py``
  builds that rotor in ROSS 2.3 and stores its mass and lateral natural frequencies
  (free-free, and on two 1e6 N/m springs at the bearing nodes) in
  ``tests/reference/ross_ufu_amb.json``.
- ROSS's ``MagneticBearingElement`` (``ross/bearing_seal_element.py``), after Schweitzer &
  Maslen, *Magnetic Bearings*, p. 343: k_s = -mu0 N^2 A i0^2 cos(alpha) / g0^3 and
  k_i = mu0 N^2 A i0 cos(alpha) / g0^2.

Tolerances. ROSS and ambctl use the same element theory here (Timoshenko with Cowper's
shear coefficient, consistent mass, rotary inertia; the discs as rigid annuli with
Ip = m(D^2 + d^2)/8, Id = Ip/2 + m t^2/12) on the same nodes, so the two models are the
same matrices up to rounding, and the frequencies differ by the eigen-solve's rounding
only: a symmetric-definite solve perturbs an eigenvalue lambda_i by about eps *
lambda_max, i.e. relative eps * lambda_max / lambda_i, which for the lowest mode kept here
(104 Hz against a highest mode of about 2e5 Hz) is 4e-10 of the frequency. The test allows
1e-8: well above that bound on any BLAS kernel, and far below any modelling difference (a
node moved by 0.1 mm, the rounding ROSS applies, moves the first bending mode by 1e-4).
The mass is a sum of element masses: 1e-12. The magnets' coefficients are one formula
evaluated two ways: 1e-12.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from typer.testing import CliRunner

from ambctl.cli import app
from ambctl.config import load
from ambctl.model.rotor import build_rotor
from ambctl.pipeline import run

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "ufu_amb_rig.yaml"
ROSS = json.loads((ROOT / "tests" / "reference" / "ross_ufu_amb.json").read_text())

#: same FE theory on the same mesh: the eigen-solve's rounding only (module docstring)
FREQUENCY_REL = 1e-8


@pytest.fixture(scope="module")
def model():
    return build_rotor(load(CONFIG).rotor)


def _one_plane_hz(K: np.ndarray, M: np.ndarray, skip: int, n: int) -> np.ndarray:
    w2 = sla.eigh(K, M, eigvals_only=True)
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * math.pi)
    return f[skip:][::2][:n]                     # x and y planes are equal at standstill


def test_config_validates():
    res = CliRunner().invoke(app, ["validate", str(CONFIG)])
    assert res.exit_code == 0, res.output
    assert "ok (hinf, pid)" in res.output


def test_mesh_nodes_and_mass_are_rosss(model):
    nodes = np.array(ROSS["data"]["nodes"])
    assert model.nodes.shape == nodes.shape
    assert np.max(np.abs(model.nodes - nodes)) <= 1e-9       # the config's lengths sum up
    x = np.array([d.endswith(".x") for d in model.dofs], dtype=float)
    mass = x @ model.M.toarray() @ x            # a rigid translation's kinetic energy x 2
    assert mass == pytest.approx(ROSS["mass_kg"], rel=1e-12)
    assert mass == pytest.approx(5.9356, abs=1e-4)


def test_free_free_frequencies_match_ross(model):
    ref = np.array(ROSS["free_free_hz"])
    K = (model.K - model.K_bearings).toarray()  # the structure without the magnets
    f = _one_plane_hz(K, model.M.toarray(), skip=4, n=len(ref))   # 4 rigid-body modes
    assert np.max(np.abs(f / ref - 1)) <= FREQUENCY_REL, (f, ref)
    assert f[0] == pytest.approx(104.19, abs=0.01)   # the first bending mode [Hz]


def test_frequencies_on_springs_at_the_bearings_match_ross(model):
    """The bearings' positions: the rotor on 1e6 N/m springs at the two bearing nodes."""
    ref = np.array(ROSS["on_springs_hz"])
    K = (model.K - model.K_bearings).toarray()
    k = ROSS["data"]["support_k"]
    for node in ROSS["data"]["bearing_nodes"]:
        for d in ("x", "y"):
            i = model.dofs.index(f"n{node}.{d}")
            K[i, i] += k
    f = _one_plane_hz(K, model.M.toarray(), skip=0, n=len(ref))
    assert np.max(np.abs(f / ref - 1)) <= FREQUENCY_REL, (f, ref)


def test_bearing_coefficients_are_rosss_formula(model):
    mu0, N, A, i0, g0, alpha = 4e-7 * math.pi, 138, 470.3e-6, 1.0, 0.432e-3, 0.392
    k_s = -mu0 * N ** 2 * A * i0 ** 2 * math.cos(alpha) / g0 ** 3
    k_i = mu0 * N ** 2 * A * i0 * math.cos(alpha) / g0 ** 2
    for name in ("left", "right"):
        got_ki, got_ks = model.bearing_coefficients[name]
        assert got_ki == pytest.approx(k_i, rel=1e-12)
        assert got_ks == pytest.approx(k_s, rel=1e-12)
    assert k_i == pytest.approx(55.73, abs=0.01) and k_s == pytest.approx(-1.290e5, rel=1e-3)
    assert model.inputs == ("i_left_u", "i_left_v", "i_right_u", "i_right_v")


@pytest.mark.slow
def test_design_passes_its_checks_sampled_on_the_full_model(tmp_path):
    """``ambctl design``: exit 0, every gate passed, the 10 kHz loop with one sample of
    delay stable on the full model for the H-infinity design and the PID, at every
    analysis speed."""
    res = CliRunner().invoke(app, ["design", str(CONFIG), "--out", str(tmp_path / "o"),
                                   "--set", "output.plots=false", "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["status"] == "ok", summary
    design = json.loads((tmp_path / "o" / "design.json").read_text())
    loop = design["discrete"]["sampled_loop"]
    assert loop["on"].startswith("full") and loop["stable"], loop
    assert loop["max_modulus"] < 1.0
    assert design["compare"]["pid"]["discrete"]["sampled_loop"]["stable"]
    gates = {g["name"]: g for g in design["gates"]}
    evaluated = [g for g in gates.values() if g["evaluated"]]
    assert {"sampled_stable", "speed_range_stable", "iso_zone",
            "min_damping_ratio"} <= {g["name"] for g in evaluated}
    assert all(g["passed"] for g in evaluated), evaluated
