"""Atomic writes: the final name only ever holds a complete file; temporaries are cleaned up."""

from __future__ import annotations

import os

import pytest

from tegap.io.atomic import atomic_open, atomic_write_bytes, atomic_write_text


def _leftovers(d):
    return [p.name for p in d.iterdir() if ".tmp-" in p.name]


def test_text_and_bytes_round_trip(tmp_path):
    p = tmp_path / "a.txt"
    atomic_write_text(p, "héllo\nworld\r\n")
    assert p.read_bytes() == "héllo\nworld\r\n".encode()
    atomic_write_bytes(p, b"\x00\x01")
    assert p.read_bytes() == b"\x00\x01"
    assert _leftovers(tmp_path) == []


def test_error_keeps_old_file_and_removes_temp(tmp_path):
    p = tmp_path / "a.txt"
    atomic_write_text(p, "old complete content")
    with pytest.raises(RuntimeError), atomic_open(p, "w") as fh:
        fh.write("half-writ")
        assert p.read_text() == "old complete content"  # not visible before the rename
        raise RuntimeError("killed")
    assert p.read_text() == "old complete content"
    assert _leftovers(tmp_path) == []


def test_new_file_not_created_on_error(tmp_path):
    p = tmp_path / "new.bin"
    with pytest.raises(ValueError), atomic_open(p, "wb") as fh:
        fh.write(b"x")
        raise ValueError
    assert not p.exists()
    assert _leftovers(tmp_path) == []


def test_temp_in_same_directory(tmp_path):
    p = tmp_path / "b.txt"
    with atomic_open(p) as fh:
        names = os.listdir(tmp_path)
        assert len(names) == 1 and names[0].startswith(".b.txt.tmp-")
        fh.write("x")
    assert os.listdir(tmp_path) == ["b.txt"]


@pytest.mark.parametrize("mode", ["a", "r", "x", "w+"])
def test_rejects_partial_modes(tmp_path, mode):
    with pytest.raises(ValueError), atomic_open(tmp_path / "c", mode):
        pass
