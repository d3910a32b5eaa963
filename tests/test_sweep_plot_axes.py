"""The axes of a sweep's per-key plots (sweep.plot_data), from a real sweep's records."""
import json
import subprocess
import sys
from pathlib import Path

from ambctl.sweep import plot_data

EX1 = Path(__file__).parent.parent / "configs" / "houlston_example1.yaml"


def test_a_weight_swept_over_decades_is_on_a_log_axis(tmp_path):
    # logspace(-1,1,3) = 0.1, 1, 10 (the README's kind of sweep) was drawn on a linear
    # axis, its two low points squeezed at the left; a linear grid stays linear
    out = tmp_path / "sw"
    run = subprocess.run([sys.executable, "-m", "ambctl", "sweep", str(EX1),
                          "--grid", "weights.S=logspace(-1,1,3)",
                          "--grid", "weights.R=[1,2,3]", "--workers", "1",
                          "--out", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    records = [json.loads(line) for line in (out / "sweep.jsonl").read_text().splitlines()]
    data = plot_data(records, ["weights.S", "weights.R"], ["J", "min_damping"],
                     ["J", "min_damping"])
    axes = {e["key"]: e["log_x"] for e in data["per_key"]}
    assert axes == {"weights.S": True, "weights.R": False}
    xs = sorted(set(next(e for e in data["per_key"] if e["key"] == "weights.S")
                    ["panels"][0]["x"]))
    assert xs == [0.1, 1.0, 10.0]
