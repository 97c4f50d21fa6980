"""Faults in a run folder's I/O: a full disk, a writer switched off, a folder that is not urvel's."""

import os

import pytest
from helpers import invoke, urvel
from processes import TINY_RUN, file_size_limit, hidden_entries

QUICK = ("--no-mcap", "--no-rrd", "-q")


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY_RUN)
    return path


def test_a_run_with_a_writer_off_replaces_the_whole_old_run(tiny, tmp_path):
    """--no-mcap over a folder holding a full run: the folder then holds the new run's files only."""
    out = tmp_path / "run"
    assert invoke("run", str(tiny), "--out", str(out), "-q", cwd=tmp_path).exit_code == 0
    assert (out / "run.mcap").is_file()
    r = invoke("run", str(tiny), "--out", str(out), "--no-mcap", "-q", "--set", "controller.lambda=0.2",
               cwd=tmp_path)  # fmt: skip
    assert r.exit_code == 0, r.output
    assert sorted(os.listdir(out)) == ["run.rrd", "scenario.yaml", "series.npz", "summary.json"]
    assert "lambda: 0.2" in (out / "scenario.yaml").read_text()
    assert hidden_entries(tmp_path) == []


def test_a_folder_that_is_not_a_run_folder_is_refused_and_left_alone(tiny, tmp_path):
    """--out on a folder holding other files (here beside a summary.json): exit 1, one line, untouched."""
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "summary.json").write_text("{}")
    r = invoke("run", str(tiny), "--out", str(out), *QUICK, cwd=tmp_path)
    assert r.exit_code == 1
    assert r.output == f"error: {out}: not a urvel run folder (it holds notes.txt): choose another --out\n"
    assert sorted(os.listdir(out)) == ["notes.txt", "summary.json"]
    assert (out / "summary.json").read_text() == "{}" and hidden_entries(tmp_path) == []


@pytest.mark.parametrize("off", ["--no-rrd", "--no-mcap"], ids=["mcap", "rrd"])
def test_a_full_disk_is_one_line_exit_1_and_leaves_the_old_run(tiny, tmp_path, off):
    """A write of run.mcap (or run.rrd) that fails as on a full disk (a 400 kB file size limit): exit 1,
    one line, no partial file or temp folder, and the old run is still there whole."""
    out = tmp_path / "run"
    assert invoke("run", str(tiny), "--out", str(out), *QUICK, cwd=tmp_path).exit_code == 0
    old = (out / "summary.json").read_bytes()
    proc = urvel("run", str(tiny), "--out", str(out), off, "-q", "--set", "simulation.duration=30.0",
                 cwd=tmp_path, preexec_fn=file_size_limit(400_000))  # fmt: skip
    assert proc.wait(timeout=120) == 1
    assert proc.stderr.read() == f"error: {out}: write failed: File too large\n"
    assert sorted(os.listdir(out)) == ["scenario.yaml", "series.npz", "summary.json"]
    assert (out / "summary.json").read_bytes() == old
    assert hidden_entries(tmp_path) == []
