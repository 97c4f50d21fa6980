"""Run folders are complete or absent: temp names, writer switches, and Ctrl-C mid-run."""

import json
import signal
import time

import numpy as np
from helpers import rerun_cli, urvel
from rosbags.highlevel import AnyReader

from urvel.cli import default_scenario


def test_writer_switches_skip_each_file(tmp_path):
    """--no-mcap and --no-rrd each skip exactly their file; no temp file is left behind."""
    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(
        "name: tiny\nsimulation: {duration: 0.5}\ntargets: {t1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}}\n"
    )
    for flags, present, absent in (("--no-mcap", "run.rrd", "run.mcap"), ("--no-rrd", "run.mcap", "run.rrd")):
        out = tmp_path / flags
        proc = urvel("run", str(scenario), "--out", str(out), flags, "-q", cwd=tmp_path)
        assert proc.wait(timeout=120) == 0, proc.stderr.read()
        assert (out / present).is_file() and not (out / absent).exists()
        assert (out / "summary.json").is_file() and (out / "scenario.yaml").is_file()
        assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_sigint_mid_run_leaves_valid_files_and_an_incomplete_summary(tmp_path):
    """Ctrl-C during a long run: exit 130, valid MCAP and .rrd, summary.json with complete = false."""
    out = tmp_path / "run"
    proc = urvel(
        "run", str(default_scenario()), "--out", str(out), "--set", "simulation.duration=2000.0", cwd=tmp_path
    )
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob(".run.urvel-tmp-*/.run.mcap.partial")) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.5)  # some chunks in
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=120) == 130, proc.stderr.read()
    assert "interrupted" in proc.stderr.read()

    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False
    assert 0 < summary["steps"] < summary["steps_planned"] == 1_000_000
    assert sorted(p.name for p in out.iterdir()) == [
        "run.mcap",
        "run.rrd",
        "scenario.yaml",
        "series.npz",
        "summary.json",
    ]

    assert rerun_cli("rrd", "verify", str(out / "run.rrd"), home=tmp_path).returncode == 0
    assert rerun_cli("mcap", "check", str(out / "run.mcap"), home=tmp_path).returncode == 0
    with AnyReader([out / "run.mcap"]) as reader:
        joint_states = [c for c in reader.connections if c.topic == "/joint_states"]
        stamps = [t for _, t, _ in reader.messages(connections=joint_states)]
    assert len(stamps) == summary["steps"]
    dt_ns = round(summary["dt_s"] * 1e9)
    assert np.array_equal(np.diff(stamps), np.full(len(stamps) - 1, dt_ns))
