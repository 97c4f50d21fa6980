"""Atomic writes (urvel.atomic): a file appears whole under its final name, or not at all."""

from __future__ import annotations

import pytest

from urvel.atomic import temp_path, write_bytes_atomic, write_text_atomic


def test_write_replaces_the_old_file_and_leaves_no_temp(tmp_path):
    """A second write replaces the first file whole, and no temp file is left beside it."""
    path = tmp_path / "report.md"
    write_text_atomic(path, "old\n" * 1000)
    write_text_atomic(path, "new ✓\n")
    assert path.read_text(encoding="utf-8") == "new ✓\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.md"]


def test_failed_rename_leaves_the_old_file_and_no_temp(tmp_path):
    """A write whose rename fails (the final name is a folder) keeps what was there and drops its temp."""
    path = tmp_path / "sweep.csv"
    path.mkdir()
    (path / "keep").write_text("x")
    with pytest.raises(OSError):
        write_bytes_atomic(path, b"a,b\n")
    assert (path / "keep").read_text() == "x"
    assert not temp_path(path).exists()


def test_temp_name_is_hidden_beside_the_final_one(tmp_path):
    """The temp name is in the same folder (the rename never crosses file systems) and hidden."""
    tmp = temp_path(tmp_path / "summary.json")
    assert tmp.parent == tmp_path and tmp.name.startswith(".") and tmp.name != "summary.json"
