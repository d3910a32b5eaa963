"""``report_scenarios.csv_numbers`` writes what the csv module wrote before it (the
rows of ``f"{x:.10g}"`` strings through ``csv.writer`` with ``\\n`` line ends, the
previous implementation of the response and scenario CSVs): compared as text, exactly,
on numbers over the whole double range and the special values."""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest

from ambctl.report_scenarios import csv_numbers


def _csv_module(data) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    for row in data:
        writer.writerow([f"{x:.10g}" for x in row])
    return buf.getvalue()


def test_same_text_as_the_csv_module():
    rng = np.random.default_rng(11)
    data = rng.standard_normal((300, 7)) * 10.0 ** rng.integers(-300, 300, (300, 7))
    data[0] = [np.nan, np.inf, -np.inf, -0.0, 0.0, 1e-320, 123456789012.0]
    data[1] = [1.0, 0.1, 1 / 3, 2.5, -7, 1e16, 5e-324]
    text = csv_numbers(data)
    assert text == _csv_module(data)
    assert text.splitlines()[0] == "nan,inf,-inf,-0,0,9.999888672e-321,1.23456789e+11"
    assert text.count("\n") == 300


def test_one_column_and_no_rows():
    assert csv_numbers(np.array([[1.5], [2.0]])) == "1.5\n2\n"
    assert csv_numbers(np.zeros((0, 3))) == ""


def test_rejects_a_vector():
    with pytest.raises(ValueError, match="2-D"):
        csv_numbers(np.arange(3.0))
