"""Faults in sweeps: a sweep deletes only what it wrote, and no worker process outlives it."""

import json
import textwrap
from pathlib import Path

import pytest
from helpers import invoke, urvel
from processes import alive, children, hidden_entries, wait_for

from urvel.analysis.study import load_study
from urvel.sweeps.variants import plan_sweep, run_sweep

TINY = """
name: tiny
robot: {model: ur3e, joint_velocity_limit: 0.7}
simulation: {dt: 0.002, duration: 0.4, initial: [0, -pi/2, pi/2, -pi/2, -pi/2, 0]}
targets:
  t1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}
"""
LONG = ("--set", "simulation.duration=10000.0")  # 5 million steps: it runs until it is stopped


@pytest.fixture
def tiny(tmp_path) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(textwrap.dedent(TINY))
    return path


def sweep(tiny: Path, out: Path, values: str, axis: str = "lambda") -> bool:
    """Run a sweep in this process, without the report (its figures take seconds)."""
    return run_sweep(plan_sweep(axis, tiny, values), out, jobs=1, progress=False)


def variants(out: Path) -> list[str]:
    return sorted(p.name for p in out.iterdir() if "=" in p.name)


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_sweep_removes_only_its_own_stale_variants(tiny, tmp_path):
    """Re-run with other values, a λ sweep removes its earlier variants, but keeps a run the user wrote
    into its folder (lambda=0.3/, which looks like a variant) and the user's other files."""
    out = tmp_path / "sw"
    assert sweep(tiny, out, "0,0.1") is False
    r = invoke("run", str(tiny), "--set", "controller.lambda=0.3", "--out", str(out / "lambda=0.3"),
               "--no-mcap", "--no-rrd", "-q", cwd=tmp_path)  # fmt: skip
    assert r.exit_code == 0, r.output
    users = (out / "lambda=0.3" / "summary.json").read_bytes()
    (out / "notes.txt").write_text("mine")
    assert sweep(tiny, out, "0.05") is False
    assert variants(out) == ["lambda=0.05", "lambda=0.3"]
    assert (out / "lambda=0.3" / "summary.json").read_bytes() == users
    assert (out / "notes.txt").read_text() == "mine"
    assert [r.label for r in load_study(out).runs] == ["lambda=0.05", "lambda=0.3"]
    assert hidden_entries(out) == [".urvel-sweep.json"] and hidden_entries(tmp_path) == []


def test_a_sweep_of_another_axis_is_refused_and_the_first_one_stays(tiny, tmp_path):
    """A weights sweep into a λ sweep's folder: exit 1 with one line; every file of the λ sweep is
    unchanged, and `urvel report` still reads the folder."""
    out = tmp_path / "sw"
    assert sweep(tiny, out, "0,0.1") is False
    before = snapshot(out)
    r = invoke(
        "sweep", "weights", str(tiny), "--values", "1:1", "--no-record", "--out", str(out), cwd=tmp_path
    )
    assert r.exit_code == 1
    assert r.output == f"error: {out}: holds a sweep of lambda: a sweep of weights needs another --out\n"
    assert snapshot(out) == before and hidden_entries(tmp_path) == []
    r = invoke("report", str(out), cwd=tmp_path)
    assert r.exit_code == 0, r.output
    assert variants(out) == ["lambda=0", "lambda=0.1"]


def start_parallel_sweep(tiny: Path, out: Path):
    """A 2-process sweep whose two workers are both writing their variant; returns it and its workers."""
    proc = urvel("sweep", "lambda", str(tiny), "--values", "0,0.05", "--jobs", "2", "--no-record", "-q",
                 *LONG, "--out", str(out), cwd=tiny.parent)  # fmt: skip

    def both_writing() -> bool:
        return proc.poll() is not None or (
            out.is_dir() and len([p for p in out.iterdir() if ".urvel-tmp-" in p.name]) == 2
        )

    wait_for(both_writing, what="both workers to write")
    assert proc.poll() is None, proc.stderr.read()
    workers = [p for p in children(proc.pid) if b"spawn_main" in Path(f"/proc/{p}/cmdline").read_bytes()]
    assert len(workers) == 2
    return proc, workers


def test_sigterm_to_a_parallel_sweep_stops_its_workers_and_leaves_whole_variants(tiny, tmp_path):
    """SIGTERM to a 2-process sweep: exit 143; the parent passes it on and waits, so no worker is left
    when it exits, and each variant folder is a whole run (complete false), with no temp folder left."""
    out = tmp_path / "sw"
    proc, workers = start_parallel_sweep(tiny, out)
    pending = list(children(proc.pid))
    proc.terminate()
    assert proc.wait(timeout=120) == 143, proc.stderr.read()
    assert not [w for w in workers if alive(w)]
    wait_for(lambda: not any(alive(p) for p in pending), timeout_s=10, what="the resource tracker to exit")
    assert variants(out) == ["lambda=0", "lambda=0.05"]
    for name in variants(out):
        assert sorted(p.name for p in (out / name).iterdir()) == [
            "scenario.yaml",
            "series.npz",
            "summary.json",
        ]
        assert json.loads((out / name / "summary.json").read_text())["complete"] is False
    assert hidden_entries(out) == [".urvel-sweep.json"] and hidden_entries(tmp_path) == []


def test_kill_9_to_a_sweep_takes_its_workers_and_the_next_sweep_cleans_up(tiny, tmp_path):
    """kill -9 to the parent of a 2-process sweep: its workers are gone within 5 s (none runs on,
    re-parented); the next sweep into the folder removes their temp folders and lock files."""
    out = tmp_path / "sw"
    proc, workers = start_parallel_sweep(tiny, out)
    proc.kill()
    proc.wait(timeout=60)
    wait_for(lambda: not any(alive(w) for w in workers), timeout_s=5, what="the workers to die")
    assert [n for n in hidden_entries(out) if ".urvel-tmp-" in n]
    assert sweep(tiny, out, "0,0.05") is False
    assert hidden_entries(out) == [".urvel-sweep.json"] and hidden_entries(tmp_path) == []
    assert variants(out) == ["lambda=0", "lambda=0.05"]
