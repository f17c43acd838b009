"""Checkpoints: exact round trip of state, derivative and metadata; atomic."""

from __future__ import annotations

import numpy as np

from tegap.io.checkpoint import read_checkpoint, write_checkpoint


def test_round_trip(tmp_path, rng):
    p = tmp_path / "checkpoint.npz"
    y, yp = rng.standard_normal(50), rng.standard_normal(50)
    write_checkpoint(p, np.float64(1.25), y, yp, {"index": np.int64(3), "case": "x", "bad": np.nan})
    c = read_checkpoint(p)
    assert c.t == 1.25
    np.testing.assert_array_equal(c.y, y)
    np.testing.assert_array_equal(c.yp, yp)
    assert c.meta == {"index": 3, "case": "x", "bad": None}
    t, y2, yp2, meta = c  # unpackable
    assert t == c["t"] == c[0] and c["meta"] is meta
    np.testing.assert_array_equal(c["yp"], yp)
    assert [q.name for q in tmp_path.iterdir()] == ["checkpoint.npz"]


def test_without_yp_and_overwrite(tmp_path):
    p = tmp_path / "c.npz"
    write_checkpoint(p, 0.0, np.ones(3), None, {})
    write_checkpoint(p, 2.0, np.zeros(4))
    c = read_checkpoint(p)
    assert c.t == 2.0 and c.yp is None and c.y.shape == (4,) and c.meta == {}
