"""Sweeps on a rotor (Sivrioglu et al.'s spindle, Table 1): the model and the reduction
are built once when no swept key reads them, and a point run on them equals a single
``ambctl design`` run; sweeping a rotor key shares nothing; the Riccati baseline's child
process is off inside sweeps."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ambctl.cli import app
from ambctl.sweep import figures_of, run_sweep
from ambctl.sweep.points import plan

ROOT = Path(__file__).resolve().parents[1]
SPINDLE = str(ROOT / "configs" / "sivrioglu_spindle.yaml")
HINF = str(ROOT / "configs" / "sivrioglu_hinf.yaml")
COLUMNS = ["stable", "min_damping", "sensitivity_peak", "iso_zone", "least_damping"]


@pytest.mark.slow
def test_shared_model_and_reduction_give_the_single_runs_figures(tmp_path):
    r = run_sweep(SPINDLE, grid=["controller.pid.tuning.damping_ratio=[0.3, 0.5]"],
                  overrides=["controller.type=pid"], workers=1, out=tmp_path / "sw",
                  columns=COLUMNS)
    assert r.shared == ("model", "reduce")
    assert r.status == "ok", [rec["error"] for rec in r.records]
    single = CliRunner().invoke(app, [
        "design", SPINDLE, "--set", "controller.type=pid", "--set",
        "controller.pid.tuning.damping_ratio=0.5", "--out", str(tmp_path / "one"),
        "--json"])
    assert single.exit_code == 0, single.output
    want = figures_of(json.loads(single.stdout), {}, COLUMNS)
    got = figures_of(r.records[1]["summary"], r.records[1], COLUMNS)
    assert got["stable"] is want["stable"] is True
    assert got["iso_zone"] == want["iso_zone"]
    # the same model and reduction, built once instead of per run: equal to rounding
    for name in ("min_damping", "sensitivity_peak", "least_damping"):
        assert got[name] == pytest.approx(want[name], rel=1e-9), name
    # a higher damping ratio of the tuning rule damps the one-mass loop more
    first = figures_of(r.records[0]["summary"], r.records[0], COLUMNS)
    assert got["min_damping"] > first["min_damping"]


def test_sweeping_a_rotor_key_shares_no_stage():
    p = plan(SPINDLE, grid=["rotor.bearings[0].bias.current=[0.3, 0.35]"],
             overrides=["controller.type=pid"])
    assert p.shared == ()
    assert p.context.prepared is None
    assert len(set(p.ids)) == 2


def test_the_riccati_baselines_child_process_is_off_inside_sweeps():
    p = plan(HINF, grid=["controller.gamma_margin=[0.02, 0.05]"],
             overrides=["controller.hinf.baseline=always"])
    assert all(pt.overrides[-1] == "controller.hinf.baseline=never" for pt in p.points)
    kept = plan(HINF, grid=["controller.gamma_margin=[0.02, 0.05]"],
                overrides=["controller.hinf.baseline=always", "sweep.baseline=true"])
    assert all("controller.hinf.baseline=never" not in pt.overrides
               for pt in kept.points)
