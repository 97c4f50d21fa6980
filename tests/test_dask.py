"""Sweeps on a real Dask cluster (`dask scheduler` + `dask worker` on 127.0.0.1): the same values as in
this process, through a worker's death, an interrupt and --resume; refusals are one line."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest
from helpers import invoke, urvel
from processes import alive, wait_for

from urvel.analysis.study import load_study
from urvel.analysis.table import csv_text
from urvel.sweeps.variants import plan_sweep, run_sweep

ROOT = Path(__file__).resolve().parents[1]
DASK = Path(sys.executable).with_name("dask")
# 8 λ variants of 10 000 steps, cut into batches of 3, 3 and 2 (0.1 s each, estimated; urvel.sweeps.batches)
SCENARIO = """
name: dasky
robot: {model: ur3e, joint_velocity_limit: 0.7}
simulation: {dt: 0.002, duration: 20.0, initial: [0, -pi/2, pi/2, -pi/2, -pi/2, 0]}
targets:
  t1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}
singular:
  s2: [pi/3, 0, 0, -pi/2, 0, 0]
schedule:
  - {at: 0.0, target: t1}
  - {at: 10.0, target: s2}
"""
VALUES = ",".join(str(k / 100) for k in range(8))
ENV = {**os.environ, "URVEL_MIN_BATCH_S": "0.1"}  # several batches from a sweep of a few seconds


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """A `dask scheduler` and its `dask worker`s (each with its nanny), as separate processes."""

    def __init__(self, workers: int, tmp: Path, pythonpath: Path = ROOT):
        self.address = f"tcp://127.0.0.1:{free_port()}"
        self.tmp = tmp  # the workers' TMPDIR: where a worker builds the run folders it sends back
        self.env = {**os.environ, "PYTHONPATH": str(pythonpath), "TMPDIR": str(tmp)}
        quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": self.env}
        port = self.address.rsplit(":", 1)[1]
        self.procs = [subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", port,
                                        "--no-dashboard"], **quiet)]  # fmt: skip
        for _ in range(workers):
            self.procs.append(subprocess.Popen([str(DASK), "worker", self.address, "--nthreads", "1",
                                                "--host", "127.0.0.1", "--no-dashboard"], **quiet))  # fmt: skip
        from distributed import Client

        client = Client(self.address, timeout=60, set_as_default=False)
        try:
            client.wait_for_workers(workers, timeout=60)
        finally:
            client.close()

    def stop(self) -> None:
        for p in reversed(
            self.procs
        ):  # by pid: the workers (their nannies take their children), then the scheduler
            p.send_signal(signal.SIGTERM)
        for p in self.procs:
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = Cluster(2, tmp_path_factory.mktemp("worker-tmp"))
    yield c
    c.stop()


@pytest.fixture(scope="module")
def scenario(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("scenario") / "dasky.yaml"
    path.write_text(textwrap.dedent(SCENARIO))
    return path


@pytest.fixture(scope="module")
def reference(scenario, tmp_path_factory) -> Path:
    """The sweep run in this process (--jobs 1), report and figures included."""
    out = tmp_path_factory.mktemp("reference") / "sw"
    r = invoke("sweep", "lambda", str(scenario), "--values", VALUES, "--no-record", "-q", "--jobs", "1",
               "--out", str(out), cwd=out.parent)  # fmt: skip
    assert r.exit_code == 0, r.output
    return out


def on_cluster(scenario: Path, out: Path, address: str, *extra: str) -> subprocess.Popen:
    return urvel("sweep", "lambda", str(scenario), "--values", VALUES, "--no-record", "-q", "--out", str(out),
                 "--scheduler", address, *extra, cwd=out.parent, env=ENV)  # fmt: skip


def outputs(folder: Path) -> dict[str, bytes]:
    """sweep.csv, report.md and every figure, as bytes."""
    files = [folder / "sweep.csv", folder / "report.md", *sorted((folder / "figures").glob("*.png"))]
    return {str(p.relative_to(folder)): p.read_bytes() for p in files}


def sweep_csv(folder: Path) -> str:
    """sweep.csv as `urvel report` writes it from the folder (without the figures, which take seconds)."""
    return csv_text(load_study(folder))


def test_a_sweep_on_the_cluster_equals_the_in_process_sweep(
    cluster, scenario, reference, tmp_path, monkeypatch
):
    """Three batches on two `dask worker`s, their files sent back: sweep.csv is the in-process one, byte
    for byte, and every variant's series.npz too."""
    monkeypatch.setenv("URVEL_MIN_BATCH_S", ENV["URVEL_MIN_BATCH_S"])
    out = tmp_path / "sw"
    sweep = plan_sweep("lambda", scenario, VALUES)
    assert run_sweep(sweep, out, progress=False, scheduler=cluster.address) is False
    assert sweep_csv(out) == (reference / "sweep.csv").read_text()
    assert len(sweep_csv(out).splitlines()) == 9
    for v in sweep.variants:
        assert (out / v.label / "series.npz").read_bytes() == (
            reference / v.label / "series.npz"
        ).read_bytes()


def test_a_worker_killed_mid_sweep_changes_no_result(cluster, scenario, reference, tmp_path, monkeypatch):
    """kill -9 of a worker while it steps a batch: Dask runs the batch again, the sweep completes, and its
    sweep.csv equals the in-process one."""
    monkeypatch.setenv("URVEL_MIN_BATCH_S", ENV["URVEL_MIN_BATCH_S"])
    out, killed = tmp_path / "sw", []

    def kill_a_stepping_worker() -> None:
        deadline = time.monotonic() + 120
        while not killed and time.monotonic() < deadline:
            for run in cluster.tmp.glob("urvel-batch-*/.*.urvel-tmp-*"):
                pid = int(run.name.rsplit("-", 1)[1])
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
                break
            time.sleep(0.02)

    killer = threading.Thread(target=kill_a_stepping_worker)
    killer.start()
    try:
        assert (
            run_sweep(plan_sweep("lambda", scenario, VALUES), out, progress=False, scheduler=cluster.address)
            is False
        )
    finally:
        killed.append(0)  # stops the thread if it found none
        killer.join()
    assert killed[0] != 0, "the sweep ended before a worker was seen stepping"
    wait_for(lambda: not alive(killed[0]), timeout_s=10, what="the worker to die")
    assert sweep_csv(out) == (reference / "sweep.csv").read_text()


def test_interrupt_then_resume_gives_the_uninterrupted_outputs(cluster, scenario, reference, tmp_path):
    """Ctrl-C after the first of 3 batches: exit 130, a valid sweep.csv of what finished; --resume (on the
    cluster) skips exactly the finished variants and ends with the uninterrupted bytes."""
    out = tmp_path / "sw"
    proc = urvel("sweep", "lambda", str(scenario), "--values", VALUES, "--no-record", "-q", "--jobs", "1",
                 "--out", str(out), cwd=tmp_path, env=ENV)  # fmt: skip
    wait_for(lambda: (out / "sweep.csv").is_file() or proc.poll() is not None, what="the first batch")
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=120) == 130, "the sweep ended before the interrupt"
    rows = (out / "sweep.csv").read_text().splitlines()
    done = json.loads((out / ".urvel-sweep.json").read_text())["done"]
    assert 0 < len(done) < 8 and len(rows) - 1 >= len(done)
    resumed = on_cluster(scenario, out, cluster.address, "--resume")
    assert resumed.wait(timeout=300) == 0
    assert f"skipped {len(done)} finished variant(s), running {8 - len(done)}" in resumed.stderr.read()
    assert outputs(out) == outputs(reference)


def test_resume_of_other_arguments_is_bad_input(scenario, reference, tmp_path):
    """--resume with other values than the folder's sweep: exit 2, one line naming --resume, nothing changed."""
    out = tmp_path / "sw"
    shutil.copytree(reference, out)
    before = outputs(out)
    r = invoke("sweep", "lambda", str(scenario), "--values", "0,0.5", "--no-record", "-q", "--resume",
               "--out", str(out), cwd=tmp_path)  # fmt: skip
    assert r.exit_code == 2
    assert r.output.count("\n") == 1 and r.output.startswith(f"error: {scenario}: --resume: cannot resume")
    assert outputs(out) == before


def test_an_unreachable_scheduler_is_one_line_exit_1_within_10_s(scenario, tmp_path):
    """Nothing listens at the address: exit 1 and one `error:` line, within 10 s of start-up."""
    start = time.monotonic()
    proc = on_cluster(scenario, tmp_path / "sw", f"tcp://127.0.0.1:{free_port()}")
    assert proc.wait(timeout=30) == 1
    elapsed = time.monotonic() - start
    err = proc.stderr.read()
    assert err.count("\n") == 1 and err.startswith(
        "error: cannot reach the Dask scheduler at tcp://127.0.0.1:"
    )
    assert elapsed < 10
    assert not (tmp_path / "sw").exists()


def test_a_worker_of_another_urvel_version_is_refused(scenario, tmp_path):
    """A real `dask worker` that imports a copy of urvel with another version: exit 1, one line naming
    both versions, no variant run."""
    other = tmp_path / "other"
    shutil.copytree(ROOT / "urvel", other / "urvel", ignore=shutil.ignore_patterns("__pycache__"))
    init = other / "urvel" / "__init__.py"
    init.write_text(init.read_text().replace('__version__ = "', '__version__ = "0.0.0+other-'))
    c = Cluster(1, tmp_path, pythonpath=other)
    try:
        proc = on_cluster(scenario, tmp_path / "sw", c.address)
        assert proc.wait(timeout=120) == 1
        err = proc.stderr.read()
        import urvel as mine

        assert err.count("\n") == 1 and err.startswith("error: Dask worker tcp://127.0.0.1:"), err
        assert f"urvel 0.0.0+other-{mine.__version__} (this urvel: {mine.__version__})" in err
        assert not [p for p in (tmp_path / "sw").glob("*=*")]
    finally:
        c.stop()
