"""Input that must never hang, crash, or pass silently (issue 8).

Each case goes through the command (``CliRunner``: exit code 2, the field path on stderr,
no traceback, within a time bound generous enough for a loaded machine; the alias bomb
took minutes and gigabytes before) and through the library (``ConfigError`` naming the
path).
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import yaml
from typer.testing import CliRunner

import ambctl
from ambctl.cli import app
from ambctl.config import load, reading
from ambctl.config.fields import short
from ambctl.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
SPINDLE = ROOT / "configs" / "sivrioglu_spindle.yaml"
#: seconds; each case takes well under one on an idle machine
BOUND = 10.0

STATE_SPACE = """\
plant:
  state_space:
    A: [[0, 1], [-1, -0.1]]
    B: [[0], [1]]
"""

SECOND_ORDER = """\
plant:
  second_order:
    M: {M}
    K: {K}
    F: [[1], [0]]
"""

LOADERS = [pytest.param(reading.LOADER, id="libyaml" if reading.LOADER is not
                        reading._PureLoader else "pure"),
           pytest.param(reading._PureLoader, id="pure-python")]


@pytest.fixture(params=LOADERS)
def loader(request, monkeypatch):
    """Run a case with libyaml's loader and with the pure-Python fallback."""
    monkeypatch.setattr(reading, "LOADER", request.param)
    return request.param


def write(tmp_path: Path, text: str | bytes, name: str = "case.yaml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def refused(path: Path, field: str, message: str, *, command: str = "validate",
            until: str | None = None, bound: float = BOUND) -> ConfigError:
    """Assert the CLI and the library both refuse the file with ``field: message``."""
    t0 = time.perf_counter()
    res = CliRunner().invoke(app, [command, str(path), "--out", str(path.parent / "out")]
                             if command != "validate" else [command, str(path)])
    seconds = time.perf_counter() - t0
    assert res.exit_code == 2, (res.exit_code, res.output, res.exception)
    assert "Traceback" not in res.output
    line = f"{field}: " if field else ""
    assert re.search(rf"(?m)^  {re.escape(line)}.*{message}", res.stderr), res.stderr
    assert seconds < bound, f"{seconds:.1f} s"
    t0 = time.perf_counter()
    pattern = rf"(?m)^  {re.escape(line)}.*{message}"
    with pytest.raises(ConfigError, match=pattern) as info:
        cfg = load(path)
        if until is not None:
            ambctl.run(cfg, until=until)
    assert time.perf_counter() - t0 < bound
    return info.value


# ----------------------------------------------------------------------- duplicate keys


def test_duplicate_keys_are_errors_with_path_and_lines(tmp_path, loader):
    text = STATE_SPACE + ("weights: {R: 0.1, S: 1, R: 1000}\n"
                          "controller:\n  type: lqr\n  type: lqr_rate\n")
    err = refused(write(tmp_path, text), "weights.R",
                  r"duplicate key \(first at line 5, column 11, again at line 5, column 25\)")
    # every duplicate is listed, each with its path and both lines
    assert [str(p) for p in err.problems][1:] == [
        "controller.type: duplicate key (first at line 7, again at line 8); give each key "
        "once"]


def test_duplicate_keys_in_a_list_item_and_equal_scalars(tmp_path, loader):
    # 1 and 0x1 are the same integer key; the path goes through the list index
    text = ("rotor:\n  shaft:\n    - {length: 0.1, diameter: 0.03}\n"
            "    - length: 0.1\n      diameter: 0.03\n      length: 0.2\n"
            "  materials: {1: {E: 1, rho: 1}, 0x1: {E: 2, rho: 2}}\n")
    err = refused(write(tmp_path, text), "rotor.shaft[1].length",
                  r"first at line 4, again at line 6")
    assert any(p.path == "rotor.materials.0x1" for p in err.problems)


def test_merge_keys_are_not_duplicates(tmp_path, loader):
    # an explicit key overriding a merged one (<<) is what merging is for
    text = ("rotor:\n  shaft:\n    - &sec {length: 0.1, diameter: 0.03}\n"
            "    - {<<: *sec, length: 0.2}\n  supports: [{at: 0}]\n")
    cfg = load(write(tmp_path, text))
    assert [s.length for s in cfg.rotor.shaft] == [0.1, 0.2]
    assert cfg.rotor.shaft[1].diameter == 0.03


# ---------------------------------------------------------------------- alias bombs


def _bomb(levels: int = 9) -> str:
    lines = ["      - &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for k in range(1, levels):
        lines.append(f"      - &a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]")
    return STATE_SPACE + "    states:\n" + "\n".join(lines) + "\n"


def test_alias_bomb_in_a_valid_field_is_refused_at_once(tmp_path, loader):
    # nine levels of nine: 4.3e8 strings from 600 bytes; this took minutes and gigabytes
    refused(write(tmp_path, _bomb()), "plant.state_space.states[6]",
            r"the document expands to more than 4,000,000 values \(YAML aliases\?\)")


def test_alias_bomb_in_an_override_is_refused(tmp_path):
    parts, prev = ["&l0 [x, x, x, x, x, x, x, x, x]"], "l0"
    for k in range(1, 9):
        parts.append(f"&l{k} [" + ", ".join([f"*{prev}"] * 9) + "]")
        prev = f"l{k}"
    bomb = "[" + ", ".join(parts) + "]"
    path = write(tmp_path, STATE_SPACE)
    t0 = time.perf_counter()
    res = CliRunner().invoke(app, ["validate", str(path), "--set",
                                   f"plant.state_space.states={bomb}"])
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert "plant.state_space.states[6]: cannot read --set" in res.stderr
    assert "expands to more than" in res.stderr
    assert time.perf_counter() - t0 < BOUND


def test_alias_inside_itself_is_an_error(tmp_path, loader):
    refused(write(tmp_path, STATE_SPACE + "    states: &s [a, *s]\n"),
            "plant.state_space.states[1]", r"refers to a collection that contains it "
                                           r"\(line 5\)")


def test_short_is_lazy_on_a_huge_shared_structure():
    big: list = ["lol"] * 9
    for _ in range(9):                  # 9**10 = 3.5e9 leaves, 90 list objects
        big = [big] * 9
    t0 = time.perf_counter()
    text = short(big)
    assert time.perf_counter() - t0 < 0.1
    assert len(text) == 60 and text.endswith("...")
    cyclic: list = [1]
    cyclic.append(cyclic)
    assert len(short(cyclic)) == 60
    assert short("x" * 10 ** 7).endswith("...") and len(short("x" * 10 ** 7)) == 60
    assert short([1, 2]) == "[1, 2]" and short((1,)) == "(1,)" and short({"a": 1}) == "{'a': 1}"


# --------------------------------------------------------------------- size and nesting


def test_file_size_limit(tmp_path, monkeypatch):
    monkeypatch.setattr(reading, "MAX_FILE_BYTES", 200)
    refused(write(tmp_path, STATE_SPACE + "# " + "x" * 300 + "\n"), "",
            r"larger than the 0 MiB limit")
    assert reading.MAX_FILE_BYTES == 200
    monkeypatch.undo()
    assert "64 MiB" in str(pytest.raises(ConfigError, reading.read_text, _huge(tmp_path)).value)


def _huge(tmp_path: Path) -> Path:
    path = tmp_path / "huge.yaml"
    with open(path, "wb") as fh:        # sparse: no disk is written
        fh.truncate(reading.MAX_FILE_BYTES + 1)
    return path


def test_value_count_limit_before_composing(tmp_path, monkeypatch):
    monkeypatch.setattr(reading, "MAX_VALUES", 1000)
    row = "[" + ", ".join(["0.0"] * 3000) + "]"
    refused(write(tmp_path, STATE_SPACE + f"    states: {row}\n"), "",
            r"the document holds more than 1,000 values")
    row = "[" + ", ".join(["0.0"] * 1200) + "]"   # under the separator bound: counted
    refused(write(tmp_path, STATE_SPACE + f"    states: {row}\n"),
            "plant.state_space.states", r"expands to more than 1,000 values")


def test_deep_nesting(tmp_path, loader):
    deep = "[" * 5000 + "]" * 5000
    res = CliRunner().invoke(app, ["validate", str(write(tmp_path, f"name: {deep}\n"))])
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert re.search(r"nested deeper than|maximum nesting depth", res.stderr), res.stderr
    nested = "[" * 80 + "]" * 80
    refused(write(tmp_path, f"name: {nested}\n"), "name" + "[0]" * 63,
            "nested deeper than 64 levels")


# ------------------------------------------------------------------ encoding and syntax


def test_not_utf8_names_the_byte_offset(tmp_path):
    text = STATE_SPACE.encode() + "name: Müller\n".encode("latin-1")
    offset = len(STATE_SPACE.encode()) + len("name: M")
    refused(write(tmp_path, text), "", rf"not UTF-8: byte 0xfc at offset {offset} "
                                       rf"\(line 5, column 8\)")


def test_utf16_is_named(tmp_path):
    refused(write(tmp_path, STATE_SPACE.encode("utf-16")), "",
            r"not UTF-8 \(it looks like UTF-16\)")


@pytest.mark.parametrize("text, message", [
    ("plant:\n  state_space:\n    A: [[0, 1]\n    B: [[1]]\n", r"line \d+, column \d+"),
    ("name: !!python/object/apply:os.system [echo hi]\n", r"line 1, column 7: could not "
                                                          r"determine a constructor"),
    ("name: " + "1" * 5000 + "\n", r"cannot read a value"),
    ("plant:\n  name: a\x00b\n",
     r"line 2, column 10: character #x0000: (control|special) characters"),
], ids=["syntax", "python-tag", "5000-digit-integer", "nul"])
def test_yaml_errors_give_lines_with_either_loader(tmp_path, loader, text, message):
    refused(write(tmp_path, text), "", rf"not valid YAML.*{message}")


# ---------------------------------------------------------------------- values


@pytest.mark.parametrize("value, at", [(".nan", r"nan at \[1\]\[0\]"),
                                       ("-.inf", r"-inf at \[1\]\[0\]"),
                                       ("1e400", r"'1e400' at \[1\]\[0\]"),
                                       ("1" + "0" * 400,
                                        r"<an integer of about 400 digits> at \[1\]\[0\]")])
def test_non_finite_matrix_entries(tmp_path, value, at):
    text = SECOND_ORDER.format(M="[[1, 0], [0, 1]]", K=f"[[2, -1], [{value}, .inf]]")
    err = refused(write(tmp_path, text), "plant.second_order.K", rf"must be finite, got {at} "
                                                                 rf"\(2 entries")
    assert len(err.problems) == 1


def test_non_finite_in_a_weight_and_a_vector(tmp_path):
    text = (STATE_SPACE + "weights: {Q: [1, .nan], R: 1}\ncontroller: {type: lqr}\n"
            "simulate: {initial: {x: [0, .inf]}, t_end: 1, dt: 0.01}\n")
    err = refused(write(tmp_path, text), "weights.Q", r"must be finite, got nan at \[1\]")
    assert "simulate.initial.x: every entry must be finite, got inf at [1]" in str(err)


def test_absurd_speeds_are_refused_with_the_limit(tmp_path):
    text = SPINDLE.read_text().replace("speeds_rpm: [0, 10000, 30000, 45000]",
                                       "speeds_rpm: [0, 10000, 1.0e12]")
    text = text.replace("  damping: {modal: 0.002}\n",
                        "  damping: {modal: 0.002}\n  speed_rpm: 1.0e12\n")
    err = refused(write(tmp_path, text), "rotor.speed_rpm",
                  r"expected at most 643,050 rpm, got 1e\+12 rpm: a rim speed of 3.11e\+09 "
                  r"m/s at the largest diameter \(59.4 mm\), above the 2000 m/s")
    assert [p.path for p in err.problems] == ["rotor.speed_rpm", "analysis.speeds_rpm[2]"]
    # the shipped speeds (45,000 rpm: 140 m/s) stay accepted
    load(SPINDLE)


@pytest.mark.parametrize("length, message", [("-0.1", r"expected a positive number \[m\], "
                                                      r"got -0.1"),
                                             ("abc", r"expected a number \[m\], got 'abc'")])
def test_bad_shaft_length_is_one_problem(tmp_path, length, message):
    text = (f"rotor:\n  shaft:\n    - {{length: {length}, diameter: 0.03}}\n"
            "  supports: [{at: 0}]\n")
    err = refused(write(tmp_path, text), "rotor.shaft[0].length", message)
    assert len(err.problems) == 1, err
    assert "Tuple should" not in str(err)


def test_an_empty_shaft_is_still_refused(tmp_path):
    refused(write(tmp_path, "rotor:\n  shaft: []\n"), "rotor.shaft", "at least 1 item")


def test_a_billion_elements_is_refused_before_meshing(tmp_path):
    text = "rotor:\n  shaft:\n    - {length: 0.3, diameter: 0.03, elements: 1000000000}\n"
    refused(write(tmp_path, text), "rotor.shaft", r"at most 10,000 elements in all, got "
                                                  r"1,000,000,000")


def test_a_million_bad_names_is_one_problem(tmp_path):
    text = STATE_SPACE + "  inputs: [" + ", ".join(["1"] * 100_000) + "]\n"
    err = refused(write(tmp_path, text), "plant.inputs",
                  r"expected a list of names \(strings\), got 1 at \[0\]")
    assert len(err.problems) == 1


def test_many_bad_items_are_listed_up_to_a_limit(tmp_path):
    sections = ", ".join(["{length: -1, diameter: 0.03}"] * 500)
    err = refused(write(tmp_path, f"rotor:\n  shaft: [{sections}]\n"),
                  "rotor.shaft[0].length", "expected a positive number")
    assert len(err.problems) == 51 and str(err.problems[-1]) == "... and 450 more problems"


@pytest.mark.parametrize("config, modes, dofs", [(SPINDLE, "  modes: 5\n", 5),
                                                 (ROOT / "configs" / "houlston_example2.yaml",
                                                  "  modes: 8\n", 160)],
                         ids=["spindle-dense", "houlston2-arpack"])
def test_more_modes_than_the_model_has(tmp_path, config, modes, dofs):
    text = config.read_text()
    assert modes in text
    path = write(tmp_path, text.replace(modes, "  modes: 500\n"))
    refused(path, "analysis.modes", rf"expected at most {dofs} \(the model's degrees of "
                                    rf"freedom.*got 500", command="model", until="reduce",
            bound=60)


def test_default_modes_fit_a_small_model(tmp_path):
    # analysis without modes: 12, or all of a 5-DOF model's, not an error
    text = SPINDLE.read_text().replace("  modes: 5\n", "")
    cfg = load(write(tmp_path, text))
    assert cfg.analysis.modes is None
    from ambctl.model.modes import campbell
    from ambctl.model.rotor import build_rotor

    sets = campbell(build_rotor(cfg.rotor), [0.0], n_modes=cfg.analysis.modes)
    # 10 roots: 4 real (the rigid modes on negative stiffness) and 3 oscillating pairs
    assert len(sets[0].modes) == 3 and len(sets[0].real_roots) == 4


# --------------------------------------------------------------------- matrix files


@pytest.fixture
def matrices(tmp_path):
    """M, K (3x3) and F in .npy, .npz and .mat files in a folder of their own."""
    folder = tmp_path / "fe"
    folder.mkdir()
    M = np.diag([1.0, 2.0, 3.0])
    K = np.array([[2.0, -1, 0], [-1, 2, -1], [0, -1, 1]]) * 1e3
    F = np.array([[1.0], [0], [0]])
    np.save(folder / "M.npy", M)
    np.save(folder / "K.npy", K)
    np.savez(folder / "model.npz", M=M, K=K, F=F)
    scipy.io.savemat(folder / "model.mat", {"M": M, "K": K, "F": F})
    np.save(folder / "vector.npy", np.ones(3))
    return folder, M, K, F


def _file_plant(M: str, K: str, F: str = "{file: model.npz, key: F}") -> str:
    return f"plant:\n  second_order:\n    M: {M}\n    K: {K}\n    F: {F}\n"


def test_matrices_from_files_relative_to_the_config(matrices, tmp_path):
    folder, M, K, F = matrices
    path = write(folder, _file_plant("{file: M.npy}", "{file: model.mat, key: K}"))
    cfg = load(path)            # the working directory is not the config's folder
    assert np.array_equal(np.array(cfg.plant.second_order.M), M)
    assert np.array_equal(np.array(cfg.plant.second_order.K), K)
    assert np.array_equal(np.array(cfg.plant.second_order.F), F)
    res = CliRunner().invoke(app, ["validate", str(path)])
    assert res.exit_code == 0, res.output
    # --set can swap a file, and a weight or an initial state can come from one
    scipy.io.savemat(folder / "r.mat", {"R": 2.0})         # MATLAB: a 1x1 matrix
    text = _file_plant("{file: M.npy}", "{file: K.npy}") + (
        "weights: {Q: 1, R: {file: r.mat}}\ncontroller: {type: lqr}\n")
    cfg = load(write(folder, text, "w.yaml"), ["plant.second_order.M.file=model.npz",
                                                "plant.second_order.M.key=M"])
    assert cfg.weights.R == ((2.0,),)
    assert np.array_equal(np.array(cfg.plant.second_order.M), M)
    vec = _file_plant("{file: M.npy}", "{file: K.npy}") + (
        "simulate: {initial: {q: {file: vector.npy}}, t_end: 1, dt: 0.01}\n")
    assert load(write(folder, vec, "v.yaml")).simulate.initial.q == (1.0, 1.0, 1.0)


@pytest.mark.parametrize("K, message", [
    ("{file: missing.npy}", r"cannot read missing.npy: no such file \(.*missing.npy\)"),
    ("{file: vector.npy}", r"vector.npy: expected a 2-D array \(a matrix\), got shape \(3,\)"),
    ("{file: model.npz, key: Kx}", r"model.npz has no array 'Kx'; it holds: M, K, F"),
    ("{file: model.mat, key: stiffness}", r"model.mat has no array 'stiffness'; it holds: "),
    ("{file: model.npz}", r"model.npz holds 3 arrays \(M, K, F\): give key"),
    ("{file: K.npy, key: K}", r"K.npy holds one array; key is for .npz and .mat"),
    ("{file: K.txt}", r"expected a .npy, .npz or .mat file, got 'K.txt'"),
    ("{file: K.npy, kye: K}", r"unknown key 'kye' in a file reference"),
    ("{file: pickled.npy}", r"cannot read pickled.npy: .*(allow_pickle|Python objects)"),
    ("{file: broken.mat, key: K}", r"cannot read broken.mat: "),
    ("{file: nan.npy}", r"nan.npy: every entry must be finite, got nan at \[1\]\[2\] "
                        r"\(1 not finite\)"),
    ("{file: complex.npy}", r"nan|complex.npy: expected real numbers, got complex128"),
], ids=["missing", "1-D", "npz-key", "mat-key", "npz-no-key", "npy-key", "suffix",
        "unknown-key", "pickle", "not-a-mat", "nan", "complex"])
def test_matrix_file_problems_name_the_field(matrices, K, message):
    folder = matrices[0]
    np.save(folder / "pickled.npy", np.array([{"K": 1}], dtype=object), allow_pickle=True)
    (folder / "broken.mat").write_bytes(b"not a MATLAB file at all" * 10)
    bad = np.eye(3)
    bad[1, 2] = np.nan
    np.save(folder / "nan.npy", bad)
    np.save(folder / "complex.npy", np.eye(3) * 1j)
    path = write(folder, _file_plant("{file: M.npy}", K))
    refused(path, "plant.second_order.K", message)


def test_a_matrix_file_too_big_is_refused_from_its_header(matrices, monkeypatch):
    folder = matrices[0]
    monkeypatch.setattr(reading, "MAX_ARRAY_VALUES", 5)
    for K in ("{file: K.npy}", "{file: model.npz, key: K}", "{file: model.mat, key: K}"):
        refused(write(folder, _file_plant("[[1]]", K)), "plant.second_order.K",
                r"holds 9 values, more than the 5 accepted")


def test_a_large_plant_from_npy_validates_in_seconds(tmp_path):
    n = 500
    rng = np.random.default_rng(8)
    np.save(tmp_path / "M.npy", np.diag(rng.uniform(0.5, 2.0, n)))
    np.save(tmp_path / "K.npy", 2e6 * np.eye(n) - 1e6 * np.eye(n, k=1) - 1e6 * np.eye(n, k=-1))
    F = np.zeros((n, 2))
    F[10, 0] = F[400, 1] = 1.0
    np.save(tmp_path / "F.npy", F)
    path = write(tmp_path, _file_plant("{file: M.npy}", "{file: K.npy}", "{file: F.npy}"))
    t0 = time.perf_counter()
    res = CliRunner().invoke(app, ["validate", str(path)])
    assert res.exit_code == 0, res.output
    assert time.perf_counter() - t0 < 30


def test_big_yaml_matrix_loads_with_libyaml_and_keeps_line_numbers(tmp_path):
    if reading.LOADER is reading._PureLoader:
        pytest.skip("PyYAML without libyaml")
    rows = "\n".join("      - [" + ", ".join(f"{v:.6e}" for v in r) + "]"
                     for r in np.random.default_rng(1).standard_normal((200, 200)))
    text = f"plant:\n  state_space:\n    A:\n{rows}\n    B: {{file: B.npy}}\n"
    np.save(tmp_path / "B.npy", np.ones((200, 1)))
    t0 = time.perf_counter()
    data = reading.parse_yaml(text)
    assert time.perf_counter() - t0 < BOUND
    assert len(data["plant"]["state_space"]["A"]) == 200
    bad = text.replace("]\n    B:", "\n    B:", 1)
    with pytest.raises(ConfigError, match=r"not valid YAML at line 20[0-9], column \d+"):
        reading.parse_yaml(bad)
    assert yaml.__with_libyaml__


@pytest.mark.parametrize("elements, planar, dofs", [(600, False, 2404), (1000, True, 2002)])
def test_a_mesh_the_dense_stages_cannot_finish_is_refused(tmp_path, elements, planar, dofs):
    # a user's 5400-element rotor passed validate, then took minutes or crashed in the
    # dense full-model stages (measured: 130 s at 1600 DOFs); refused at once instead
    text = (f"rotor:\n  planar: {str(planar).lower()}\n  shaft:\n"
            f"    - {{length: 1.0, diameter: 0.03, elements: {elements}}}\n"
            "  supports: [{at: 0}, {at: 1.0}]\n")
    refused(write(tmp_path, text), "rotor.shaft",
            rf"expected a mesh of at most 2,000 DOFs, got {elements:,} elements "
            rf"\({dofs:,} DOFs\)", command="model")


def test_the_largest_mesh_accepted_validates(tmp_path):
    # 499 elements, 4 DOF per node: 2000 DOFs, the limit itself
    text = ("rotor:\n  shaft:\n    - {length: 0.998, diameter: 0.03, elements: 499}\n"
            "  supports: [{at: 0}, {at: 0.998}]\n")
    load(write(tmp_path, text))


@pytest.mark.parametrize("written, hint", [
    ("0.4 mm", r"expected a number \[m\], got '0.4 mm' \(write the number in \[m\] without "
               r"a unit: '0.4 mm' is 0.0004\)"),
    ("20 m", r"'20 m' is 20\)"),
    ("3 inch", r"expected a number \[m\], got '3 inch' \(write the number in \[m\] without "
               r"a unit\)$")])
def test_a_number_written_with_its_unit_gets_the_si_value(tmp_path, written, hint):
    # a new user wrote the air gap as '0.4 mm': the message names the unit [m] and the
    # number to write (0.4e-3), or only the unit for a unit that is not a prefix of it
    text = (f"rotor:\n  shaft:\n    - {{length: '{written}', diameter: 0.03}}\n"
            "  supports: [{at: 0}]\n")
    err = refused(write(tmp_path, text), "rotor.shaft[0].length", hint)
    assert len(err.problems) == 1, err
