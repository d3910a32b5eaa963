"""``ambctl sweep`` on Houlston et al.'s example 1 (LQR-family designs, milliseconds
each): a point's figures are a single ``ambctl design --set`` run's, the paper's cost at
its weights, failing and invalid points and the exit codes, resume after ``kill -9``,
a changed grid re-running only the new points, and the same CSV from 1 or 2 workers."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ambctl.cli import app
from ambctl.sweep import figures_of, run_sweep

ROOT = Path(__file__).resolve().parents[1]
EX1 = str(ROOT / "configs" / "houlston_example1.yaml")


def rows(folder: Path) -> list[dict]:
    with open(folder / "sweep.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def without_wall(rs: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rs]


def invoke(*args):
    return CliRunner().invoke(app, list(args))


def test_a_points_figures_are_those_of_a_single_design_run(tmp_path):
    res = invoke("sweep", EX1, "--grid", "weights.S=[10, 100]", "--grid",
                 "weights.R=[0.1]", "--out", str(tmp_path / "sw"), "--workers", "1",
                 "--columns", "J,stable,min_damping,sensitivity_peak,iso_zone")
    assert res.exit_code == 0, res.output
    got = rows(tmp_path / "sw")
    assert [r["weights.S"] for r in got] == ["10", "100"]
    single = invoke("design", EX1, "--set", "weights.S=10", "--set", "weights.R=0.1",
                    "--out", str(tmp_path / "one"), "--json")
    assert single.exit_code == 0, single.output
    want = figures_of(json.loads(single.stdout), {}, ["J", "stable", "min_damping",
                                                      "sensitivity_peak", "iso_zone"])
    row = got[0]
    # the same pipeline on the same config: equal to rounding (another process, the
    # same BLAS), relative to each figure
    for name in ("J", "min_damping", "sensitivity_peak"):
        assert float(row[name]) == pytest.approx(want[name], rel=1e-12), name
    assert row["stable"] == "true" and want["stable"] is True
    assert row["iso_zone"] == want["iso_zone"]
    assert row["status"] == "ok" and row["error"] == ""
    # Houlston et al. section 5 at their weights (S = 100, R = 0.1): the printed
    # "J_aug = 161" is 2J to 3 digits; the exact Lyapunov value 80.11198 is the
    # reference test's (tests/reference/test_houlston_example1.py)
    J = float(got[1]["J"])
    assert 2 * J == pytest.approx(161, rel=0.01)
    assert J == pytest.approx(80.11198, rel=1e-6)


def test_simulated_points_report_the_peak_force_rate_and_the_pareto_plot(tmp_path):
    r = run_sweep(EX1, grid=["weights.S=[1, 100]"], until="simulate", workers=1,
                  out=tmp_path / "sw")
    assert r.status == "ok"
    got = rows(tmp_path / "sw")
    single = invoke("simulate", EX1, "--set", "weights.S=100", "--out",
                    str(tmp_path / "one"), "--json")
    costs = json.loads(single.stdout)["simulation"]["costs"]["controllers"]["lqr_rate"]
    assert float(got[1]["peak_force_rate"]) == pytest.approx(
        max(costs["peak_input_rate"]), rel=1e-12)
    assert float(got[1]["peak_force"]) == pytest.approx(max(costs["peak_input"]),
                                                        rel=1e-12)
    # the rate penalty lowers the peak force rate (Houlston et al.'s point): S = 100 below
    # S = 1
    assert float(got[1]["peak_force_rate"]) < float(got[0]["peak_force_rate"])
    names = set(os.listdir(tmp_path / "sw"))
    assert {"pareto.png", "sweep_weights.S.png", "sweep.json", "ambctl-run.json"} <= names
    manifest = json.loads((tmp_path / "sw" / "ambctl-run.json").read_text())
    assert manifest["status"] == "ok" and "sweep.csv" in manifest["files"]


def test_a_failing_point_is_recorded_and_the_others_run(tmp_path):
    # checks.min_damping_ratio 0.05: S = 100 damps less (0.0205), S = 1 and 10 pass
    args = ["sweep", EX1, "--grid", "weights.S=[1, 100, 10]", "--set",
            "checks.min_damping_ratio=0.05", "--out", str(tmp_path / "sw"), "--workers", "1"]
    res = invoke(*args)
    assert res.exit_code == 1
    got = rows(tmp_path / "sw")
    assert [r["status"] for r in got] == ["ok", "failed", "ok"]
    assert "checks.min_damping_ratio" in got[1]["error"]
    assert float(got[1]["min_damping"]) < 0.05 <= float(got[2]["min_damping"])
    assert "point 1 (weights.S=100) failed" in res.stderr
    ok = invoke(*args, "--allow-failures", "--json")
    assert ok.exit_code == 0
    summary = json.loads(ok.stdout)
    assert (summary["status"], summary["failed"], summary["ran"]) == ("failed", 1, 0)
    assert summary["failures"][0]["values"] == {"weights.S": 100}


def test_an_invalid_point_is_exit_2_and_bad_grids_write_nothing(tmp_path):
    res = invoke("sweep", EX1, "--grid", "weights.R=[1, -1]", "--out",
                 str(tmp_path / "sw"), "--workers", "1")
    assert res.exit_code == 2
    got = rows(tmp_path / "sw")
    assert [r["status"] for r in got] == ["ok", "invalid"]
    assert "weights.R" in got[1]["error"] and "[from --grid weights.R=-1]" in got[1]["error"]
    for grid in ("weights.R=range(3)", "weights.Rr=[1, 2]", "weights.S=logspace(1,2)"):
        res = invoke("sweep", EX1, "--grid", grid, "--out", str(tmp_path / "bad"),
                     "--json")
        assert res.exit_code == 2, grid
        out = json.loads(res.stdout)
        assert out["status"] == "bad_input"
        assert out["problems"][0]["path"] == grid.split("=")[0], out
        assert "Traceback" not in res.output
        assert not (tmp_path / "bad").exists()
    res = invoke("sweep", EX1, "--grid", "weights.S=[1]", "--columns", "J,gama",
                 "--out", str(tmp_path / "bad"))
    assert res.exit_code == 2 and "did you mean gamma" in res.stderr


def test_a_changed_grid_runs_only_the_new_points(tmp_path):
    out = tmp_path / "sw"
    first = run_sweep(EX1, grid=["weights.S=[1, 10]"], workers=1, out=out)
    assert first.ran == 2
    again = run_sweep(EX1, grid=["weights.S=[1, 10, 100]"], workers=1, out=out)
    assert again.ran == 1 and len(again.records) == 3
    assert [r["weights.S"] for r in rows(out)] == ["1", "10", "100"]
    # a change of an unswept key changes every point's config: all are run again
    changed = run_sweep(EX1, grid=["weights.S=[1, 10, 100]"], overrides=["weights.R=1"],
                        workers=1, out=out)
    assert changed.ran == 3
    assert {r["id"] for r in rows(out)}.isdisjoint({r["id"] for r in first.records})


def test_one_or_two_workers_give_the_same_csv(tmp_path):
    grid = ["weights.S=logspace(0, 2, 3)", "weights.R=[0.1, 1]"]
    run_sweep(EX1, grid=grid, workers=1, out=tmp_path / "one")
    run_sweep(EX1, grid=grid, workers=2, out=tmp_path / "two")
    a, b = rows(tmp_path / "one"), rows(tmp_path / "two")
    assert len(a) == 6 and [r["point"] for r in b] == [str(i) for i in range(6)]
    assert without_wall(a) == without_wall(b)
    ja = [json.loads(line)["id"] for line in (tmp_path / "two" / "sweep.jsonl").open()]
    assert ja == [r["id"] for r in a]


def test_keep_points_writes_each_points_outputs(tmp_path):
    r = run_sweep(EX1, grid=["weights.S=[1, 10]"], workers=1, out=tmp_path / "sw",
                  keep_points=True)
    for rec in r.records:
        folder = tmp_path / "sw" / "points" / rec["id"]
        design = json.loads((folder / "design.json").read_text())
        assert design["cost"]["J"] == pytest.approx(
            rec["summary"]["design"]["cost"]["J"], rel=1e-15)
        assert (folder / "ambctl-run.json").is_file()
    # without --keep-points the next run removes them (the out dir holds one run's files)
    run_sweep(EX1, grid=["weights.S=[1, 10]"], workers=1, out=tmp_path / "sw")
    assert not (tmp_path / "sw" / "points").exists()


@pytest.mark.slow
def test_kill_9_mid_sweep_then_resume_loses_and_duplicates_nothing(tmp_path):
    out = tmp_path / "sw"
    args = [sys.executable, "-m", "ambctl", "sweep", EX1, "--grid",
            "weights.S=logspace(-1, 2, 16)", "--workers", "1", "--out", str(out)]
    proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    jsonl = out / "sweep.jsonl"
    deadline = time.monotonic() + 120
    lines = 0
    while time.monotonic() < deadline and proc.poll() is None:
        lines = jsonl.read_text().count("\n") if jsonl.exists() else 0
        if lines >= 3:
            break
        time.sleep(0.01)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (out / "ambctl-run.json").exists()        # no manifest: unfinished
    done = [json.loads(line)["id"] for line in jsonl.read_text().splitlines()
            if line.strip()]
    assert 3 <= len(done) < 16
    with open(jsonl, "a") as fh:                          # a line cut off by the kill
        fh.write('{"id": "0123456789abcdef", "status": "ok", "values": {"weights')
    res = subprocess.run(args + ["--json"], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["ran"] == 16 - len(done) and summary["resumed"] == len(done)
    got = rows(out)
    assert [r["point"] for r in got] == [str(i) for i in range(16)]
    assert len({r["id"] for r in got}) == 16
    assert all(r["status"] == "ok" for r in got)
    records = [json.loads(line) for line in jsonl.read_text().splitlines()]
    assert [r["id"] for r in records] == [r["id"] for r in got]
    ref = run_sweep(EX1, grid=["weights.S=logspace(-1, 2, 16)"], workers=1,
                    out=tmp_path / "ref")
    assert without_wall(rows(tmp_path / "ref")) == without_wall(got)
    assert ref.ran == 16


@pytest.mark.slow
def test_a_local_dask_cluster_gives_the_pool_csv(tmp_path):
    pytest.importorskip("distributed")
    grid = ["weights.S=[1, 10, 100]", "weights.R=[0.1, 1]"]
    run_sweep(EX1, grid=grid, workers=2, out=tmp_path / "pool")
    res = invoke("sweep", EX1, "--grid", grid[0], "--grid", grid[1], "--scheduler",
                 "local:2", "--out", str(tmp_path / "dask"), "--json")
    assert res.exit_code == 0, res.output
    assert without_wall(rows(tmp_path / "dask")) == without_wall(rows(tmp_path / "pool"))
    assert len(rows(tmp_path / "dask")) == 6


def test_scheduler_addresses_are_checked():
    res = invoke("sweep", EX1, "--grid", "weights.S=[1]", "--scheduler", "localhost",
                 "--json")
    assert res.exit_code == 2
    assert json.loads(res.stdout)["problems"][0]["path"] == "--scheduler"


def test_sweep_help_imports_no_heavy_module():
    code = ("import sys; from typer.testing import CliRunner; from ambctl.cli import app; "
            "r = CliRunner().invoke(app, ['sweep', '--help']); assert r.exit_code == 0; "
            "print([m for m in ('control', 'cvxpy', 'matplotlib', 'distributed') "
            "if m in sys.modules])")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True)
    assert res.stdout.strip() == "[]", res.stderr
