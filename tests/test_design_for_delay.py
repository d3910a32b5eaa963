"""discretise.design_for_delay: the DSP's delay as a Padé approximation in the design
plant, its policy, and the advice a failed check gives (ambctl.design.delay,
ambctl.advice).

Sources:
- the first-order Padé approximation of e^{-sτ}, (1 - sτ/2)/(1 + sτ/2), whose phase is
  exactly -2 atan(ωτ/2) (Franklin, Powell & Workman, Digital Control of Dynamic Systems,
  3rd ed., §5.3); a Padé approximant of e^{-sτ} is all-pass, |P(jω)| = 1;
- the series connection G(s) P(s) (the augmented plant's response must equal the
  product of the two responses: a rounding-level identity);
- the unstable root of a mass on a negative stiffness, M q'' = -k_s q: p = sqrt(-k_s/M);
- Skogestad & Postlethwaite §5.9 (crossover above about 2p): the warning's threshold.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from ambctl.config import load
from ambctl.errors import ConfigError
from ambctl.types import Plant

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
EPS = float(np.finfo(float).eps)


def test_first_order_pade_phase_is_the_closed_form():
    """Order 1: the phase is -2 atan(ωτ/2) and |P| = 1, to rounding."""
    from ambctl.design.delay import pade_ss

    tau = 150e-6
    A, B, C, D = pade_ss(tau, 1)
    w = 2 * np.pi * np.array([10.0, 775.0, 3000.0, 20000.0])
    P = np.array([(C @ np.linalg.solve(1j * x * np.eye(1) - A, B) + D)[0, 0] for x in w])
    # the 1x1 solve is exact to a few eps of |P| = 1
    assert np.max(np.abs(np.abs(P) - 1.0)) < 1e3 * EPS
    assert np.max(np.abs(np.angle(P) + 2 * np.arctan(w * tau / 2))) < 1e3 * EPS


def test_second_order_pade_phase_is_the_closed_form():
    """Order 2, (12 - 6x + x²)/(12 + 6x + x²) with x = sτ (python-control's ``pade``):
    the phase is -2 atan2(6ωτ, 12 - (ωτ)²), to rounding."""
    from ambctl.design.delay import pade_ss

    tau = 150e-6
    A, B, C, D = pade_ss(tau, 2)
    wt = np.linspace(0.01, 3.0, 50)
    P = np.array([(C @ np.linalg.solve(1j * x / tau * np.eye(2) - A, B) + D)[0, 0]
                  for x in wt])
    exact = -2 * np.arctan2(6 * wt, 12 - wt ** 2)
    # a 2x2 solve of a companion matrix scaled by 1/τ: 1e-9 on an angle of order 1
    assert np.max(np.abs(np.unwrap(np.angle(P)) - exact)) < 1e-9
    assert np.max(np.abs(np.abs(P) - 1.0)) < 1e-9


@pytest.mark.parametrize("order, wtau_max", [(1, 0.6), (2, 1.7), (3, 3.0), (4, 4.5)])
def test_pade_phase_within_one_degree_as_documented(order, wtau_max):
    """The ranges in ambctl.design.delay's docstring: within 1° of -ωτ up to them."""
    from ambctl.design.delay import pade_ss

    tau = 150e-6
    A, B, C, D = pade_ss(tau, order)
    n = A.shape[0]
    assert n == order
    wt = np.linspace(0.01, wtau_max, 200)
    P = np.array([(C @ np.linalg.solve(1j * x / tau * np.eye(n) - A, B) + D)[0, 0]
                  for x in wt])
    err = np.degrees(np.abs(np.unwrap(np.angle(P)) + wt))
    assert np.all(err < 1.0)
    assert err[-1] > 0.5              # and the range is not far too short


def _plant():
    rng = np.random.default_rng(3)
    n, m, p = 6, 2, 2
    A = rng.normal(size=(n, n)) - 3 * np.eye(n)
    return Plant(A=A, B=rng.normal(size=(n, m)), states=tuple(f"x{i}" for i in range(n)),
                 inputs=("i_A_x", "i_A_y"), Cy=rng.normal(size=(p, n)),
                 outputs=("y_A_x", "y_A_y"))


def test_input_delay_is_the_series_connection():
    """The augmented plant's response is G(jω) P(jω) I at each frequency (to rounding,
    on the scale of the response)."""
    from ambctl.design.delay import pade_ss, with_input_delay

    G = _plant()
    tau, order = 1.5e-4, 2
    Gd = with_input_delay(G, tau, order)
    assert Gd.n_states == G.n_states + order * G.n_inputs
    assert Gd.inputs == G.inputs and Gd.outputs == G.outputs
    Ad, Bd, Cd, Dd = pade_ss(tau, order)
    for f in (1.0, 100.0, 775.0, 4000.0):
        s = 2j * np.pi * f
        g = G.Cy @ np.linalg.solve(s * np.eye(G.n_states) - G.A, G.B)
        pd = (Cd @ np.linalg.solve(s * np.eye(order) - Ad, Bd) + Dd)[0, 0]
        gd = Gd.Cy @ np.linalg.solve(s * np.eye(Gd.n_states) - Gd.A, Gd.B)
        # a solve of a matrix of condition < 1e4 here: 1e4 · 1e3 eps on |G|
        assert np.max(np.abs(gd - g * pd)) <= 1e-9 * np.max(np.abs(g))


def test_unstable_pole_of_a_negative_stiffness():
    """M q'' = -k_s q, k_s < 0: the root sqrt(-k_s/M) [1/s]."""
    from ambctl.advice import unstable_pole_hz

    m, ks = 2.0, -4.0e5
    A = np.array([[0.0, 1.0], [-ks / m, 0.0]])
    assert unstable_pole_hz(A) == pytest.approx(math.sqrt(-ks / m) / (2 * math.pi),
                                                rel=1e-12)
    assert unstable_pole_hz(np.array([[-1.0, 0.0], [0.0, -2.0]])) is None


def test_culprit_is_the_mode_the_pole_is_made_of():
    """A shape equal to the third undamped mode of (M, K) names it (index 3); with
    three modes retained it is not named; the twin of a repeated mode is retained with
    it (modes_to_retain counts it)."""
    from ambctl.advice import culprit_mode
    import scipy.linalg as sla

    M = np.diag([1.0, 1.0, 2.0, 2.0])
    K = np.diag([-100.0, 400.0, 1800.0, 1800.0])       # w² = -100, 400, 900, 900
    w2, Psi = sla.eigh(K, M)
    c = culprit_mode(Psi[:, 2] + 0.01 * Psi[:, 0], M, K, skip=1)
    assert c is not None and c.index == 3 and c.modes_to_retain == 4
    assert c.frequency_hz == pytest.approx(30.0 / (2 * math.pi), rel=1e-12)
    assert culprit_mode(Psi[:, 2], M, K, skip=4) is None
    # a pole made of a retained mode: nothing to name
    assert culprit_mode(Psi[:, 0] + 0.01 * Psi[:, 2], M, K, skip=1) is None


# ------------------------------------------------------------------------------ policy

def _spindle(**discretise):
    d = yaml.safe_load((CONFIGS / "sivrioglu_hinf.yaml").read_text())
    d["discretise"].update(discretise)
    return d


def _load(d, tmp_path, name="case.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return load(path)


def test_auto_is_off_for_the_papers_filters(tmp_path):
    """The shipped H∞ and H2/H∞ configs (explicit W1, W2): auto leaves the design plant
    without the delay, so their golden designs do not move."""
    from ambctl.design.delay import delay_model

    for name in ("sivrioglu_hinf.yaml", "sivrioglu_h2hinf.yaml"):
        cfg = load(CONFIGS / name)
        if cfg.discretise is None:
            cfg = load(CONFIGS / name, ["discretise={rate_hz: 8000}"])
        assert cfg.discretise.design_for_delay == "auto"
        for kind in cfg.kinds:
            assert not delay_model(cfg, kind).applied, (name, kind)


def test_auto_is_on_for_requirements_and_true_forces_it(tmp_path):
    from ambctl.design.delay import delay_model

    d = _spindle()
    d["weights"] = {"bandwidth_hz": 300.0, "max_current_a": 1.0}
    cfg = _load(d, tmp_path)
    dm = delay_model(cfg, "hinf")
    rate, samples = cfg.discretise.rate_hz, cfg.discretise.delay_samples
    assert dm.applied and dm.pade_order == 1
    assert dm.delay_s == pytest.approx((samples + 0.5) / rate, rel=1e-15)
    assert not delay_model(cfg, "lqr").applied         # state feedback: not designed so
    cfg = _load(_spindle(design_for_delay=True, delay_pade_order=2), tmp_path, "t.yaml")
    assert delay_model(cfg, "hinf").applied and delay_model(cfg, "hinf").pade_order == 2
    cfg = _load(_spindle(design_for_delay=False), tmp_path, "f.yaml")
    assert not delay_model(cfg, "hinf").applied


@pytest.mark.parametrize("value, message", [
    ("yes", "expected true, false or auto"),
    (2, "expected true, false or auto"),
])
def test_bad_design_for_delay_names_the_field(value, message, tmp_path):
    with pytest.raises(ConfigError, match=r"discretise\.design_for_delay") as exc:
        _load(_spindle(design_for_delay=value), tmp_path)
    assert message in str(exc.value)


@pytest.mark.parametrize("value", [0, 5, 1.5])
def test_bad_pade_order_names_the_field(value, tmp_path):
    with pytest.raises(ConfigError, match=r"discretise\.delay_pade_order") as exc:
        _load(_spindle(delay_pade_order=value), tmp_path)
    assert "from 1 to 4" in str(exc.value)


def test_true_without_a_mixed_sensitivity_design_is_an_error(tmp_path):
    d = yaml.safe_load((CONFIGS / "houlston_example2.yaml").read_text())
    d["discretise"] = {"rate_hz": 8000, "design_for_delay": True}
    with pytest.raises(ConfigError, match=r"discretise\.design_for_delay") as exc:
        _load(d, tmp_path)
    assert "mixed-sensitivity" in str(exc.value)


def _public(module):
    import importlib
    import inspect

    mod = importlib.import_module(module)
    return [f"{module}.{a}" for a, o in vars(mod).items()
            if not a.startswith("_") and inspect.isfunction(o) and o.__module__ == module]


@pytest.mark.parametrize("qualname", _public("ambctl.advice") + _public("ambctl.design.delay"))
def test_numpydoc(qualname):
    """The new modules' public functions document every parameter (as
    tests/test_docstrings.py does for the others)."""
    from numpydoc.validate import validate

    errors = [(c, m) for c, m in validate(qualname)["errors"]
              if c in {"GL08", "PR01", "PR02", "SS01"}]
    assert not errors, errors


def test_help_imports_no_control():
    """ambctl --help stays free of python-control, cvxpy and matplotlib."""
    import subprocess
    import sys

    code = ("import sys; from typer.testing import CliRunner; from ambctl.cli import app; "
            "CliRunner().invoke(app, ['--help']); "
            "print([m for m in ('control', 'cvxpy', 'matplotlib') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.slow
def test_h2hinf_designed_for_the_delay_keeps_the_real_plants_channels():
    """design_for_delay: true on the spindle's H2/H∞ design (planar: 2 coil inputs): the
    synthesis plant has 2·N more states (N = 1, the Padé order), the controller the same
    inputs and outputs as without it, its loop on the synthesis plant is the evaluation's
    loop, and it is checked on the real plant: full model and the sampled loop at 8 kHz
    with one sample of delay, both stable."""
    from ambctl import run
    from ambctl.loop import close_generalized

    sets = ["discretise={rate_hz: 8000, design_for_delay: true}", "output.plots=false"]
    with_delay = run(load(CONFIGS / "sivrioglu_h2hinf.yaml", sets), until="discretise")
    ev = with_delay.main
    d = ev.design
    assert d.delay.applied and d.delay.states == 2 and d.delay.pade_order == 1
    assert ev.passed, [c.detail for c in ev.checks if not c.passed]
    base = run(load(CONFIGS / "sivrioglu_h2hinf.yaml",
                    ["discretise={rate_hz: 8000, design_for_delay: false}",
                     "output.plots=false"]), until="design").main
    assert d.synthesis_plant.order == base.design.synthesis_plant.order + 2
    assert ev.controller.inputs == base.controller.inputs
    assert ev.controller.outputs == base.controller.outputs
    poles = np.sort_complex(close_generalized(d.plant, ev.controller).poles)
    ref = np.sort_complex(ev.loop.poles)
    # the same loop matrix: the poles agree to rounding on the scale of the largest
    assert np.max(np.abs(poles - ref)) <= 1e-8 * np.max(np.abs(ref))
