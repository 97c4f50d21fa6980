"""Signals and concurrent runs: each leaves the old complete run or a valid new one, and nothing of
urvel's own (lock files, temp folders) once the next run has had the folder."""

import json
import os
import signal
import time
from pathlib import Path

import pytest
from helpers import invoke, urvel
from processes import (
    RUN_FILES,
    TINY_RUN,
    hidden_entries,
    mcap_joint_states,
    rrd_verified,
    wait_for,
)

from urvel.plan import build_plan
from urvel.runs.runner import Outputs, run_plans
from urvel.scenario import validate

LONG = ("--set", "simulation.duration=2000.0")  # a million steps: it runs until it is stopped
QUICK = ("--no-mcap", "--no-rrd", "-q")


@pytest.fixture
def tiny(tmp_path) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY_RUN)
    return path


def start_long(tiny: Path, out: Path, *flags: str):
    """A recorded run that is some chunks into writing its temp folder."""
    proc = urvel("run", str(tiny), "--out", str(out), *LONG, "-q", *flags, cwd=tiny.parent)
    partial = out.parent / f".{out.name}.urvel-tmp-{proc.pid}" / ".run.mcap.partial"
    wait_for(lambda: partial.exists() or proc.poll() is not None, what="the run to start")
    assert proc.poll() is None, proc.stderr.read()
    time.sleep(0.3)  # some chunks in
    return proc


def valid_run(out: Path, home: Path) -> dict:
    """The folder holds a whole run: every file, a verified .rrd, an MCAP with one message per step."""
    assert sorted(os.listdir(out)) == RUN_FILES
    summary = json.loads((out / "summary.json").read_text())
    assert rrd_verified(out / "run.rrd", home)
    assert mcap_joint_states(out / "run.mcap", home) == summary["steps"]
    return summary


def test_a_second_run_into_a_busy_folder_is_refused_and_the_first_stays_whole(tiny, tmp_path):
    """While a run writes a folder, a second urvel on it exits 1 with one line naming the first's pid;
    the first goes on undisturbed and its files are complete and valid."""
    out = tmp_path / "run"
    first = start_long(tiny, out)
    second = urvel("run", str(tiny), "--out", str(out), *QUICK, cwd=tmp_path)
    assert second.wait(timeout=120) == 1
    assert second.stderr.read() == f"error: {out}: in use by urvel process {first.pid}\n"
    assert first.poll() is None
    first.send_signal(signal.SIGINT)
    assert first.wait(timeout=120) == 130, first.stderr.read()
    summary = valid_run(out, tmp_path / "home")
    assert summary["complete"] is False and summary["steps"] > 0
    assert hidden_entries(tmp_path) == []


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_sigterm_and_sighup_stop_a_run_like_ctrl_c(tiny, tmp_path, signum):
    """SIGTERM / SIGHUP mid-run: exit 143 / 129, valid MCAP and .rrd, complete false, and the message
    gives the summary's step count; no lock file or temp folder is left."""
    out = tmp_path / "run"
    proc = start_long(tiny, out)
    proc.send_signal(signum)
    assert proc.wait(timeout=120) == 128 + signum
    summary = valid_run(out, tmp_path / "home")
    steps, planned = summary["steps"], summary["steps_planned"]
    assert summary["complete"] is False and 0 < steps < planned
    assert proc.stderr.read() == f"interrupted after {steps} of {planned} steps\n"
    assert hidden_entries(tmp_path) == []


def test_after_kill_9_the_old_run_stays_and_the_next_run_removes_the_leftovers(tiny, tmp_path):
    """kill -9 mid-run leaves the old run whole beside a temp folder and a lock file; the next run into
    the folder (which gets the lock: the kernel dropped it) removes them."""
    out = tmp_path / "run"
    assert invoke("run", str(tiny), "--out", str(out), *QUICK, cwd=tmp_path).exit_code == 0
    old = (out / "summary.json").read_bytes()
    proc = start_long(tiny, out)
    proc.kill()
    proc.wait(timeout=60)
    assert (out / "summary.json").read_bytes() == old
    assert hidden_entries(tmp_path) == [".run.urvel-lock", f".run.urvel-tmp-{proc.pid}"]
    r = invoke("run", str(tiny), "--out", str(out), *QUICK, cwd=tmp_path)
    assert r.exit_code == 0, r.output
    assert hidden_entries(tmp_path) == []


@pytest.mark.parametrize(
    "signum, loaded",
    # numba is no marker: with the lazy imports it loads just before a tiny run ends, too late to test.
    [
        (signal.SIGINT, "_multiarray_umath"),
        (signal.SIGINT, "pinocchio_pywrap"),
        (signal.SIGTERM, "pinocchio_pywrap"),
    ],
    ids=["SIGINT-numpy", "SIGINT-pinocchio", "SIGTERM-pinocchio"],
)
def test_a_stop_during_start_up_is_one_line_and_writes_nothing(tiny, tmp_path, signum, loaded):
    """A signal while urvel starts (once it has loaded numpy or pinocchio: its imports, before the
    run): exit 128+N, the one line `interrupted`, no traceback, nothing written."""
    proc = urvel("run", str(tiny), "--out", str(tmp_path / "run"), cwd=tmp_path)
    maps = Path(f"/proc/{proc.pid}/maps")
    wait_for(lambda: proc.poll() is not None or loaded in maps.read_text(), what=f"{loaded} to load")
    proc.send_signal(signum)
    assert proc.wait(timeout=60) == 128 + signum
    assert proc.stderr.read() == "interrupted\n"
    assert sorted(os.listdir(tmp_path)) == ["tiny.yaml"]


@pytest.mark.parametrize("at_chunk, complete", [(3, True), (1, False)], ids=["last", "first"])
def test_the_summary_agrees_with_the_steps_run_whenever_the_stop_comes(tiny, tmp_path, at_chunk, complete):
    """SIGINT on the last of 3 chunks gives a complete run (every step ran); on the first, complete
    false with the 1000 steps written."""
    plan = build_plan(validate({**_yaml(tiny), "simulation": {"dt": 0.002, "duration": 6.0}}, str(tiny)))
    assert plan.n_steps == 3000
    seen = []

    def on_chunk(n: int) -> None:
        seen.append(n)
        if len(seen) == at_chunk:
            os.kill(os.getpid(), signal.SIGINT)

    (result,) = run_plans([plan], [tmp_path / "run"], Outputs(mcap=False, rrd=False), on_chunk=on_chunk)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["complete"] is complete and result.interrupted is not complete
    assert summary["steps"] == sum(seen) == (3000 if complete else 1000)


def _yaml(path: Path) -> dict:
    import yaml

    return yaml.safe_load(path.read_text())
