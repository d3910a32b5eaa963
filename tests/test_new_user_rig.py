"""The synthetic new-user rig (tests/data/new_user_rig.yaml, issue 11): the README's
recipe gives a stable sampled-data design on the full model at the DSP's rate with its
delay; without the delay in the design the sampled check fails and says which mode, the
delay's phase lag there and what to change; the user's first settings are warned about.

Sources:
- the delay's phase lag 360 f τ, τ = (delay_samples + 1/2)/rate_hz (the ZOH's T/2 and
  the computation delay: Franklin, Powell & Workman, Digital Control of Dynamic Systems,
  3rd ed., §6.3.1);
- a rigid rotor's conical (tilting) root on two bearings of negative stiffness k_s at ±a
  from the centre: p = sqrt(2 |k_s| a² / J), J the transverse inertia about the centre
  (shaft m L²/12, disc m (3 r² + t²)/12); k_s = -4 p0/h0 (ambctl.model.magnets);
- the current per air gap that cancels k_s, |k_s| h0 / k_i = i0 for k_i = 4 p0/i0.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ambctl.cli import app
from ambctl.config import load

RIG = Path(__file__).resolve().parent / "data" / "new_user_rig.yaml"
#: the user's first settings (/tmp trial, issue 11): bandwidth 50 Hz, 1 A per air gap
FIRST_TRY = ["weights.bandwidth_hz=50", "weights.max_current_a=1.0"]
TAU = 1.5 / 10000.0                     # (1 + 1/2) samples at 10 kHz [s]


def _design(tmp_path, *sets):
    out = tmp_path / "out"
    args = ["design", str(RIG), "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    res = CliRunner().invoke(app, args)
    return res, out


def test_first_try_is_warned_about_bandwidth_and_current():
    """The first settings: the bandwidth is below the unstable conical root, and 1 A per
    air gap only cancels k_s; both warnings give the numbers and what to set."""
    import numpy as np

    from ambctl import run
    from ambctl.advice import bandwidth_warning, current_warning, unstable_pole_hz

    cfg = load(RIG, FIRST_TRY)
    plant = run(cfg, until="check").plant
    fp = unstable_pole_hz(plant.A)
    # the rigid conical root: shaft 0.5 m x 20 mm, disc 100 mm x 32 mm, steel 7810 kg/m³
    rho, L, d, D, t = 7810.0, 0.5, 0.020, 0.100, 0.032
    m_s, m_d = rho * math.pi * d ** 2 / 4 * L, rho * math.pi * D ** 2 / 4 * t
    J = m_s * L ** 2 / 12 + m_d * (3 * (D / 2) ** 2 + t ** 2) / 12
    k_s = 4 * 50.0 / 0.4e-3
    p = math.sqrt(2 * k_s * 0.2 ** 2 / J)
    # the conical root couples only with the antisymmetric bending modes, the first at
    # 775 Hz, four times higher: the rigid estimate holds to about 1 % (0.6 % here)
    assert 2 * math.pi * fp == pytest.approx(p, rel=0.02)
    text = bandwidth_warning(cfg, plant)
    assert "weights.bandwidth_hz = 50 Hz is below" in text
    assert f"{fp:.4g} Hz" in text and f"at least {2 * fp:.3g} Hz" in text
    text = current_warning(cfg)
    assert "weights.max_current_a = 1 A" in text and "1 A per air gap" in text
    assert "at least 2 A" in text
    # the recipe's settings raise neither
    cfg = load(RIG)
    assert bandwidth_warning(cfg, plant) == "" and current_warning(cfg) == ""
    assert np.isfinite(fp)


@pytest.mark.slow
def test_recipe_gives_a_stable_sampled_loop_on_the_full_model(tmp_path):
    """ambctl design: exit 0, the design saw the delay, and the existing full-model
    sampled-data check (10 kHz, Tustin, one sample of delay) holds; ambctl check on the
    saved design: exit 0."""
    res, out = _design(tmp_path)
    assert res.exit_code == 0, res.output
    d = json.loads((out / "design.json").read_text())
    assert d["status"] == "ok", d["failures"]
    delay = d["design_for_delay"]
    assert delay["applied"] and delay["requested"] == "auto"
    assert delay["delay_s"] == pytest.approx(TAU, rel=1e-12)
    assert delay["states"] == delay["pade_order"] * 4          # one per coil axis
    checks = {c["name"]: c for c in d["checks"]}
    sampled = checks["sampled_loop_stable"]
    assert sampled["passed"] and "on the full model" in sampled["detail"]
    assert checks["full_model_stable"]["passed"]
    # the controller has the real plant's channels: 4 sensor errors in, 4 currents out
    K = d["controller"]
    assert len(K["inputs"]) == 4 and len(K["outputs"]) == 4
    res = CliRunner().invoke(app, ["check", str(RIG), "--design", str(out), "--out",
                                   str(tmp_path / "check")])
    assert res.exit_code == 0, res.output


@pytest.mark.slow
def test_without_the_delay_the_sampled_check_names_the_mode(tmp_path):
    """design_for_delay: false: the continuous loops hold, the sampled one fails at the
    775 Hz bending mode; the failure gives the delay's phase lag there (360 f τ) and what
    to change (exit 1)."""
    res, out = _design(tmp_path, "discretise.design_for_delay=false")
    assert res.exit_code == 1, res.output
    d = json.loads((out / "design.json").read_text())
    assert d["design_for_delay"]["applied"] is False
    checks = {c["name"]: c for c in d["checks"]}
    assert checks["full_model_stable"]["passed"]
    detail = checks["sampled_loop_stable"]["detail"]
    assert not checks["sampled_loop_stable"]["passed"]
    assert "continuous loop stable" in detail
    m = re.search(r"unstable: the ([\d.]+) Hz", detail)
    f = float(m.group(1))
    assert 740 < f < 830, detail                 # the 775 Hz mode, moved by the loop
    m = re.search(r"150 µs is ([\d.]+)° of phase at ([\d.]+) Hz", detail)
    assert m, detail
    lag, at = float(m.group(1)), float(m.group(2))
    assert lag == pytest.approx(360 * at * TAU, rel=5e-3)     # printed to 3 digits
    assert "discretise.design_for_delay: true" in detail
    assert "discretise.rate_hz" in detail


def test_a_failure_on_a_mode_not_retained_names_it_and_the_reduce_setting():
    """With reduce.modes: 4 (the rigid roots only) a loop pole made of the first bending
    mode is named as that mode of (M, K), with the reduce.modes that keeps it and every
    mode below 2 x roll_off_hz (the 201 Hz and 775 Hz pairs: 8)."""
    import numpy as np
    import scipy.linalg as sla

    from ambctl import run
    from ambctl.advice import mode_advice
    from ambctl.loop_modes import LoopPole

    cfg = load(RIG, ["reduce.modes=4"])
    full = run(cfg, until="check").full_plant
    w2, Psi = sla.eigh(full.K, full.M)
    f = np.sqrt(np.maximum(w2, 0)) / (2 * np.pi)
    i = int(np.argmax(f > 100.0))                   # the first bending mode (x or y)
    assert i == 4 and 195 < f[i] < 205             # after the 4 unstable rigid roots
    pole = LoopPole(eigenvalue=complex(-0.1, 2 * np.pi * 77.0), z=None, frequency_hz=77.0,
                    damping_ratio=-0.02, log_decrement=float("nan"), oscillating=True,
                    whirl=None, whirl_index=0.0, station_m=None, place=None,
                    shape=Psi[:, i] + 0.05 * Psi[:, 0])
    text = mode_advice(cfg, pole, full, sampled=False)
    assert f"the full model's {f[i]:.4g} Hz mode (mode 5 of (M, K), not in the reduced " \
           "model)" in text
    assert "reduce.modes: 8 (now 4); 8 keeps every mode below 2 x roll_off_hz = 1000 Hz" \
        in text
    # sampled: the phase lag at that mode, 360 f τ
    text = mode_advice(cfg, pole, full, sampled=True)
    assert f"{360 * f[i] * TAU:.3g}° of phase at {f[i]:.4g} Hz" in text
