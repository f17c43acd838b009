"""history.csv: header, full precision, complete file after every row, resume trimming."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tegap.io.history import HistoryWriter, format_float, read_history
from tegap.results import GAP_COLUMNS, UNIFORM_COLUMNS


def test_header_only_file_exists_at_creation(tmp_path):
    p = tmp_path / "history.csv"
    HistoryWriter(p, UNIFORM_COLUMNS)
    assert p.read_text() == ",".join(UNIFORM_COLUMNS) + "\n"
    h = read_history(p)
    assert list(h) == list(UNIFORM_COLUMNS)
    assert all(v.size == 0 for v in h.values())


def test_full_precision_round_trip(tmp_path, rng):
    p = tmp_path / "history.csv"
    cols = (*GAP_COLUMNS, "extra")
    w = HistoryWriter(p, cols)
    data = rng.standard_normal((7, len(cols))) * 10.0 ** rng.integers(-300, 300, (7, len(cols)))
    for row in data:
        w.append({c: np.float64(x) for c, x in zip(cols, row)})
        # the visible file is always a complete CSV with every row so far
        assert read_history(p)["t"].size == len(w)
    h = read_history(p)
    assert list(h) == list(cols)
    for j, c in enumerate(cols):
        np.testing.assert_array_equal(h[c], data[:, j])  # bit-exact


def test_missing_and_nonfinite_values(tmp_path):
    p = tmp_path / "h.csv"
    w = HistoryWriter(p, ("t", "a", "b"))
    w.append({"t": 0.0, "a": math.inf, "ignored": 3.0})
    w.append({"t": 1.0, "a": -math.inf, "b": math.nan})
    h = read_history(p)
    assert h["a"][0] == math.inf and h["a"][1] == -math.inf
    assert np.isnan(h["b"]).all()
    assert "ignored" not in p.read_text()


def test_format_float_repr():
    assert format_float(0.1) == "0.1"
    assert float(format_float(np.float64(1 / 3))) == 1 / 3
    assert format_float(np.nan) == "nan"


def test_resume_drops_rows_at_or_after_restart(tmp_path):
    p = tmp_path / "h.csv"
    w = HistoryWriter(p, ("t", "x"))
    for t in (0.0, 1.0, 2.0, 3.0):
        w.append({"t": t, "x": 10 * t})
    w2 = HistoryWriter(p, ("t", "x"), resume=True)
    assert len(w2) == 4
    w2.append({"t": 2.0, "x": -1.0})
    h = read_history(p)
    np.testing.assert_array_equal(h["t"], [0.0, 1.0, 2.0])
    np.testing.assert_array_equal(h["x"], [0.0, 10.0, -1.0])


def test_no_resume_starts_fresh(tmp_path):
    p = tmp_path / "h.csv"
    HistoryWriter(p, ("t",)).append({"t": 1.0})
    HistoryWriter(p, ("t",))
    assert read_history(p)["t"].size == 0


def test_duplicate_columns_rejected(tmp_path):
    with pytest.raises(ValueError):
        HistoryWriter(tmp_path / "h.csv", ("t", "t"))
