"""Sweep grids: the values of a swept key (lists, numpy's linspace and logspace), parsed
and never evaluated, everything else refused with its field path; the Cartesian
``--grid``, the element-wise ``--zip``, and the config's ``sweep:`` section."""

from __future__ import annotations

import numpy as np
import pytest

from ambctl.config import load
from ambctl.errors import ConfigError
from ambctl.sweep.grid import build_grid, parse_values, yaml_value


@pytest.mark.parametrize("spec, reference", [
    ("linspace(0, 1, 5)", np.linspace(0, 1, 5)),
    ("linspace(-2.5,7e-1,4)", np.linspace(-2.5, 0.7, 4)),
    ("linspace(3, 3, 1)", np.linspace(3, 3, 1)),
    ("logspace(-3, 2, 11)", np.logspace(-3, 2, 11)),
    ("  logspace( 0 , 1.5 , 7 ) ", np.logspace(0, 1.5, 7)),
])
def test_linspace_and_logspace_have_numpys_meaning(spec, reference):
    values = parse_values(spec)
    assert all(type(v) is float for v in values)
    # numpy's definition (a + k (b - a)/(n - 1), 10**that); pow may differ from numpy's
    # by an ulp on some platforms: 4 ulps relative
    np.testing.assert_allclose(values, reference, rtol=4 * np.finfo(float).eps, atol=0)
    assert values[0] == pytest.approx(reference[0], rel=1e-15)
    assert values[-1] == pytest.approx(reference[-1], rel=1e-15)


def test_a_list_is_read_as_yaml():
    assert parse_values("[0.1, 1, 10]") == (0.1, 1, 10)
    assert parse_values("[lqr, lqr_rate]") == ("lqr", "lqr_rate")
    assert parse_values([1, 2]) == (1, 2)
    assert parse_values("[[1, 0], [0, 1]]") == ([1, 0], [0, 1])


@pytest.mark.parametrize("spec, message", [
    ("range(3)", "expected a list"),
    ("np.linspace(0, 1, 3)", "expected a list"),
    ("__import__('os').system('true')", "expected a list"),
    ("linspace(0, 1)", "expected a list"),
    ("logspace(a, b, 3)", "expected a list"),
    ("linspace(0, 1, 2.5)", "expected a list"),
    ("5", "expected a list"),
    ("lqr", "expected a list"),
    (5, "expected a list"),
    ({"a": 1}, "expected a list"),
    ("[]", "at least one value"),
    ("linspace(0, 1, 0)", "n from 1"),
    ("logspace(0, 400, 3)", "within ±300"),
    ("[1, {a: 2}]", "plain values"),
    ("[1, 2", "cannot read the list"),
])
def test_anything_else_is_refused(spec, message):
    with pytest.raises(ValueError, match=message):
        parse_values(spec)


def test_grid_errors_name_the_key_and_all_problems_at_once():
    with pytest.raises(ConfigError) as err:
        build_grid(["weights.S=range(3)", "weights.R=[0.1]", "nonsense",
                    "output.dir=[a, b]"], ["weights.Q=[1, 2]", "controller.type=[lqr]"])
    paths = [p.path for p in err.value.problems]
    assert paths == ["weights.S", "nonsense", "output.dir", "--zip"]
    assert err.value.source == "--grid"


def test_grid_is_cartesian_first_key_slowest_then_the_zipped_keys():
    g = build_grid(["weights.S=[1, 2]", "weights.R=[10, 20, 30]"],
                   ["a.x=[5, 6]", "a.y=[7, 8]"])
    pts = g.points()
    assert g.size == len(pts) == 12
    assert [p.values for p in pts[:3]] == [
        (("weights.S", 1), ("weights.R", 10), ("a.x", 5), ("a.y", 7)),
        (("weights.S", 1), ("weights.R", 10), ("a.x", 6), ("a.y", 8)),
        (("weights.S", 1), ("weights.R", 20), ("a.x", 5), ("a.y", 7))]
    assert pts[-1].overrides == ("weights.S=2", "weights.R=30", "a.x=6", "a.y=8")
    assert [p.index for p in pts] == list(range(12))


def test_a_zip_alone_pairs_element_wise():
    g = build_grid((), ["weights.R=[0.1, 1]", "weights.S=[10, 100]"])
    assert [dict(p.values) for p in g.points()] == [
        {"weights.R": 0.1, "weights.S": 10}, {"weights.R": 1, "weights.S": 100}]


@pytest.mark.parametrize("value", [1e-5, 0.001, 1.0, 123456.789, 1e22, -3.0e-300, 7,
                                   True, None, "lqr", [1.5e-07, 2]])
def test_override_text_reads_back_as_the_same_value(value):
    from ambctl.config.reading import parse_yaml

    assert parse_yaml(yaml_value(value)) == value


def test_the_config_sweep_section_is_checked_with_field_paths(example1_dict, write_config):
    example1_dict["sweep"] = {"grid": {"weights.S": "range(3)", "weights.R": [0.1, 1]},
                              "columns": ["J", "peak_forse_rate"]}
    with pytest.raises(ConfigError) as err:
        load(write_config(example1_dict))
    text = str(err.value)
    assert "sweep.grid.weights.S: expected a list" in text
    assert "sweep.columns: unknown figure 'peak_forse_rate' (did you mean " \
           "peak_force_rate?)" in text


def test_the_config_sweep_zip_lengths_must_agree(example1_dict, write_config):
    example1_dict["sweep"] = {"zip": {"weights.S": [1, 2], "weights.R": [0.1]}}
    with pytest.raises(ConfigError, match=r"sweep: .*same number of values"):
        load(write_config(example1_dict))


def test_a_valid_sweep_section_loads(example1_dict, write_config):
    example1_dict["sweep"] = {"grid": {"weights.S": "logspace(-1, 2, 4)"},
                              "zip": {"weights.R": [0.1, 1]}, "pareto": ["J", "wall_s"]}
    cfg = load(write_config(example1_dict))
    assert cfg.sweep.grid["weights.S"] == "logspace(-1, 2, 4)"
    assert cfg.sweep.pareto == ("J", "wall_s")


SWEEP_MODULES = ["ambctl.sweep", "ambctl.sweep.grid", "ambctl.sweep.points",
                 "ambctl.sweep.figures", "ambctl.sweep.execute", "ambctl.sweep.results"]


def _public(names):
    import importlib
    import inspect

    for name in names:
        mod = importlib.import_module(name)
        for attr, obj in vars(mod).items():
            if (not attr.startswith("_") and inspect.isfunction(obj)
                    and obj.__module__ == name):
                yield f"{name}.{attr}"


@pytest.mark.parametrize("qualname", sorted(_public(SWEEP_MODULES)))
def test_the_sweep_api_has_numpydoc_docstrings(qualname):
    from numpydoc.validate import validate

    errors = [(c, m) for c, m in validate(qualname)["errors"]
              if c in {"GL08", "PR01", "PR02", "SS01"}]
    assert not errors, errors
