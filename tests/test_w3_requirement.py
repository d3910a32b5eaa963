"""W3 stated as a requirement: ``weights.model_error`` (issue 11).

Source: S. Skogestad and I. Postlethwaite, Multivariable Feedback Control, 1996 (1st ed.),
eq. 7.28, the multiplicative uncertainty weight w_I(s) = (τ s + r0)/((τ/r∞) s + 1), and
eq. 7.33, robust stability |T| < 1/|w_I|. The weight here has τ = r0/(2π from_hz).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import ambctl
from ambctl.cli import app
from ambctl.config import load
from ambctl.design.generalized import weight_tf
from ambctl.design.weights import model_error_weight
from ambctl.errors import ConfigError

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

#: the weight is a rational function evaluated in floating point: a few ulps
EVAL_REL = 1e-12


def sp_weight(omega, r0, f0, rinf):
    """S&P eq. 7.28 with τ = r0/(2π f0), evaluated directly."""
    tau = r0 / (2 * np.pi * f0)
    s = 1j * np.asarray(omega)
    return (tau * s + r0) / (tau / rinf * s + 1)


@pytest.mark.parametrize("r0, f0, rinf", [(0.1, 100.0, 2.0), (0.3, 25.0, 5.0),
                                          (1e-2, 1.0e3, 2.0)])
def test_w3_formula_at_given_frequencies(r0, f0, rinf):
    tf = weight_tf(model_error_weight(relative=r0, from_hz=f0, high_frequency=rinf))
    omega = 2 * np.pi * np.array([0.0, 0.1 * f0, f0, f0 / r0, 10 * f0 / r0, 1e9])
    got = np.array([complex(np.squeeze(tf(1j * w))) for w in omega])
    want = sp_weight(omega, r0, f0, rinf)
    np.testing.assert_allclose(got, want, rtol=EVAL_REL)
    # the corners S&P names: r0 at dc, r∞ at high frequency, |w| = 1 at
    # ω = (1/τ) √((1 - r0²)/(1 - 1/r∞²)) (set |τjω + r0|² = |τjω/r∞ + 1|²)
    assert abs(got[0]) == pytest.approx(r0, rel=EVAL_REL)
    assert abs(got[-1]) == pytest.approx(rinf, rel=1e-6)       # 1e9 rad/s: not yet ∞
    tau = r0 / (2 * np.pi * f0)
    w1 = np.sqrt((1 - r0 ** 2) / (1 - 1 / rinf ** 2)) / tau
    assert abs(complex(np.squeeze(tf(1j * w1)))) == pytest.approx(1.0, rel=EVAL_REL)
    # the zero at 2π f0, the pole at 2π f0 r∞/r0
    np.testing.assert_allclose(np.roots(np.ravel(tf.num[0][0])), [-2 * np.pi * f0],
                               rtol=EVAL_REL)
    np.testing.assert_allclose(np.roots(np.ravel(tf.den[0][0])),
                               [-2 * np.pi * f0 * rinf / r0], rtol=EVAL_REL)


def test_w3_needs_relative_below_high_frequency():
    with pytest.raises(ValueError, match="below high_frequency"):
        model_error_weight(relative=2.0, from_hz=10.0)


def spindle(weights: dict) -> dict:
    """configs/sivrioglu_hinf.yaml, design only, Riccati (fast), with ``weights``."""
    d = yaml.safe_load((CONFIGS / "sivrioglu_hinf.yaml").read_text())
    for key in ("discretise", "simulate"):
        d.pop(key)
    d["analysis"].pop("unbalance")
    d["analysis"]["speeds_rpm"] = [0]
    d["weights"] = weights
    d["controller"] = {"type": "hinf", "method": "riccati"}
    return d


REQ = {"bandwidth_hz": 50.0, "max_current_a": 1.0, "roll_off_hz": 500.0,
       "model_error": {"relative": 0.1, "from_hz": 300.0}}


@pytest.fixture(scope="module")
def w3_design(tmp_path_factory):
    from ambctl.report import design_summary

    tmp = tmp_path_factory.mktemp("w3")
    path = tmp / "w3.yaml"
    path.write_text(yaml.safe_dump(spindle(REQ), sort_keys=False))
    r = ambctl.run(load(path), until="design")
    return r, json.loads(json.dumps(design_summary(r)))


def test_design_json_records_w3_from_the_model_error(w3_design):
    r, summary = w3_design
    assert r.passed, r.main.checks
    rec = summary["weights"] if "weights" in summary else \
        next(v for v in summary.values() if isinstance(v, dict) and "weights" in v)["weights"]
    me = rec["requirements"]["model_error"]
    assert (me["relative"], me["from_hz"], me["high_frequency"]) == (0.1, 300.0, 2.0)
    # W3 = (τ s + r0)/((τ/r∞) s + 1) = (r∞ s + 2π r∞ f0)/(s + 2π r∞ f0/r0), monic den
    wz = 2 * np.pi * 300.0
    np.testing.assert_allclose(rec["W3"]["num"], [2.0, 2.0 * wz], rtol=EVAL_REL)
    np.testing.assert_allclose(rec["W3"]["den"], [1.0, 2.0 * wz / 0.1], rtol=EVAL_REL)
    assert rec["W3"]["on"] == "T"
    # the synthesis plant has the W3 channels (z = W1 e, W2 u, W3 y)
    assert any(z.startswith("W3*") for z in r.main.design.plant.z)


def test_the_design_bounds_w3_t(w3_design):
    """‖[W1 S; W2 KS; W3 T]‖∞ = γ implies |W3 T| ≤ γ at every frequency (on the scaled
    loop; T is a ratio of sensor signals, so scaling does not change it channel-wise
    for equal scales): checked on a grid, from the controller and plant alone."""
    r, _ = w3_design
    d = r.main.design
    K, G = r.main.controller, r.plant
    w3 = weight_tf(model_error_weight(relative=0.1, from_hz=300.0))
    n, nk = G.n_states, K.order
    worst = 0.0
    for f in np.logspace(0, 4, 300):
        s = 2j * np.pi * f
        Gj = G.Cy @ np.linalg.solve(s * np.eye(n) - G.A, G.B)
        Kj = K.C @ np.linalg.solve(s * np.eye(nk) - K.A, K.B) + K.D
        L = Gj @ Kj
        T = L @ np.linalg.inv(np.eye(L.shape[0]) + L)
        # T is Do⁻¹ T Do on the scaled plant; σ̄ of the diagonally scaled T is bounded
        # per element, so compare the element-wise largest with γ times the diagonal
        # scales' ratio (equal sensors here: ratio 1)
        worst = max(worst, abs(complex(np.squeeze(w3(s)))) * float(np.linalg.norm(T, 2)))
    scales = d.scaling.output_scales
    assert np.allclose(scales, scales[0], rtol=1e-12)       # equal: σ̄(T) is unscaled
    # AB13DD's norm is accurate to its tolerance; the grid only samples it
    assert worst <= d.gamma_achieved * (1 + 1e-6)
    assert worst >= 0.05 * d.gamma_achieved                 # W3 T is a real part of it


def _problems(weights, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(spindle(weights), sort_keys=False))
    with pytest.raises(ConfigError) as info:
        load(path)
    return str(info.value)


BASE = {"bandwidth_hz": 50.0, "max_current_a": 1.0}


@pytest.mark.parametrize("model_error, extra, path, message", [
    ({"relative": 0.1, "from_hz": -3.0}, {}, r"weights\.model_error\.from_hz", r"\[Hz\]"),
    ({"relative": -0.1, "from_hz": 300.0}, {}, r"weights\.model_error\.relative",
     r"\[-\]"),
    ({"relative": 3.0, "from_hz": 300.0}, {}, r"weights\.model_error\.relative",
     r"below high_frequency = 2"),
    ({"relative": 0.1}, {}, r"weights\.model_error\.from_hz", r"([Mm]issing|[Rr]equired)"),
    ({"relative": 0.1, "from_hz": 300.0, "form_hz": 2.0}, {},
     r"weights\.model_error\.form_hz", r"unknown key"),
    ({"relative": 0.1, "from_hz": 300.0},
     {"W3": {"dc_gain": 0.1, "hf_gain": 2.0, "crossover_hz": 600.0}},
     r"weights\.model_error", r"W3 and model_error both state the weight on T"),
])
def test_bad_model_error(model_error, extra, path, message, tmp_path):
    text = _problems({**BASE, "model_error": model_error, **extra}, tmp_path)
    assert __import__("re").search(path + r"[:\s].*" + message, text), text


def test_bad_model_error_is_exit_2_without_traceback(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(spindle({**BASE, "model_error": {
        "relative": 0.1, "from_hz": "fast"}}), sort_keys=False))
    res = CliRunner().invoke(app, ["validate", str(path)])
    assert res.exit_code == 2, res.output
    assert "weights.model_error.from_hz" in res.output
    assert "Traceback" not in res.output


def test_model_error_with_explicit_filters_keeps_scaling_none(tmp_path):
    from ambctl.design.scaling import scaling_mode

    d = spindle({"W1": {"dc_gain": 1000.0, "hf_gain": 0.5, "crossover_hz": 60.0},
                 "W2": {"dc_gain": 0.05, "hf_gain": 20.0, "crossover_hz": 800.0},
                 "model_error": {"relative": 0.1, "from_hz": 300.0}})
    path = tmp_path / "filters.yaml"
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    assert scaling_mode(load(path)) == "none"
