"""Config loading: every bad input is a ConfigError naming its field path, exit code 2.

Each case mutates the shipped example-1 config and asserts the path and the message.
"""

from __future__ import annotations

import json
import re

import pytest
from typer.testing import CliRunner

from ambctl.cli import app
from ambctl.config import apply_overrides, format_path, load, parse_key_path, schema
from ambctl.errors import ConfigError


def _set(data, path, value):
    node = data
    parts = parse_key_path(path)
    for p in parts[:-1]:
        node = node[p]
    node[parts[-1]] = value


def _delete(data, path):
    node = data
    parts = parse_key_path(path)
    for p in parts[:-1]:
        node = node[p]
    del node[parts[-1]]


# (id, mutation, path regex, message regex)
BAD = [
    ("unknown-top-key", lambda d: d.update(weight={"Q": 1}),
     r"^weight$", r"unknown key \(did you mean weights\?\)"),
    ("unknown-nested-key", lambda d: _set(d, "weights.Rr", 1),
     r"^weights\.Rr$", r"did you mean R\?"),
    ("unknown-plant-key", lambda d: _set(d, "plant.second_order.KK", [[1]]),
     r"^plant\.second_order\.KK$", r"did you mean K\?"),
    ("missing-weights", lambda d: _delete(d, "weights"),
     r"^weights$", r"required by controller, but missing"),
    ("missing-R", lambda d: _delete(d, "weights.R"),
     r"^weights\.R$", r"required by lqr_rate, but missing"),
    ("bad-controller-type", lambda d: _set(d, "controller.type", "lqr_rat"),
     r"^controller\.type$", r"did you mean 'lqr_rate'\?"),
    ("bad-compare-item", lambda d: _set(d, "controller.compare", ["lqr", "hinf2"]),
     r"^controller\.compare\[1\]$", r"expected one of 'lqr', 'lqr_rate'"),
    ("ragged-matrix", lambda d: _set(d, "plant.second_order.K", [[2, -1], [-1, 2, -1]]),
     r"^plant\.second_order\.K$", r"equal-length rows"),
    ("non-number-in-matrix", lambda d: _set(d, "plant.second_order.M",
                                            [[1, 0, 0], [0, "one", 0], [0, 0, 1]]),
     r"^plant\.second_order\.M$", r"expected a matrix"),
    ("K-wrong-size", lambda d: _set(d, "plant.second_order.K", [[2, -1], [-1, 2]]),
     r"^plant\.second_order\.K$", r"expected a 3x3 matrix \(same size as M\), got 2x2"),
    ("F-wrong-rows", lambda d: _set(d, "plant.second_order.F", [[1, 0], [0, 1]]),
     r"^plant\.second_order\.F$", r"expected 3 rows"),
    ("M-not-positive-definite", lambda d: _set(d, "plant.second_order.M",
                                               [[1, 0, 0], [0, -1, 0], [0, 0, 1]]),
     r"^plant\.second_order\.M$", r"positive definite matrix \[kg\]"),
    ("both-plant-forms", lambda d: _set(d, "plant.state_space", {"A": [[0]], "B": [[1]]}),
     r"^plant$", r"exactly one of second_order, state_space"),
    ("R-not-positive-definite", lambda d: _set(d, "weights.R", [0.1, 0.0]),
     r"^weights\.R$", r"positive definite"),
    ("R-wrong-size", lambda d: _set(d, "weights.R", [[1, 0, 0], [0, 1, 0], [0, 0, 1]]),
     r"^weights\.R$", r"expected a 2x2 matrix \(one row per input\), got 3x3"),
    ("Q-diagonal-wrong-length", lambda d: _set(d, "weights.Q", [1, 2, 3]),
     r"^weights\.Q$", r"expected 6 diagonal values \(one row per state\), got 3"),
    ("Q-not-symmetric", lambda d: _set(d, "weights.Q", [[1 if i == j else (0.5 if i < j
                                                                          else 0)
                                                         for j in range(6)]
                                                        for i in range(6)]),
     r"^weights\.Q$", r"symmetric"),
    ("Q-indefinite", lambda d: _set(d, "weights.Q", [1, 1, -1, 1, 1, 1]),
     r"^weights\.Q$", r"positive semidefinite"),
    ("energy-with-negative-stiffness", lambda d: _set(d, "plant.second_order.K",
                                                      [[-2, 1, 0], [1, 2, -1], [0, -1, 1]]),
     r"^weights\.Q$", r"K must be positive semidefinite"),
    ("S-missing-for-lqr_rate", lambda d: _delete(d, "weights.S"),
     r"^weights\.S$", r"required by lqr_rate"),
    ("S-not-a-weight", lambda d: _set(d, "weights.S", "big"),
     r"^weights\.S$", r"expected a number \(times I\)"),
    ("not-stabilisable", lambda d: _set(d, "plant.second_order.F", [[0, 0], [0, 0], [0, 0]]),
     r"^plant$", r"not stabilisable"),
    ("not-detectable", lambda d: (_set(d, "weights.Q", [0, 0, 0, 0, 0, 0]),
                                  _set(d, "controller.compare", [])),
     r"^weights\.Q$", r"not detectable"),
    ("negative-horizon", lambda d: _set(d, "simulate.t_end", -60),
     r"^simulate\.t_end$", r"expected a positive number \[s\], got -60"),
    ("dt-not-a-number", lambda d: _set(d, "simulate.dt", "fast"),
     r"^simulate\.dt$", r"expected a number \[s\], got 'fast'"),
    ("dt-longer-than-horizon", lambda d: _set(d, "simulate.dt", 100),
     r"^simulate\.dt$", r"less than t_end"),
    ("too-many-samples", lambda d: _set(d, "simulate.dt", 1e-6),
     r"^simulate\.dt$", r"more than 2,000,000"),
    ("initial-q-wrong-length", lambda d: _set(d, "simulate.initial.q", [1, -1]),
     r"^simulate\.initial\.q$", r"expected 3 values"),
    ("initial-x-for-second-order", lambda d: _set(d, "simulate.initial.x", [0] * 6),
     r"^simulate\.initial\.x$", r"takes q and qdot"),
    ("initial-u-wrong-length", lambda d: _set(d, "simulate.initial.u", [0, 0, 0]),
     r"^simulate\.initial\.u$", r"expected 2 values"),
    ("bool-is-not-a-number", lambda d: _set(d, "weights.R", True),
     r"^weights\.R$", r"expected a number \(times I\)"),
    ("inputs-wrong-count", lambda d: _set(d, "plant.inputs", ["A"]),
     r"^plant\.inputs$", r"expected 2 names"),
    ("section-not-a-mapping", lambda d: _set(d, "simulate", 5),
     r"^simulate$", r"expected a mapping"),
]


@pytest.mark.parametrize("mutate, path, message", [c[1:] for c in BAD],
                         ids=[c[0] for c in BAD])
def test_bad_config_names_its_field(example1_dict, write_config, mutate, path, message):
    mutate(example1_dict)
    cfg_path = write_config(example1_dict)
    with pytest.raises(ConfigError) as info:
        load(cfg_path)
    problems = info.value.problems
    matched = [p for p in problems if re.search(path, p.path) and re.search(message, p.message)]
    assert matched, [str(p) for p in problems]
    assert str(cfg_path) in str(info.value)
    # and through the command: exit code 2, the same problem on stderr, no traceback
    res = CliRunner().invoke(app, ["validate", str(cfg_path)])
    assert res.exit_code == 2
    assert f"  {matched[0]}" in res.stderr
    assert "Traceback" not in res.stderr


@pytest.mark.parametrize("mutate", [BAD[0][1], BAD[9][1], BAD[21][1]],
                         ids=[BAD[0][0], BAD[9][0], BAD[21][0]])
def test_bad_config_exits_2_without_traceback_or_output(example1_dict, write_config,
                                                        tmp_path, mutate):
    mutate(example1_dict)
    cfg_path = write_config(example1_dict)
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["design", str(cfg_path), "--out", str(out)])
    assert res.exit_code == 2
    assert "Traceback" not in res.output
    assert str(cfg_path) in res.stderr
    assert not out.exists()


def test_all_problems_are_reported_together(example1_dict, write_config):
    _set(example1_dict, "weights.Rr", 1)
    _set(example1_dict, "controller.type", "lq")
    _set(example1_dict, "simulate.t_end", -1)
    with pytest.raises(ConfigError) as info:
        load(write_config(example1_dict))
    paths = {p.path for p in info.value.problems}
    assert paths == {"weights.Rr", "controller.type", "simulate.t_end"}
    assert "3 problems" in str(info.value)


def test_yaml_syntax_error_gives_line(tmp_path):
    bad = tmp_path / "broken.yaml"
    bad.write_text("plant:\n  second_order: [1,\n")
    with pytest.raises(ConfigError, match=r"not valid YAML at line \d+"):
        load(bad)


def test_yaml_is_read_safely(tmp_path):
    bad = tmp_path / "unsafe.yaml"
    bad.write_text("plant: !!python/object/apply:os.system ['echo hi']\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load(bad)


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read the file"):
        load(tmp_path / "nope.yaml")


def test_yaml11_exponent_strings_are_numbers(example1_dict, write_config):
    example1_dict["weights"]["R"] = "1e-1"      # PyYAML reads 1e-1 as a string
    cfg = load(write_config(example1_dict))
    assert cfg.weights.R == 0.1


def test_overrides_set_nested_keys_as_yaml(example1_dict, write_config):
    path = write_config(example1_dict)
    cfg = load(path, ["weights.S=10", "controller.compare=[]", "simulate.initial.q[1]=-2"])
    assert cfg.weights.S == 10.0
    assert cfg.controller.compare == ()
    assert cfg.simulate.initial.q == (1.0, -2.0, 0.0)


def test_override_values_are_never_evaluated(example1_dict, write_config):
    with pytest.raises(ConfigError, match=r"weights\.S: expected a number \(times I\)"):
        load(write_config(example1_dict), ["weights.S=__import__('os').getcwd()"])


@pytest.mark.parametrize("item, match", [("weights.S", "expected --set key.path=value"),
                                         ("simulate.initial.q[7]=1", r"no list item \[7\]"),
                                         ("weights..S=1", "cannot read the key path")])
def test_bad_overrides(example1_dict, item, match):
    with pytest.raises(ConfigError, match=match):
        apply_overrides(example1_dict, [item])


def test_key_paths_round_trip():
    parts = parse_key_path("rotor.bearings[1].gap")
    assert parts == ["rotor", "bearings", 1, "gap"]
    assert format_path(parts) == "rotor.bearings[1].gap"


def test_state_space_plant_and_weight_forms(write_config):
    cfg = load(write_config({
        "plant": {"state_space": {"A": [[0, 1], [0, 0]], "B": [[0], [1]],
                                  "states": ["x", "v"]}, "inputs": ["force"]},
        "weights": {"Q": [[1, 0], [0, 0]], "R": [2.0], "S": 1},
        "controller": {"type": "lqr", "compare": ["lqr_rate"]},
        "simulate": {"initial": {"x": [1, 0]}, "t_end": 10, "dt": 0.01}}))
    assert cfg.kinds == ("lqr", "lqr_rate")


def test_energy_needs_a_second_order_plant(write_config):
    with pytest.raises(ConfigError, match=r"weights\.Q: 'energy' needs a second-order"):
        load(write_config({"plant": {"state_space": {"A": [[0]], "B": [[1]]}},
                           "weights": {"Q": "energy", "R": 1},
                           "controller": {"type": "lqr"}}))


def test_schema_is_json_schema_with_the_sections():
    s = schema()
    assert set(s["properties"]) >= {"plant", "weights", "controller", "simulate", "output"}
    assert s["additionalProperties"] is False
    res = CliRunner().invoke(app, ["schema"])
    assert res.exit_code == 0
    assert json.loads(res.stdout)["title"] == "Config"
