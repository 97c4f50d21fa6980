"""Sweeps on Dask (`make bench`, and alone: python tests/bench/bench_dask.py).

scaling     256 λ variants of the exercise, no recording, as a fresh process each: `--jobs 2` (a
            LocalCluster of 2 workers, its start-up included) against the same sweep held to one
            core (`taskset -c 0`, `--jobs 1`). Wall time from process start to the last variant
            written; the report (figures of 256 runs, the same work in both) is left out.
overhead    the same batches of 32 variants run in this process and on a warm 1-worker LocalCluster:
            (Dask − in-process) / in-process, per variant.
"""

from __future__ import annotations

import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
EXERCISE = ROOT / "configs" / "exercise_5_4.yaml"
SCALING_VARIANTS = 256
OVERHEAD_VARIANTS = 32
TARGETS = {"scaling": 1.7, "overhead": 0.10}  # ≥ 1.7× throughput; ≤ 10 % per variant

DRIVER = """
import sys
from pathlib import Path
from urvel.runs.runner import Outputs
from urvel.sweeps.variants import plan_sweep, run_sweep
sweep = plan_sweep("lambda", Path(sys.argv[1]), sys.argv[2])
assert run_sweep(sweep, Path(sys.argv[3]), Outputs(mcap=False, rrd=False), int(sys.argv[4]), False) is False
"""


def lambdas(n: int) -> str:
    values = [0.0, *np.geomspace(1e-4, 0.2, n - 1).round(8).tolist()]
    assert len(set(values)) == n
    return ",".join(repr(v) for v in values)


def _sweep_process(out: Path, jobs: int, one_core: bool) -> float:
    cmd = [sys.executable, "-c", DRIVER, str(EXERCISE), lambdas(SCALING_VARIANTS), str(out), str(jobs)]
    if one_core:
        cmd = ["taskset", "-c", "0", *cmd]
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    return time.perf_counter() - t0


def bench_scaling(tmp: Path) -> dict:
    one_core = _sweep_process(tmp / "one-core", 1, one_core=True)
    two_jobs = _sweep_process(tmp / "two-jobs", 2, one_core=False)
    return {"one_core_jobs1_s": one_core, "jobs2_s": two_jobs, "ratio": one_core / two_jobs}


def bench_overhead(tmp: Path) -> dict:
    from urvel.runs.runner import Outputs
    from urvel.sweeps.batches import batches
    from urvel.sweeps.cluster import local_client
    from urvel.sweeps.execute import run_here, run_on
    from urvel.sweeps.variants import plan_sweep

    sweep = plan_sweep("lambda", EXERCISE, lambdas(OVERHEAD_VARIANTS))
    outputs = Outputs(mcap=False, rrd=False)
    parts = batches([v.plan for v in sweep.variants], outputs, 1)

    def out_dirs(name: str) -> list[Path]:
        return [tmp / name / v.label for v in sweep.variants]

    warm = plan_sweep("lambda", EXERCISE, "0.05")
    t0 = time.perf_counter()
    run_here(sweep, parts, out_dirs("here"), outputs, lambda b, o: None)
    here_s = time.perf_counter() - t0
    with local_client(1) as client:
        run_on(client, warm, [[0]], [tmp / "warm" / "v"], outputs, lambda b, o: None, ship=False)  # imports
        t0 = time.perf_counter()
        run_on(client, sweep, parts, out_dirs("dask"), outputs, lambda b, o: None, ship=False)
        dask_s = time.perf_counter() - t0
    return {"batches": len(parts), "in_process_s": here_s, "dask_s": dask_s, "ratio": dask_s / here_s - 1}


def measure() -> dict:
    with tempfile.TemporaryDirectory() as name:
        tmp = Path(name)
        scaling = bench_scaling(tmp)
        print(f"scaling: {scaling}", flush=True)
        overhead = bench_overhead(tmp)
        print(f"overhead: {overhead}", flush=True)
        return {"scaling": scaling, "overhead": overhead}


def rows(result: dict) -> list[tuple[str, str, str]]:
    """(item, measured, target) lines for the bench table."""
    s, o = result["scaling"], result["overhead"]
    scaling_ok = "met" if s["ratio"] >= TARGETS["scaling"] else "NOT met"
    overhead_ok = "met" if o["ratio"] <= TARGETS["overhead"] else "NOT met"
    return [
        (
            f"sweep, {SCALING_VARIANTS} λ: --jobs 2 vs taskset -c 0 --jobs 1",
            f"{s['jobs2_s']:.1f} s vs {s['one_core_jobs1_s']:.1f} s",
            f"{s['ratio']:.2f}× throughput: {scaling_ok} (≥ {TARGETS['scaling']:g})",
        ),
        (
            f"Dask overhead, {OVERHEAD_VARIANTS} λ in {o['batches']} batches",
            f"{o['dask_s']:.1f} s vs {o['in_process_s']:.1f} s",
            f"{o['ratio'] * 100:+.1f} % per variant: {overhead_ok} (≤ {TARGETS['overhead'] * 100:g} %)",
        ),
    ]


if __name__ == "__main__":
    result = measure()
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    )
    for item, measured, target in rows(result):
        print(f"{item}: {measured}; {target}")
